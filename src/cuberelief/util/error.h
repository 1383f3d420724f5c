// SPDX-License-Identifier: MIT
#pragma once
#include <functional>
#include <stdexcept>
#include <string>

namespace cr {

// Exit codes of the command-line tools (documented in README.md).
enum class ExitCode : int {
  Ok = 0,
  Failure = 1,      // internal error
  Usage = 2,        // bad command line
  BadInput = 3,     // unreadable or invalid mesh, camera or model file
  NoGL = 4,         // no EGL, no device, or no OpenGL 4.5 with compute shaders
  OutputError = 5,  // an output could not be written
  GateFailed = 6,   // the regression gate found a metric over its threshold
};

// The one exception type the project throws for errors a user can cause. The message is a
// complete sentence that names the file and the cause; the CLI prints it on one line.
class Error : public std::runtime_error {
 public:
  Error(ExitCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ExitCode code() const { return code_; }

 private:
  ExitCode code_;
};

// How a command-line tool's main() ends: what `body` returns, or, where it throws, a line on
// stderr and the exit code: "<program>: error: <message>" and the Error's code, or
// "<program>: internal error: <message>" and ExitCode::Failure for any other exception.
int runReportingErrors(const char* program, const std::function<int()>& body);

}  // namespace cr
