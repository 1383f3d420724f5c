// SPDX-License-Identifier: MIT
#include <cuberelief/cells/cases.h>

#include <algorithm>
#include <stdexcept>

#include <tbb/parallel_for.h>

namespace cr {

namespace {

constexpr uint8_t faceBit(int f) { return uint8_t(1u << f); }
constexpr uint8_t kNone = 0;

// The canonical form of each base case (the table in cases.h), in the order of BaseCase.
struct CanonicalCase {
  const char* name;
  uint8_t external;  // external faces
  int kind;          // glsl::kProjection*
  glm::vec3 origin;  // paper default: CoP / point on the axis / point on the plane
  glm::bvec3 free;   // coordinates of origin a fitted projection may move
};

const CanonicalCase kCanonical[kBaseCaseCount] = {
    {"0", kAllFaces, glsl::kProjectionPerspective, {0.5f, 0.5f, 0.5f}, {true, true, true}},
    {"1",
     uint8_t(kAllFaces & ~faceBit(4)),
     glsl::kProjectionPerspective,
     {0.5f, 0.5f, 0.0f},
     {true, true, false}},
    {"2a",
     uint8_t(kAllFaces & ~(faceBit(0) | faceBit(2))),
     glsl::kProjectionPerspective,
     {0.0f, 0.0f, 0.5f},
     {false, false, true}},
    // Axial: only the axis' position across z matters, so origin.z stays at the middle.
    {"2b",
     uint8_t(kAllFaces & ~(faceBit(4) | faceBit(5))),
     glsl::kProjectionAxial,
     {0.5f, 0.5f, 0.5f},
     {true, true, false}},
    {"3a",
     uint8_t(kAllFaces & ~(faceBit(0) | faceBit(4) | faceBit(5))),
     glsl::kProjectionAxial,
     {0.0f, 0.5f, 0.5f},
     {false, true, false}},
    {"3b",
     uint8_t(kAllFaces & ~(faceBit(0) | faceBit(2) | faceBit(4))),
     glsl::kProjectionPerspective,
     {0.0f, 0.0f, 0.0f},
     {false, false, false}},
    {"4a",
     uint8_t(faceBit(4) | faceBit(5)),
     glsl::kProjectionPlanar,
     {0.5f, 0.5f, 0.5f},
     {false, false, true}},
    // 4b's axis must be the edge opposite the external one: any other axis parallel to it has
    // points on both of its sides across x or y, which would project onto an internal face.
    {"4b",
     uint8_t(faceBit(1) | faceBit(3)),
     glsl::kProjectionAxial,
     {0.0f, 0.0f, 0.5f},
     {false, false, false}},
    // Parallel: origin on the opposite face, where the projection lines end (projection.glsl).
    {"5", faceBit(5), glsl::kProjectionParallel, {0.5f, 0.5f, 0.0f}, {false, false, false}},
    {"6", kNone, glsl::kProjectionPerspective, {0.5f, 0.5f, 0.5f}, {true, true, true}},
};

// Axis, plane normal or DoP of every canonical case (cases.h: all along z).
const glm::vec3 kCanonicalAxis(0.0f, 0.0f, 1.0f);

std::array<CubeRotation, 24> makeRotations() {
  std::array<CubeRotation, 24> out{};
  size_t count = 0;
  const int perms[6][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {0, 2, 1}, {2, 1, 0}, {1, 0, 2}};
  const int permSign[6] = {1, 1, 1, -1, -1, -1};
  for (int p = 0; p < 6; ++p)
    for (int s = 0; s < 8; ++s) {
      int sx = (s & 1) ? -1 : 1, sy = (s & 2) ? -1 : 1, sz = (s & 4) ? -1 : 1;
      if (permSign[p] * sx * sy * sz != 1) continue;  // reflections
      const int sign[3] = {sx, sy, sz};
      CubeRotation r;
      r.matrix = glm::mat3(0.0f);
      // Canonical axis i goes to axis perms[p][i], scaled by sign[i]; glm is column-major.
      for (int i = 0; i < 3; ++i) r.matrix[i][perms[p][i]] = float(sign[i]);
      for (int f = 0; f < 6; ++f) {
        int axis = f / 2, side = f % 2;
        int dir = (side == 1 ? 1 : -1) * sign[axis];
        r.face[size_t(f)] = uint8_t(2 * perms[p][axis] + (dir > 0 ? 1 : 0));
      }
      out[count++] = r;
    }
  if (count != 24) throw std::logic_error("cube rotations: expected 24");
  return out;
}

struct CaseTable {
  std::array<FaceConfiguration, 64> entries;
  CaseTable() {
    std::array<bool, 64> found{};
    for (int c = 0; c < kBaseCaseCount; ++c)
      for (size_t r = 0; r < 24; ++r) {
        uint8_t mask = rotateFaceMask(cubeRotations()[r], kCanonical[c].external);
        if (found[mask]) {  // keep the first rotation in cubeRotations()' order
          if (entries[mask].baseCase != BaseCase(c))
            throw std::logic_error("case table: two base cases share a configuration");
          continue;
        }
        found[mask] = true;
        entries[mask] = {BaseCase(c), uint8_t(r)};
      }
    if (!std::all_of(found.begin(), found.end(), [](bool b) { return b; }))
      throw std::logic_error("case table: the ten orbits do not cover the 64 configurations");
  }
};

const CaseTable& caseTable() {
  static const CaseTable table;
  return table;
}

}  // namespace

const char* baseCaseName(BaseCase c) { return kCanonical[int(c)].name; }

const std::array<CubeRotation, 24>& cubeRotations() {
  static const std::array<CubeRotation, 24> rotations = makeRotations();
  return rotations;
}

uint8_t rotateFaceMask(const CubeRotation& r, uint8_t mask) {
  uint8_t out = 0;
  for (int f = 0; f < 6; ++f)
    if (mask & faceBit(f)) out |= faceBit(r.face[size_t(f)]);
  return out;
}

glm::vec3 rotateDirection(const CubeRotation& r, glm::vec3 d) { return r.matrix * d; }

glm::vec3 rotateCellPoint(const CubeRotation& r, glm::vec3 q) {
  return rotateDirection(r, q - glm::vec3(0.5f)) + glm::vec3(0.5f);
}

const FaceConfiguration& classifyFaces(uint8_t externalMask) {
  return caseTable().entries[externalMask & kAllFaces];
}

uint8_t canonicalExternalMask(BaseCase c) { return kCanonical[int(c)].external; }

int projectionKind(BaseCase c) { return kCanonical[int(c)].kind; }

glsl::CellProjection paperProjection(uint8_t externalMask) {
  const FaceConfiguration& fc = classifyFaces(externalMask);
  const CanonicalCase& cc = kCanonical[int(fc.baseCase)];
  const CubeRotation& rot = cubeRotations()[fc.rotation];
  glsl::CellProjection p;
  p.kind = cc.kind;
  p.domainMask = domainFaceMask(externalMask & kAllFaces);
  p.origin = rotateCellPoint(rot, cc.origin);
  p.axis = rotateDirection(rot, kCanonicalAxis);
  return p;
}

glm::bvec3 freeOriginCoordinates(uint8_t externalMask) {
  const FaceConfiguration& fc = classifyFaces(externalMask);
  const CanonicalCase& cc = kCanonical[int(fc.baseCase)];
  const glm::mat3& m = cubeRotations()[fc.rotation].matrix;
  glm::bvec3 free(false);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (m[i][j] != 0.0f) free[j] = cc.free[i];  // canonical axis i lies along the cell's axis j
  return free;
}

glsl::CellProjection fittedProjection(uint8_t externalMask, glm::vec3 target) {
  glsl::CellProjection p = paperProjection(externalMask);
  glm::bvec3 free = freeOriginCoordinates(externalMask);
  for (int i = 0; i < 3; ++i)
    if (free[i]) p.origin[i] = glm::clamp(target[i], kFitMargin, 1.0f - kFitMargin);
  return p;
}

std::vector<glsl::CellProjection> buildCellProjections(const CellComplex& cells, const Mesh& mesh,
                                                       ProjectionFit fit) {
  std::vector<glsl::CellProjection> out(cells.greyCount());
  tbb::parallel_for(size_t(0), out.size(), [&](size_t g) {
    uint8_t ext = cells.externalFaces[g];
    out[g] = fit == ProjectionFit::Centroid
                 ? fittedProjection(ext, greyCellGeometryCentroid(cells, mesh, g))
                 : paperProjection(ext);
  });
  return out;
}

}  // namespace cr
