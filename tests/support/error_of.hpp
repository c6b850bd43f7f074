#pragma once
// The message of the sotvsa::Error a call throws, for tests that check what an error says:
//   EXPECT_NE(error_of([&] { e.set_parameter("x", Value(-1.0)); }).find("must be > 0"), npos);
// A call that throws nothing is a test failure (and gives "").
#include "sotvsa/kernel/error.hpp"

#include <gtest/gtest.h>

#include <string>

namespace sotvsa::test {

template <class Fn>
std::string error_of(Fn&& fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no sotvsa::Error thrown";
  return "";
}

}  // namespace sotvsa::test
