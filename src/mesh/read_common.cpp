// SPDX-License-Identifier: MIT
// What the mesh file readers share, once per file or on an error (read_common.h): the places
// messages name, the coordinate rule, the header-count checks and the joining of faces.
#include "read_common.h"

#include <cuberelief/util/format.h>

namespace cr::meshread {

namespace {

// The last record of a text file may lack its newline.
constexpr int64_t kMissingLastNewline = 1;

}  // namespace

std::string vertexPlace(int64_t vertex, int64_t line) {
  std::string s = "vertex " + std::to_string(vertex);
  if (line > 0) s += " (line " + std::to_string(line) + ")";
  return s;
}

std::string facePlace(int64_t face, int64_t line) {
  std::string s = "face " + std::to_string(face);
  if (line > 0) s += " (line " + std::to_string(line) + ")";
  return s;
}

void checkCoordinate(const std::string& path, double v, std::string_view text,
                     const std::string& place) {
  if (!std::isfinite(v))
    badInput(path, place + " has coordinate '" + std::string(text) + "', which is NaN or infinite");
  if (std::abs(v) > double(kMaxCoordinate))
    badInput(path, place + " has coordinate " + std::string(text) +
                       ", beyond the limit of 1e18 in magnitude (Embree drops such vertices)");
}

void checkHeaderCounts(const std::string& path, int64_t available,
                       const std::vector<HeaderCount>& counts) {
  for (const HeaderCount& c : counts) {
    if (c.count <= 0 || c.minBytes <= 0) continue;
    if (c.count <= (available + kMissingLastNewline) / c.minBytes) continue;
    // In double, so a product of an absurd count and a record size cannot overflow.
    badInput(path,
             "header says " + std::to_string(c.count) + " " + c.what + ", which need at least " +
                 formatBytes(double(c.count) * double(c.minBytes)) + ", but the file holds only " +
                 formatBytes(double(available)) + " (corrupt header or truncated file)");
  }
}

void checkIndexRange(const std::string& path, int64_t count, const char* what) {
  if (count > kMaxIndexCount)
    badInput(path, "holds " + std::to_string(count) + " " + what +
                       ", more than the 4294967295 that 32-bit indices address");
}

std::string truncatedVertices(int64_t header, int64_t held) {
  return "is truncated: the header says " + std::to_string(header) + " vertices, the file holds " +
         std::to_string(held);
}

void joinFaces(const std::string& path, std::vector<FaceList>& parts, PolygonSoup& soup) {
  size_t polygons = 0, corners = 0;
  for (const FaceList& p : parts) {
    polygons += p.sizes.size();
    corners += p.corners.size();
    soup.report.dropped_invalid += p.refused;
    soup.report.clamped_colors += p.clampedColors;
  }
  checkIndexRange(path, int64_t(corners), "polygon corners");
  soup.starts.assign(1, 0);
  soup.starts.reserve(polygons + 1);
  soup.corners.reserve(corners);
  for (FaceList& p : parts) {
    for (uint32_t n : p.sizes) soup.starts.push_back(soup.starts.back() + n);
    soup.corners.insert(soup.corners.end(), p.corners.begin(), p.corners.end());
    p = FaceList();
  }
  soup.report.loaded_polygons = int64_t(soup.polygonCount());
}

}  // namespace cr::meshread
