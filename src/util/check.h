// SPDX-License-Identifier: Apache-2.0
// Internal helpers for building error messages and throwing rarm::Error.
#pragma once

#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "rarm/error.h"

namespace rarm {

/// Concatenates any streamable values into one string.
template <typename... Args>
std::string str_cat(const Args&... args) {
  std::ostringstream out;
  (out << ... << args);
  return out.str();
}

/// "[2, 3, 4]"
std::string shape_string(const std::vector<int64_t>& shape);

template <typename... Args>
[[noreturn]] void fail(ErrorCode code, const Args&... args) {
  throw Error(code, str_cat(args...));
}

}  // namespace rarm

/// Throws rarm::Error(code, message pieces...) unless `cond` holds.
#define RARM_CHECK(cond, code, ...)                  \
  do {                                               \
    if (!(cond)) ::rarm::fail((code), __VA_ARGS__);  \
  } while (0)
