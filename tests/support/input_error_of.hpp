#pragma once
// The InputError a call throws (a test failure when it throws none), so that
// a test can check its file, line and field.
#include <gtest/gtest.h>

#include "metrobot/core/error.hpp"

namespace testutil {

template <class F>
metrobot::InputError input_error_of(F&& f) {
  try {
    f();
  } catch (const metrobot::InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError";
  return metrobot::InputError("", 0, "", "");
}

}  // namespace testutil
