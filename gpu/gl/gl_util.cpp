// SPDX-License-Identifier: MIT
#include <cuberelief/gl/gl_util.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstring>
#include <thread>
#include <utility>

#include <cuberelief/gl/gl_context.h>
#include <cuberelief/util/error.h>

namespace cr {

GLint glInteger(GLenum name) {
  GLint v = 0;
  glGetIntegerv(name, &v);
  return v;
}

namespace {

using Clock = std::chrono::steady_clock;

// Waits are cut into slices this long: a driver that sleeps through a long timeout, or returns
// early, only costs one slice, and the deadline is ours.
constexpr std::chrono::milliseconds kWaitSlice{100};
// Poll interval for query results, which have no blocking wait with a timeout.
constexpr std::chrono::microseconds kPollInterval{200};

std::string secondsText(std::chrono::nanoseconds t) {
  return std::to_string(std::chrono::duration<double>(t).count()) + " s";
}

void labelObject(GLenum identifier, GLuint id, std::string_view label) {
  if (!label.empty())
    glObjectLabel(identifier, id, static_cast<GLsizei>(label.size()), label.data());
}

// Allocation failures arrive as GL_OUT_OF_MEMORY; make them an error naming what was allocated.
// Callers clear older errors first (glGetError) so this one is the allocation's.
std::optional<Error> allocationError(const std::string& what) {
  GLenum e = glGetError();
  if (e == GL_NO_ERROR) return std::nullopt;
  if (e == GL_OUT_OF_MEMORY)
    return Error(ExitCode::Failure, "The GPU has no memory for " + what + ".");
  char code[16];
  std::snprintf(code, sizeof code, "0x%04x", unsigned(e));
  return Error(ExitCode::Failure, "Cannot allocate " + what + " (GL error " + code + ").");
}

}  // namespace

static_assert(GlOwner<GlFence> && GlOwner<GlTimerQuery> && GlOwner<GlBuffer> && GlOwner<GlTexture>);

GlFence::GlFence() : sync_(glFenceSync(GL_SYNC_GPU_COMMANDS_COMPLETE, 0)) {
  if (!sync_) throw Error(ExitCode::Failure, "glFenceSync failed.");
  // Without a flush the fence may never reach the GPU, and a wait on it would never return.
  glFlush();
}

bool GlFence::signaled() const {
  GLint status = GL_UNSIGNALED;
  glGetSynciv(sync_.get(), GL_SYNC_STATUS, 1, nullptr, &status);
  return status == GL_SIGNALED;
}

FenceStatus GlFence::waitFor(std::chrono::nanoseconds timeout) const {
  const Clock::time_point deadline = Clock::now() + timeout;
  for (;;) {
    auto left = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - Clock::now());
    auto slice =
        std::clamp<std::chrono::nanoseconds>(left, std::chrono::nanoseconds(0), kWaitSlice);
    GLenum r = glClientWaitSync(sync_.get(), GL_SYNC_FLUSH_COMMANDS_BIT,
                                static_cast<GLuint64>(slice.count()));
    if (r == GL_ALREADY_SIGNALED || r == GL_CONDITION_SATISFIED) return FenceStatus::Signaled;
    if (r == GL_WAIT_FAILED) throw Error(ExitCode::Failure, "glClientWaitSync failed.");
    if (left <= slice) return FenceStatus::TimedOut;
  }
}

void GlFence::wait(std::string_view what, std::chrono::nanoseconds timeout) const {
  if (waitFor(timeout) == FenceStatus::TimedOut)
    throw Error(ExitCode::Failure,
                "The GPU did not finish " + std::string(what) + " within " + secondsText(timeout) +
                    " (a shader loop without a bound, or far more work than expected; llvmpipe has "
                    "no watchdog to stop it).");
}

void finishGpuWork(std::string_view what, std::chrono::nanoseconds timeout) {
  GlFence().wait(what, timeout);
}

glm::uvec3 workGroupsFor(glm::uvec3 items, glm::uvec3 localSize) {
  glm::uvec3 l = glm::max(localSize, glm::uvec3(1));
  return (items + l - glm::uvec3(1)) / l;
}

void dispatchCompute(glm::uvec3 groups) {
  for (GLuint a = 0; a < 3; ++a) {
    GLint maxCount = 0;
    glGetIntegeri_v(GL_MAX_COMPUTE_WORK_GROUP_COUNT, a, &maxCount);
    if (groups[int(a)] > static_cast<GLuint>(maxCount))
      throw Error(ExitCode::Failure, "A compute dispatch of " + std::to_string(groups[int(a)]) +
                                         " work groups along axis " + std::to_string(a) +
                                         " exceeds GL_MAX_COMPUTE_WORK_GROUP_COUNT (" +
                                         std::to_string(maxCount) + ").");
  }
  if (groups.x == 0 || groups.y == 0 || groups.z == 0) return;
  glDispatchCompute(groups.x, groups.y, groups.z);
}

GlTimerQuery::GlTimerQuery() { glCreateQueries(GL_TIME_ELAPSED, 1, id_.out()); }

void GlTimerQuery::begin() {
  glBeginQuery(GL_TIME_ELAPSED, id_.get());
  begun_ = true;
  ended_ = false;
}

void GlTimerQuery::end() {
  glEndQuery(GL_TIME_ELAPSED);
  ended_ = true;
}

std::optional<std::chrono::nanoseconds> GlTimerQuery::tryResult() const {
  if (!begun_ || !ended_) return std::nullopt;
  GLint available = GL_FALSE;
  glGetQueryObjectiv(id_.get(), GL_QUERY_RESULT_AVAILABLE, &available);
  if (available != GL_TRUE) return std::nullopt;
  GLuint64 ns = 0;
  glGetQueryObjectui64v(id_.get(), GL_QUERY_RESULT, &ns);
  return std::chrono::nanoseconds(static_cast<std::chrono::nanoseconds::rep>(ns));
}

std::chrono::nanoseconds GlTimerQuery::result(std::chrono::nanoseconds timeout) const {
  if (!begun_ || !ended_)
    throw Error(ExitCode::Failure, "A GPU timer was read before it was begun and ended.");
  glFlush();
  const Clock::time_point deadline = Clock::now() + timeout;
  for (;;) {
    if (auto r = tryResult()) return *r;
    if (Clock::now() >= deadline)
      throw Error(ExitCode::Failure,
                  "A GPU timer query had no result within " + secondsText(timeout) + ".");
    std::this_thread::sleep_for(kPollInterval);
  }
}

double GlTimerQuery::milliseconds(std::chrono::nanoseconds timeout) const {
  return std::chrono::duration<double, std::milli>(result(timeout)).count();
}

GlBuffer::GlBuffer(std::size_t bytes, const void* data, GLbitfield flags, std::string_view label)
    : size_(bytes) {
  glGetError();  // so allocationError sees this allocation's error, not an older one
  glCreateBuffers(1, id_.out());
  // GL refuses zero-sized storage; a few bytes let an empty array still be bound. GL reads the
  // whole storage size from `data`, so a smaller array is copied into zeros of that size first
  // (AddressSanitizer caught GL reading past an 8-byte array).
  constexpr std::size_t kMinBytes = 16;
  std::array<unsigned char, kMinBytes> padded{};
  if (data && bytes > 0 && bytes < kMinBytes) {
    std::memcpy(padded.data(), data, bytes);
    data = padded.data();
  }
  glNamedBufferStorage(id(), static_cast<GLsizeiptr>(std::max(bytes, kMinBytes)),
                       bytes > 0 ? data : nullptr, flags);
  std::string what = "a buffer of " + std::to_string(bytes) + " bytes" +
                     (label.empty() ? std::string() : " (" + std::string(label) + ")");
  // The destructor does not run for a throwing constructor, but id_'s does: the buffer goes.
  if (std::optional<Error> error = allocationError(what)) throw *error;
  labelObject(GL_BUFFER, id(), label);
}

GlBuffer::GlBuffer(GlBuffer&& other) noexcept
    : id_(std::move(other.id_)), size_(std::exchange(other.size_, 0)) {}

GlBuffer& GlBuffer::operator=(GlBuffer&& other) noexcept {
  id_ = std::move(other.id_);
  size_ = std::exchange(other.size_, 0);  // keeps the size on a self-move, as id_ keeps the name
  return *this;
}

void GlBuffer::upload(const void* data, std::size_t bytes, std::size_t offset) {
  if (offset + bytes > size_)
    throw Error(ExitCode::Failure, "A buffer upload of " + std::to_string(bytes) + " bytes at " +
                                       std::to_string(offset) + " overruns its " +
                                       std::to_string(size_) + " bytes.");
  if (bytes == 0) return;
  glNamedBufferSubData(id(), static_cast<GLintptr>(offset), static_cast<GLsizeiptr>(bytes), data);
}

void GlBuffer::clearToZero() {
  glClearNamedBufferData(id(), GL_R8UI, GL_RED_INTEGER, GL_UNSIGNED_BYTE, nullptr);
}

void GlBuffer::bindBase(GLenum target, GLuint index) const {
  glBindBufferBase(target, index, id());
}

void GlBuffer::download(void* dst, std::size_t bytes, std::size_t offset,
                        std::chrono::nanoseconds timeout) const {
  if (offset + bytes > size_)
    throw Error(ExitCode::Failure, "A buffer download of " + std::to_string(bytes) + " bytes at " +
                                       std::to_string(offset) + " overruns its " +
                                       std::to_string(size_) + " bytes.");
  if (bytes == 0) return;
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  // glGetNamedBufferSubData would block without a limit until the writers finish.
  finishGpuWork("the work before a buffer read-back", timeout);
  glGetNamedBufferSubData(id(), static_cast<GLintptr>(offset), static_cast<GLsizeiptr>(bytes), dst);
}

bool isIntegerFormat(GLenum f) {
  switch (f) {
    case GL_R8I:
    case GL_R8UI:
    case GL_R16I:
    case GL_R16UI:
    case GL_R32I:
    case GL_R32UI:
    case GL_RG8I:
    case GL_RG8UI:
    case GL_RG16I:
    case GL_RG16UI:
    case GL_RG32I:
    case GL_RG32UI:
    case GL_RGB8I:
    case GL_RGB8UI:
    case GL_RGB16I:
    case GL_RGB16UI:
    case GL_RGB32I:
    case GL_RGB32UI:
    case GL_RGBA8I:
    case GL_RGBA8UI:
    case GL_RGBA16I:
    case GL_RGBA16UI:
    case GL_RGBA32I:
    case GL_RGBA32UI:
    case GL_RGB10_A2UI: return true;
    default: return false;
  }
}

GlTexture GlTexture::create(GLenum target, GLenum internalFormat, glm::ivec3 size, GLenum filter,
                            std::string_view label) {
  // Appended piece by piece: GCC 12 warns (-Wrestrict, a false positive) on "x" + to_string(..)
  // here.
  std::string what = target == GL_TEXTURE_3D         ? "a 3D texture"
                     : target == GL_TEXTURE_2D_ARRAY ? "a 2D array texture"
                                                     : "a 2D texture";
  what += " of ";
  what += std::to_string(size.x);
  what += "x";
  what += std::to_string(size.y);
  if (target != GL_TEXTURE_2D) {
    what += "x";
    what += std::to_string(size.z);
  }
  if (!label.empty()) {
    what += " (";
    what += label;
    what += ")";
  }
  if (filter != GL_NEAREST && filter != GL_LINEAR)
    throw Error(ExitCode::Failure,
                "A single-level texture takes GL_NEAREST or GL_LINEAR, not a "
                "mipmap filter: " +
                    what + ".");
  if (filter == GL_LINEAR && isIntegerFormat(internalFormat))
    throw Error(ExitCode::Failure,
                "An integer texture cannot be filtered linearly (GL would make "
                "it incomplete and reads would return 0): " +
                    what + ".");
  if (size.x <= 0 || size.y <= 0 || size.z <= 0)
    throw Error(ExitCode::Failure, "A texture needs a positive size: " + what + ".");
  GLint maxSize = 0, maxLayers = 0, max3D = 0;
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &maxSize);
  glGetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &maxLayers);
  glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &max3D);
  if (target == GL_TEXTURE_3D && glm::any(glm::greaterThan(size, glm::ivec3(max3D))))
    throw Error(ExitCode::Failure, "The GPU's GL_MAX_3D_TEXTURE_SIZE is " + std::to_string(max3D) +
                                       ", too small for " + what + ".");
  if (target != GL_TEXTURE_3D && (size.x > maxSize || size.y > maxSize))
    throw Error(ExitCode::Failure, "The GPU's GL_MAX_TEXTURE_SIZE is " + std::to_string(maxSize) +
                                       ", too small for " + what + ".");
  if (target == GL_TEXTURE_2D_ARRAY && size.z > maxLayers)
    throw Error(ExitCode::Failure, "The GPU's GL_MAX_ARRAY_TEXTURE_LAYERS is " +
                                       std::to_string(maxLayers) + ", too few for " + what + ".");
  GlTexture t;
  t.target_ = target;
  t.internalFormat_ = internalFormat;
  t.size_ = target == GL_TEXTURE_2D ? glm::ivec3(size.x, size.y, 1) : size;
  glGetError();  // so the check below sees this allocation's error, not an older one
  glCreateTextures(target, 1, t.id_.out());
  if (target == GL_TEXTURE_2D)
    glTextureStorage2D(t.id(), 1, internalFormat, size.x, size.y);
  else
    glTextureStorage3D(t.id(), 1, internalFormat, size.x, size.y, size.z);
  if (std::optional<Error> error = allocationError(what)) throw *error;
  // src/DESIGN.md 4.12: the default min filter is GL_NEAREST_MIPMAP_LINEAR; with one level it would
  // need mipmaps that do not exist.
  glTextureParameteri(t.id(), GL_TEXTURE_MIN_FILTER, static_cast<GLint>(filter));
  glTextureParameteri(t.id(), GL_TEXTURE_MAG_FILTER, static_cast<GLint>(filter));
  glTextureParameteri(t.id(), GL_TEXTURE_MAX_LEVEL, 0);
  glTextureParameteri(t.id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTextureParameteri(t.id(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glTextureParameteri(t.id(), GL_TEXTURE_WRAP_R, GL_CLAMP_TO_EDGE);
  labelObject(GL_TEXTURE, t.id(), label);
  return t;
}

namespace {

// Bytes per texel of the formats buffer textures are made with here.
std::size_t bufferTexelBytes(GLenum internalFormat) {
  switch (internalFormat) {
    case GL_R8UI: return 1;
    case GL_R16UI: return 2;
    case GL_R32UI:
    case GL_R32I:
    case GL_R32F: return 4;
    case GL_RGBA16UI: return 8;
    case GL_RGBA32UI:
    case GL_RGBA32F: return 16;
    default: break;
  }
  throw Error(ExitCode::Failure,
              "No buffer texture format " + std::to_string(internalFormat) + " here.");
}

}  // namespace

bool GlTexture::fitsBufferTexture(GLenum internalFormat, std::size_t bytes) {
  return bytes / bufferTexelBytes(internalFormat) <=
         static_cast<std::size_t>(glInteger(GL_MAX_TEXTURE_BUFFER_SIZE));
}

GlTexture GlTexture::createBuffer(GLenum internalFormat, const GlBuffer& buffer,
                                  std::string_view label) {
  const std::size_t texels = buffer.size() / bufferTexelBytes(internalFormat);
  std::string what = "a buffer texture of ";
  what += std::to_string(texels);
  what += " texels";
  if (!label.empty()) {
    what += " (";
    what += label;
    what += ")";
  }
  if (!fitsBufferTexture(internalFormat, buffer.size()))
    throw Error(ExitCode::Failure, "The GPU's GL_MAX_TEXTURE_BUFFER_SIZE is " +
                                       std::to_string(glInteger(GL_MAX_TEXTURE_BUFFER_SIZE)) +
                                       ", too small for " + what + ".");
  GlTexture t;
  t.target_ = GL_TEXTURE_BUFFER;
  t.internalFormat_ = internalFormat;
  t.size_ = glm::ivec3(int(texels), 1, 1);
  glGetError();
  glCreateTextures(GL_TEXTURE_BUFFER, 1, t.id_.out());
  glTextureBuffer(t.id(), internalFormat, buffer.id());
  if (std::optional<Error> error = allocationError(what)) throw *error;
  labelObject(GL_TEXTURE, t.id(), label);
  return t;
}

GlTexture GlTexture::create2D(GLenum internalFormat, int width, int height, GLenum filter,
                              std::string_view label) {
  return create(GL_TEXTURE_2D, internalFormat, glm::ivec3(width, height, 1), filter, label);
}

GlTexture GlTexture::create2DArray(GLenum internalFormat, int width, int height, int layers,
                                   GLenum filter, std::string_view label) {
  return create(GL_TEXTURE_2D_ARRAY, internalFormat, glm::ivec3(width, height, layers), filter,
                label);
}

GlTexture GlTexture::create3D(GLenum internalFormat, int width, int height, int depth,
                              GLenum filter, std::string_view label) {
  return create(GL_TEXTURE_3D, internalFormat, glm::ivec3(width, height, depth), filter, label);
}

void GlTexture::upload(GLenum format, GLenum type, const void* data, glm::ivec3 offset,
                       glm::ivec3 extent) {
  if (glm::any(glm::lessThan(offset, glm::ivec3(0))) ||
      glm::any(glm::greaterThan(offset + extent, size_)))
    throw Error(ExitCode::Failure, "A texture upload overruns the texture.");
  // Rows of R8 / R16 texels are rarely a multiple of 4 bytes, GL's default row alignment.
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  if (target_ == GL_TEXTURE_2D)
    glTextureSubImage2D(id(), 0, offset.x, offset.y, extent.x, extent.y, format, type, data);
  else
    glTextureSubImage3D(id(), 0, offset.x, offset.y, offset.z, extent.x, extent.y, extent.z, format,
                        type, data);
}

void GlTexture::bindUnit(GLuint unit) const { glBindTextureUnit(unit, id()); }

void GlTexture::bindImage(GLuint unit, GLenum access) const {
  glBindImageTexture(unit, id(), 0, target_ == GL_TEXTURE_2D ? GL_FALSE : GL_TRUE, 0, access,
                     internalFormat_);
}

void GlTexture::download(GLenum format, GLenum type, void* dst, std::size_t bytes,
                         std::chrono::nanoseconds timeout) const {
  glMemoryBarrier(GL_TEXTURE_UPDATE_BARRIER_BIT);
  finishGpuWork("the work before a texture read-back", timeout);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glGetTextureImage(id(), 0, format, type, static_cast<GLsizei>(bytes), dst);
  // A too-small `bytes` is GL_INVALID_OPERATION with nothing written: say so here.
  checkGlError("glGetTextureImage (is the destination large enough?)");
}

}  // namespace cr
