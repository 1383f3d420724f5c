// SPDX-License-Identifier: MIT
// What every call into OpenMesh's IO needs (mesh.cpp, mesh_read.cpp): one call at a time, and
// its log kept off the terminal.
#pragma once
#include <array>
#include <iostream>
#include <mutex>
#include <sstream>
#include <string>
#include <string_view>

#include <OpenMesh/Core/System/omstream.hh>

namespace cr {

// OpenMesh's readers and writers are singletons with state, and its log streams are global:
// one call at a time.
inline std::mutex& openMeshMutex() {
  static std::mutex m;
  return m;
}

// Collects what OpenMesh logs during one call instead of letting it reach the terminal; our own
// report says what was dropped, and a failure quotes the log's first line.
class OpenMeshLogCapture {
 public:
  OpenMeshLogCapture() {
    for (size_t k = 0; k < streams_.size(); ++k) {
      for (size_t t = 0; t < targets_.size(); ++t) wasConnected_[k][t] = streams_[k]->disconnect(*targets_[t]);
      streams_[k]->connect(log_);
    }
  }
  ~OpenMeshLogCapture() {
    for (size_t k = 0; k < streams_.size(); ++k) {
      streams_[k]->flush();
      streams_[k]->disconnect(log_);
      for (size_t t = 0; t < targets_.size(); ++t)
        if (wasConnected_[k][t]) streams_[k]->connect(*targets_[t]);
    }
  }
  OpenMeshLogCapture(const OpenMeshLogCapture&) = delete;
  OpenMeshLogCapture& operator=(const OpenMeshLogCapture&) = delete;

  std::string firstLine() {
    for (auto* s : streams_) s->flush();
    const std::string text = log_.str();
    std::string_view line = std::string_view(text).substr(0, text.find('\n'));
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.front()))) line.remove_prefix(1);
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.remove_suffix(1);
    return std::string(line);
  }

 private:
  std::array<OpenMesh::mostream*, 3> streams_ = {&::omerr(), &::omlog(), &::omout()};
  std::array<std::ostream*, 3> targets_ = {&std::cerr, &std::clog, &std::cout};
  std::array<std::array<bool, 3>, 3> wasConnected_{};
  std::ostringstream log_;
};

}  // namespace cr
