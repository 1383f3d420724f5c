// SPDX-License-Identifier: MIT
// A model's bytes against its mesh's (paper section 4).
#include <cuberelief/search/model_bytes.h>

#include <cstdio>

#include <cuberelief/util/format.h>

namespace cr {

ModelBytes modelBytes(const Representation& rep, int subcells, uint64_t fileBytes) {
  const uint64_t n = uint64_t(rep.grid_n);
  const uint64_t cells = n * n * n;
  const uint64_t g = rep.cells.size();
  ModelBytes b;
  b.maps = rep.mapBytes();
  b.tables = cells * sizeof(int32_t) + g * kModelCellRecordBytes +
             uint64_t(rep.layer_count) * sizeof(uint32_t);
  const uint64_t s = uint64_t(subcells);
  b.skip = subcells > 0 ? cells * sizeof(int32_t) + g * s * s * s : 0;
  b.total = b.maps + b.tables + b.skip;
  b.mesh =
      rep.stats.source_vertices * 3 * sizeof(float) + rep.stats.source_faces * 3 * sizeof(uint32_t);
  b.file = fileBytes;
  return b;
}

std::string ModelBytes::describe() const {
  std::string s = formatBytes(double(total)) + " (maps " + formatBytes(double(maps)) + ", tables " +
                  formatBytes(double(tables)) + ", skip " + formatBytes(double(skip)) + ")";
  if (mesh == 0) return s + "; the source mesh's size is not recorded";
  char ratio[32];
  std::snprintf(ratio, sizeof ratio, "%.3gx", totalOverMesh());
  return s + ", " + ratio + " the mesh's " + formatBytes(double(mesh));
}

}  // namespace cr
