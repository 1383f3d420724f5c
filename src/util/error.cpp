// SPDX-License-Identifier: MIT
// The command-line tools' ending: exceptions to a message and an exit code (error.h).
#include <cuberelief/util/error.h>

#include <cstdio>
#include <exception>

namespace cr {

int runReportingErrors(const char* program, const std::function<int()>& body) {
  try {
    return body();
  } catch (const Error& e) {
    std::fprintf(stderr, "%s: error: %s\n", program, e.what());
    return static_cast<int>(e.code());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: internal error: %s\n", program, e.what());
    return static_cast<int>(ExitCode::Failure);
  }
}

}  // namespace cr
