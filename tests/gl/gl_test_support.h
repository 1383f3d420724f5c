// SPDX-License-Identifier: MIT
// Shared by the GL tests: a debug context per test that fails the test on any GL error or
// high-severity KHR_debug message it did not take itself, and a scoped environment variable.
#pragma once
#include <cstdlib>
#include <memory>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include <cuberelief/gl/gl_context.h>
#include <cuberelief/util/error.h>

namespace cr::test {

// CUBERELIEF_GL_OPTIONAL=1 turns "no GL here" into skipped tests (for machines that have no
// driver at all); by default it is a failure, so a broken context never hides behind a skip.
inline bool glOptional() {
  const char* v = std::getenv("CUBERELIEF_GL_OPTIONAL");
  return v != nullptr && std::string(v) == "1";
}

class GlTest : public ::testing::Test {
 protected:
  void SetUp() override {
    try {
      GlOptions options;
      options.debug = true;
      context_ = std::make_unique<GlContext>(options);
    } catch (const Error& e) {
      if (e.code() == ExitCode::NoGL && glOptional()) GTEST_SKIP() << e.what();
      FAIL() << "no GL context: " << e.what();
    }
  }

  void TearDown() override {
    if (!context_) return;
    // A test that provokes an error on purpose takes its messages and clears glGetError.
    EXPECT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR)) << "GL error left at the test's end";
    EXPECT_FALSE(context_->hasSevereDebugMessages()) << "GL reported:\n"
                                                     << context_->describeSevereDebugMessages();
    context_.reset();
  }

  GlContext& context() { return *context_; }

  // Takes the recorded messages and the pending GL error of a deliberate mistake.
  std::vector<GlDebugMessage> takeDeliberateErrors() {
    while (glGetError() != GL_NO_ERROR) {
    }
    return context_->takeDebugMessages();
  }

 private:
  std::unique_ptr<GlContext> context_;
};

// Sets (or with nullopt, unsets) an environment variable for a scope, then restores it.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, std::optional<std::string> value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value)
      setenv(name, value->c_str(), 1);
    else
      unsetenv(name);
  }
  ~ScopedEnv() {
    if (old_)
      setenv(name_.c_str(), old_->c_str(), 1);
    else
      unsetenv(name_.c_str());
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  std::string name_;
  std::optional<std::string> old_;
};

}  // namespace cr::test
