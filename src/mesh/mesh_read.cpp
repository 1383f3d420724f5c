// SPDX-License-Identifier: MIT
// Reading mesh files into a PolygonSoup (mesh_read.h): the file's bytes, and the reader its
// extension names. Each format has its own file (read_off.cpp, read_ply.cpp, read_obj.cpp,
// read_stl.cpp); read_common.h has what they share, among it the checks that every header count
// and every record pass.
#include <cuberelief/mesh/mesh_read.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string_view>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cuberelief/util/fileutil.h>
#include "read_common.h"

namespace cr {

namespace fs = std::filesystem;

namespace {

using meshread::badInput;

// A file's bytes, mapped where the file is a regular one (a read into fresh memory costs a page
// fault per 4 KiB, a quarter of a second for a 74 MB mesh here; a populated read-only mapping of
// the page cache a tenth of that), read otherwise.
class FileBytes {
 public:
  explicit FileBytes(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) badInput(path, std::string("cannot be opened (") + std::strerror(errno) + ")");
    struct stat st {};
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
      void* p = ::mmap(nullptr, size_t(st.st_size), PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
      if (p != MAP_FAILED) {
        map_ = p;
        bytes_ = std::string_view(static_cast<const char*>(p), size_t(st.st_size));
        ::close(fd);
        return;
      }
    }
    // Not mappable (a pipe, an empty file): read to the end.
    char buf[1 << 16];
    for (;;) {
      const ssize_t got = ::read(fd, buf, sizeof buf);
      if (got == 0) break;
      if (got < 0) {
        if (errno == EINTR) continue;
        const int err = errno;
        ::close(fd);
        badInput(path, std::string("cannot be read (") + std::strerror(err) + ")");
      }
      copy_.append(buf, size_t(got));
    }
    ::close(fd);
    bytes_ = copy_;
  }
  ~FileBytes() {
    if (map_) ::munmap(map_, bytes_.size());
  }
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;
  std::string_view bytes() const { return bytes_; }

 private:
  void* map_ = nullptr;
  std::string copy_;
  std::string_view bytes_;
};

}  // namespace

PolygonSoup readMeshFile(const std::string& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec && ec != std::errc::no_such_file_or_directory)
    badInput(path, "cannot be accessed (" + ec.message() + ")");
  if (!fs::exists(st)) badInput(path, "does not exist");
  if (fs::is_directory(st))
    badInput(path, "is a directory, not a mesh file (cannot be read as one)");
  const std::string ext = lowerExtension(path);
  if (::access(path.c_str(), R_OK) != 0)
    badInput(path, std::string("cannot be opened (") + std::strerror(errno) + ")");
  if (!hasMeshExtension(path))
    badInput(path,
             (ext.empty() ? std::string("has no extension") : "has unknown format '." + ext + "'") +
                 "; expected .ply, .off, .obj or .stl");

  PolygonSoup soup;
  std::optional<meshread::FileScan> scan;
  {  // the file's bytes are freed before OpenMesh reads it again
    const FileBytes file(path);
    const std::string_view data = file.bytes();
    if (data.empty()) badInput(path, "is empty (0 bytes)");
    if (ext == "off") {
      soup = meshread::readOff(path, data);
    } else if (ext == "ply") {
      soup = meshread::readPly(path, data);
    } else if (ext == "obj") {
      soup = meshread::readObjText(path, data);
    } else {
      scan = meshread::scanStl(path, data);
    }
  }
  if (scan) soup = meshread::readWithOpenMesh(path, ext, *scan);
  soup.report.path = path;
  soup.report.format = ext;
  return soup;
}

}  // namespace cr
