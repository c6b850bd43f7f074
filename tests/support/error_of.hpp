#pragma once
// The message of the sotvsa::Error a call throws, for tests that check what an error says:
//   EXPECT_NE(error_of([&] { e.set_parameter("x", Value(-1.0)); }).find("must be > 0"), npos);
// A call that throws nothing is a test failure (and gives "").
#include "message_of.hpp"
#include "sotvsa/kernel/error.hpp"

#include <string>
#include <utility>

namespace sotvsa::test {

template <class Fn>
std::string error_of(Fn&& fn) {
  return message_of<Error>(std::forward<Fn>(fn));
}

}  // namespace sotvsa::test
