// SPDX-License-Identifier: MIT
// What a model costs in memory (paper section 4, Table 1's "total size", counted in full): the
// bytes a relief backend holds to search it, against the bytes of the mesh it replaces. The figures
// are those of the GPU backend (relief_gpu.h, whose representationBytes() a test holds equal to
// `total` with the default search); the CPU backend reads the same maps and tables.
#pragma once
#include <cstdint>
#include <string>

#include <cuberelief/representation/representation.h>
#include <cuberelief/search/skip_grid.h>

namespace cr {

// Bytes per G cell in a backend's cell table: the projection's origin and axis and the cell's
// kind, domain mask, first layer and index, three 16-byte vectors (relief_layout.glsl).
inline constexpr uint64_t kModelCellRecordBytes = 48;

struct ModelBytes {
  // The distance and normal codes of every stored crossing and the color (and face point status)
  // of every texel: Representation::mapBytes().
  uint64_t maps = 0;
  // The lookup tables: per grid cell its G index (N^3 words), the G-cell records, one word of
  // crossing layers per domain face.
  uint64_t tables = 0;
  // The skip search's tables (skip_grid.h): per grid cell its entry (N^3 words), per G cell B^3
  // sub-cell codes; 0 when the model is searched without them.
  uint64_t skip = 0;
  uint64_t total = 0;  // maps + tables + skip: everything a backend holds for the model
  // The source mesh at rest: float32 positions and uint32 triangle indices (Mesh::geometryBytes).
  uint64_t mesh = 0;
  uint64_t file = 0;  // the .ccr file's size, when the model came from one (else 0)

  // Sums, for the models of a scene.
  ModelBytes& operator+=(const ModelBytes& o) {
    maps += o.maps, tables += o.tables, skip += o.skip, total += o.total, mesh += o.mesh;
    file += o.file;
    return *this;
  }
  double totalOverMesh() const { return mesh ? double(total) / double(mesh) : 0.0; }
  // "115 MiB (maps 104 MiB, tables 210 KiB, skip 11 MiB), 84.9x the mesh's 1.3 MiB"
  std::string describe() const;
};

// The bytes of `rep` searched with B = `subcells` sub-cells per G cell side (0: the linear search,
// no skip tables); `fileBytes` is reported as it is given.
ModelBytes modelBytes(const Representation& rep, int subcells = kDefaultSubcells,
                      uint64_t fileBytes = 0);

}  // namespace cr
