// The message of the qusi::InputError a callable throws (and a test failure if it throws none).
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "core/model/errors.hpp"

namespace qusi::testing {

template <class F>
std::string input_error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError thrown";
  return {};
}

}  // namespace qusi::testing
