// The one exception type of the kernel. Every error says what went wrong, where
// (entity.signal, tick, file:line) and what to do; the three parts are kept apart so a
// shell can show them well and a test can check each one.
//
// Errors are thrown only while configuring (wiring, loading, setting parameters); the
// per-tick path never throws.
#pragma once

#include <stdexcept>
#include <string>

namespace sotvsa {

class Error : public std::runtime_error {
public:
  Error(std::string what, std::string where = {}, std::string hint = {});

  const std::string& what_part() const { return what_; }
  const std::string& where_part() const { return where_; }
  const std::string& hint_part() const { return hint_; }

private:
  std::string what_, where_, hint_;
};

}  // namespace sotvsa
