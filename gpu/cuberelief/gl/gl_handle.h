// SPDX-License-Identifier: MIT
// The owner of one GL object name that every GL owner holds (GlFence, GlTimerQuery, GlBuffer and
// GlTexture in gl_util.h, GlProgram in gl_program.h and the shaders buildProgram links, the GPU
// backends' vertex arrays and framebuffers): movable, not copyable, the object deleted with its
// owner or when replaced, so an owner built on it needs no move, copy or destructor of its own.
// Needs a current context wherever a name is deleted.
#pragma once
#include <epoxy/gl.h>

#include <type_traits>
#include <utility>

namespace cr {

// Sole ownership of one GL name (GLuint, or GLsync for fences) that Delete deletes. Name{} (0, or a
// null sync) is no object: it is never deleted, and a moved-from handle holds it.
template <class Name, void (*Delete)(Name)>
class GlHandle {
 public:
  GlHandle() = default;
  // Takes ownership of `name` (Name{} for none).
  explicit GlHandle(Name name) noexcept : name_(name) {}
  GlHandle(GlHandle&& other) noexcept : name_(other.release()) {}
  GlHandle& operator=(GlHandle&& other) noexcept {
    if (this != &other) reset(other.release());
    return *this;
  }
  GlHandle(const GlHandle&) = delete;
  GlHandle& operator=(const GlHandle&) = delete;
  ~GlHandle() { reset(); }

  Name get() const { return name_; }
  explicit operator bool() const { return name_ != Name{}; }
  // Deletes the object held, if any, and holds `name` instead.
  void reset(Name name = Name{}) noexcept {
    if (name_ != Name{}) Delete(name_);
    name_ = name;
  }
  // Deletes the object held, if any, and returns where a glCreate*(..., 1, names) call writes
  // the new name.
  Name* out() noexcept {
    reset();
    return &name_;
  }
  // Gives the name up without deleting it.
  Name release() noexcept { return std::exchange(name_, Name{}); }

 private:
  Name name_{};
};

// The delete functions, one per kind of object; functions rather than epoxy's entry points, which
// are variables.
inline void deleteGlSync(GLsync sync) { glDeleteSync(sync); }
inline void deleteGlQuery(GLuint name) { glDeleteQueries(1, &name); }
inline void deleteGlBuffer(GLuint name) { glDeleteBuffers(1, &name); }
inline void deleteGlTexture(GLuint name) { glDeleteTextures(1, &name); }
inline void deleteGlShader(GLuint name) { glDeleteShader(name); }
inline void deleteGlProgram(GLuint name) { glDeleteProgram(name); }
inline void deleteGlVertexArray(GLuint name) { glDeleteVertexArrays(1, &name); }
inline void deleteGlFramebuffer(GLuint name) { glDeleteFramebuffers(1, &name); }

using GlSyncHandle = GlHandle<GLsync, deleteGlSync>;
using GlQueryHandle = GlHandle<GLuint, deleteGlQuery>;
using GlBufferHandle = GlHandle<GLuint, deleteGlBuffer>;
using GlTextureHandle = GlHandle<GLuint, deleteGlTexture>;
using GlShaderHandle = GlHandle<GLuint, deleteGlShader>;
using GlProgramHandle = GlHandle<GLuint, deleteGlProgram>;
using GlVertexArrayHandle = GlHandle<GLuint, deleteGlVertexArray>;
using GlFramebufferHandle = GlHandle<GLuint, deleteGlFramebuffer>;

// What every owner of a GL object is, checked next to each one's definition: a move hands the
// object over without throwing, and there is no copy (two owners would delete it twice).
template <class T>
concept GlOwner = std::is_nothrow_move_constructible_v<T> && std::is_nothrow_move_assignable_v<T> &&
                  !std::is_copy_constructible_v<T> &&
                  !std::is_copy_assignable_v<T>;

}  // namespace cr
