// SPDX-License-Identifier: MIT
// Small owners of GL objects and the waits on the GPU, for code that drives compute shaders:
// fences with a timeout (llvmpipe has no watchdog: a wait without one can hang forever,
// src/DESIGN.md 4.10), GL_TIME_ELAPSED timer queries, immutable buffers, and 3D / 2D-array / 2D
// textures whose filters make integer formats complete (4.12). All need a current GL 4.5 context
// and use direct state access; every wait that can time out throws cr::Error(ExitCode::Failure)
// instead of hanging. Each owner holds its object in a GlHandle (gl_handle.h): movable, not
// copyable, the object deleted with the owner.
#pragma once
#include <epoxy/gl.h>

#include <chrono>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

#include <cuberelief/gl/gl_handle.h>

namespace cr {

// glGetIntegerv of one value (a limit such as GL_MAX_TEXTURE_SIZE).
GLint glInteger(GLenum name);

// How long a wait on the GPU may take before it is an error. llvmpipe renders a 512x512 frame of
// a few hundred steps per ray in about a second on two cores (src/DESIGN.md 4), so a minute
// means something is wrong (an unbounded loop, a huge dispatch), not that the machine is slow.
inline constexpr std::chrono::milliseconds kDefaultGpuTimeout{60000};

enum class FenceStatus { Signaled, TimedOut };

// A fence after the commands issued so far (glFenceSync), flushed so it can signal.
class GlFence {
 public:
  GlFence();

  // Non-blocking.
  bool signaled() const;
  // Waits up to `timeout` (glClientWaitSync, in slices so no driver's notion of a long timeout
  // matters). Throws cr::Error(ExitCode::Failure) only when the wait itself fails.
  FenceStatus waitFor(std::chrono::nanoseconds timeout) const;
  // Waits; a timeout is cr::Error(ExitCode::Failure) naming `what` and the timeout.
  void wait(std::string_view what, std::chrono::nanoseconds timeout = kDefaultGpuTimeout) const;

 private:
  GlSyncHandle sync_;
};

// Waits for every command issued so far; a timeout is an error (see GlFence::wait).
void finishGpuWork(std::string_view what, std::chrono::nanoseconds timeout = kDefaultGpuTimeout);

// glDispatchCompute after checking the counts against GL_MAX_COMPUTE_WORK_GROUP_COUNT, which GL
// would only answer with GL_INVALID_VALUE and no work. Throws cr::Error(ExitCode::Failure).
// Measured on llvmpipe (Mesa 22.3): glDispatchCompute runs the whole dispatch before it returns
// (0.87 s inside the call, the fence after it already signaled), so there no fence can stop a
// runaway compute shader; only loop bounds can. Draws, and GPUs, run after the call, where the
// fence timeout applies.
void dispatchCompute(glm::uvec3 groups);
// Work groups of `localSize` that cover `items` (ceiling division per axis).
glm::uvec3 workGroupsFor(glm::uvec3 items, glm::uvec3 localSize);

// A GL_TIME_ELAPSED query: GPU time between begin() and end(). GL allows one active
// GL_TIME_ELAPSED query at a time, so timers do not nest.
class GlTimerQuery {
 public:
  GlTimerQuery();

  void begin();
  void end();
  // The result when the GPU has it; never blocks.
  std::optional<std::chrono::nanoseconds> tryResult() const;
  // Polls until the result is there; a timeout is cr::Error(ExitCode::Failure).
  std::chrono::nanoseconds result(std::chrono::nanoseconds timeout = kDefaultGpuTimeout) const;
  double milliseconds(std::chrono::nanoseconds timeout = kDefaultGpuTimeout) const;

 private:
  GlQueryHandle id_;
  bool begun_ = false, ended_ = false;
};

// Times a scope: begin() on construction, end() on destruction.
class GlTimerScope {
 public:
  explicit GlTimerScope(GlTimerQuery& q) : q_(q) { q_.begin(); }
  ~GlTimerScope() { q_.end(); }
  GlTimerScope(const GlTimerScope&) = delete;
  GlTimerScope& operator=(const GlTimerScope&) = delete;

 private:
  GlTimerQuery& q_;
};

// An immutable buffer (glNamedBufferStorage). GL_OUT_OF_MEMORY is a cr::Error, not a GL error
// left for someone else to find.
class GlBuffer {
 public:
  GlBuffer() = default;
  // `data` may be null (contents undefined; clearToZero() for zeros). GL_DYNAMIC_STORAGE_BIT allows
  // upload() afterwards.
  explicit GlBuffer(std::size_t bytes, const void* data = nullptr,
                    GLbitfield flags = GL_DYNAMIC_STORAGE_BIT, std::string_view label = {});
  template <class T>
  static GlBuffer fromSpan(std::span<const T> data, GLbitfield flags = GL_DYNAMIC_STORAGE_BIT,
                           std::string_view label = {}) {
    return GlBuffer(data.size_bytes(), data.data(), flags, label);
  }
  // A moved-from buffer is empty, its size 0 too, so the range checks refuse every transfer.
  GlBuffer(GlBuffer&& other) noexcept;
  GlBuffer& operator=(GlBuffer&& other) noexcept;

  GLuint id() const { return id_.get(); }
  std::size_t size() const { return size_; }

  void upload(const void* data, std::size_t bytes, std::size_t offset = 0);
  template <class T>
  void upload(std::span<const T> data, std::size_t offsetBytes = 0) {
    upload(data.data(), data.size_bytes(), offsetBytes);
  }
  void clearToZero();
  // glBindBufferBase: GL_SHADER_STORAGE_BUFFER or GL_UNIFORM_BUFFER binding `index`.
  void bindBase(GLenum target, GLuint index) const;
  // Makes shader writes visible (glMemoryBarrier), waits on a fence with `timeout`, then reads.
  void download(void* dst, std::size_t bytes, std::size_t offset = 0,
                std::chrono::nanoseconds timeout = kDefaultGpuTimeout) const;
  template <class T>
  std::vector<T> download(std::size_t count, std::size_t offsetBytes = 0,
                          std::chrono::nanoseconds timeout = kDefaultGpuTimeout) const {
    std::vector<T> out(count);
    download(out.data(), count * sizeof(T), offsetBytes, timeout);
    return out;
  }

 private:
  GlBufferHandle id_;
  std::size_t size_ = 0;
};

// GL_R8UI, GL_R32I, GL_RGBA16UI, ...: formats that only NEAREST filtering makes complete.
bool isIntegerFormat(GLenum internalFormat);

// A single-level texture (no mipmaps, so the min filter never needs one) with clamp-to-edge wrap.
// Filters default to GL_NEAREST; integer formats refuse GL_LINEAR, because GL would make such a
// texture incomplete and texelFetch would read 0 everywhere without an error (DESIGN.md 4.12).
class GlTexture {
 public:
  GlTexture() = default;
  static GlTexture create2D(GLenum internalFormat, int width, int height,
                            GLenum filter = GL_NEAREST, std::string_view label = {});
  // `layers` 2D slices; GL_MAX_ARRAY_TEXTURE_LAYERS (2048 on llvmpipe) is checked here.
  static GlTexture create2DArray(GLenum internalFormat, int width, int height, int layers,
                                 GLenum filter = GL_NEAREST, std::string_view label = {});
  static GlTexture create3D(GLenum internalFormat, int width, int height, int depth,
                            GLenum filter = GL_NEAREST, std::string_view label = {});
  // A buffer texture (samplerBuffer, usamplerBuffer, ...) over the whole of `buffer`, which must
  // outlive it: texel i is element i of the buffer in `internalFormat` (GL_R16UI, GL_R32UI,
  // GL_RGBA32UI, ...). Throws when the buffer holds more texels than GL_MAX_TEXTURE_BUFFER_SIZE
  // (fitsBufferTexture says beforehand).
  static GlTexture createBuffer(GLenum internalFormat, const GlBuffer& buffer,
                                std::string_view label = {});
  static bool fitsBufferTexture(GLenum internalFormat, std::size_t bytes);

  GLuint id() const { return id_.get(); }
  GLenum target() const { return target_; }
  GLenum internalFormat() const { return internalFormat_; }
  glm::ivec3 size() const { return size_; }  // width, height, layers or depth (1 for 2D)

  // glTextureSubImage*: `format`/`type` describe `data` (e.g. GL_RED_INTEGER, GL_INT for GL_R32I;
  // GL_RED, GL_UNSIGNED_SHORT for GL_R16), rows tightly packed (alignment 1).
  void upload(GLenum format, GLenum type, const void* data, glm::ivec3 offset, glm::ivec3 extent);
  void upload(GLenum format, GLenum type, const void* data) {
    upload(format, type, data, glm::ivec3(0), size_);
  }
  // glBindTextureUnit: for sampler2DArray / isampler3D / ... uniforms at `unit`.
  void bindUnit(GLuint unit) const;
  // glBindImageTexture, all layers: for image2D / image2DArray / ... at `unit`. Reading what a
  // shader wrote in a later dispatch needs glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT or
  // GL_SHADER_IMAGE_ACCESS_BARRIER_BIT) first; download() does its own barrier.
  void bindImage(GLuint unit, GLenum access) const;
  // Makes image writes visible, waits on a fence with `timeout`, then reads level 0 whole.
  void download(GLenum format, GLenum type, void* dst, std::size_t bytes,
                std::chrono::nanoseconds timeout = kDefaultGpuTimeout) const;

 private:
  static GlTexture create(GLenum target, GLenum internalFormat, glm::ivec3 size, GLenum filter,
                          std::string_view label);
  GlTextureHandle id_;
  GLenum target_ = 0;
  GLenum internalFormat_ = 0;
  glm::ivec3 size_{0};
};

}  // namespace cr
