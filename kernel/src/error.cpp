#include "sotvsa/kernel/error.hpp"

namespace sotvsa {
namespace {
std::string compose(const std::string& what, const std::string& where, const std::string& hint) {
  // append(), not operator+: g++ 12 warns falsely (-Wrestrict) on "literal" + string.
  std::string s = what;
  if (!where.empty()) s.append(" (at ").append(where).append(")");
  if (!hint.empty()) s.append(". ").append(hint);
  return s;
}
}  // namespace

Error::Error(std::string what, std::string where, std::string hint)
    : std::runtime_error(compose(what, where, hint)), what_(std::move(what)), where_(std::move(where)),
      hint_(std::move(hint)) {}

}  // namespace sotvsa
