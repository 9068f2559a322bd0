// SPDX-License-Identifier: Apache-2.0
#include "rarm/error.h"

namespace rarm {

const char* error_code_name(ErrorCode code) noexcept {
  switch (code) {
    case ErrorCode::kIo: return "io";
    case ErrorCode::kFormat: return "format";
    case ErrorCode::kShape: return "shape";
    case ErrorCode::kConfig: return "config";
    case ErrorCode::kArgument: return "argument";
    case ErrorCode::kInternal: return "internal";
  }
  return "unknown";
}

Error::Error(ErrorCode code, const std::string& message)
    : std::runtime_error(std::string("rarm ") + error_code_name(code) + " error: " + message),
      code_(code),
      message_(message) {}

}  // namespace rarm
