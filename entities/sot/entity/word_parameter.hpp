// A string parameter that takes one of a few words (a mode, a kind): the check that
// refuses any other word, naming the parameter, the words and what was given.
//
//   add_parameter("cop_region", cop_region_, "...", one_of("SotTorqueSolver.cop_region", {"rectangle", "diamond"}));
//   -> cop_region must be "rectangle" or "diamond", got "circle"
#pragma once

#include "sotvsa/kernel/error.hpp"

#include <algorithm>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace sotvsa::sot {

// `where` is "Class.parameter"; its last part names the parameter in the message.
inline std::function<void(const std::string&)> one_of(std::string where, std::vector<std::string> words) {
  return [where = std::move(where), words = std::move(words)](const std::string& given) {
    if (std::find(words.begin(), words.end(), given) != words.end()) return;
    std::string list;
    for (std::size_t i = 0; i < words.size(); ++i)
      list += (i == 0 ? "" : i + 1 == words.size() ? " or " : ", ") + ("\"" + words[i] + "\"");
    throw Error(where.substr(where.rfind('.') + 1) + " must be " + list + ", got \"" + given + "\"", where);
  };
}

}  // namespace sotvsa::sot
