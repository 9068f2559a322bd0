// SPDX-License-Identifier: Apache-2.0
// rarm::Error: the one exception type the library throws for bad input, bad files and misuse.
#pragma once

#include <stdexcept>
#include <string>

namespace rarm {

/// What kind of failure an `Error` reports.
enum class ErrorCode {
  kIo,        ///< a file could not be opened, read or mapped
  kFormat,    ///< a file is not a valid safetensors / rarm checkpoint
  kShape,     ///< a tensor or frame has the wrong shape or dtype
  kConfig,    ///< `rarm.config` is missing, malformed or out of range
  kArgument,  ///< a caller passed an invalid argument
  kInternal,  ///< a bug in rarm; please report it
};

/// Human-readable name of an `ErrorCode` ("io", "format", ...).
const char* error_code_name(ErrorCode code) noexcept;

/// Thrown by every rarm function on failure. `what()` names the file, tensor, shape or frame involved.
class Error : public std::runtime_error {
 public:
  Error(ErrorCode code, const std::string& message);
  ErrorCode code() const noexcept { return code_; }
  /// The message without the "rarm <code> error: " prefix of `what()`, for adding context when rethrowing.
  const std::string& message() const noexcept { return message_; }

 private:
  ErrorCode code_;
  std::string message_;
};

}  // namespace rarm
