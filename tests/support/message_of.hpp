#pragma once
// The message of the exception of type E that a call throws, for tests that check what an
// error says:
//   EXPECT_THAT(message_of<std::invalid_argument>([] { Solver(0); }), HasSubstr("must be >= 1"));
// A call that throws nothing is a test failure (and gives ""); another exception type
// goes through to the test, which fails on it.
#include <gtest/gtest.h>

#include <string>

namespace sotvsa::test {

template <class E, class Fn>
std::string message_of(Fn&& fn) {
  try {
    fn();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "the call threw nothing";
  return "";
}

}  // namespace sotvsa::test
