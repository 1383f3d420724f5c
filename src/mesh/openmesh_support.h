// SPDX-License-Identifier: MIT
// What every call into OpenMesh needs (read_stl.cpp, mesh_write.cpp, subdivide.cpp): one call at
// a time, and its log kept off the terminal.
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
// report says what was dropped, and a failure quotes the log's first line. Taken with
// openMeshMutex held.
//
// OpenMesh's log streams are moved off the terminal once per process, onto one buffer that each
// capture empties: mostream::disconnect forgets its wrapper of the target without deleting it
// (16 bytes a call, found by LeakSanitizer in the fuzz targets), so connecting and disconnecting
// per call leaked on every load. The first redirection's three forgotten wrappers of std::cerr,
// std::clog and std::cout are the one leak left, suppressed by name (tests/lsan.supp).
class OpenMeshLogCapture {
 public:
  OpenMeshLogCapture() { reset(); }
  ~OpenMeshLogCapture() {
    for (auto* s : streams()) s->flush();
    reset();
  }
  OpenMeshLogCapture(const OpenMeshLogCapture&) = delete;
  OpenMeshLogCapture& operator=(const OpenMeshLogCapture&) = delete;

  std::string firstLine() {
    for (auto* s : streams()) s->flush();
    const std::string text = sink().str();
    std::string_view line = std::string_view(text).substr(0, text.find('\n'));
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.front())))
      line.remove_prefix(1);
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back())))
      line.remove_suffix(1);
    return std::string(line);
  }

 private:
  static std::array<OpenMesh::mostream*, 3> streams() {
    return {&::omerr(), &::omlog(), &::omout()};
  }
  static std::ostringstream& sink() {
    static std::ostringstream log;
    static const bool redirected = [] {
      for (OpenMesh::mostream* s : streams()) {
        for (std::ostream* target : {&std::cerr, &std::clog, &std::cout}) s->disconnect(*target);
        s->connect(log);
      }
      return true;
    }();
    (void)redirected;
    return log;
  }
  static void reset() {
    sink().str("");
    sink().clear();
  }
};

}  // namespace cr
