// SPDX-License-Identifier: MIT
// The ten base cases of a G cell's face configuration (paper section 3.2, Figure 4) and the
// projection each one gets. The 64 configurations of external faces fall, under the 24 proper
// rotations of the cube, into ten orbits; each orbit has one canonical configuration, and a cell's
// projection is the canonical case's projection rotated onto the cell. The canonical forms (faces
// numbered as in projection.glsl, 0:-x 1:+x 2:-y 3:+y 4:-z 5:+z; int = internal, ext = external):
//
//   case  count  canonical form                   projection (paper defaults)
//   0     1      all six ext                      perspective from the cell center
//   1     6      int -z                           perspective from the middle of -z
//   2a    12     int -x,-y (int. edge x=y=0)      perspective from the edge's middle (0,0,.5)
//   2b    3      int -z,+z                        axial, axis x=y=.5 (through middles of -z, +z)
//   3a    12     int -x,-z,+z (int. edges along   axial, axis x=0,y=.5 (through the middles of
//                y at x=0,z=0 and x=0,z=1)        the two internal edges)
//   3b    8      int -x,-y,-z (meeting at 0,0,0)  perspective from the vertex (0,0,0)
//   4a    3      ext -z,+z                        planar, plane z=.5, towards -z or +z
//   4b    12     ext +x,+y (ext. edge x=y=1)      axial, axis x=y=0 (the opposite edge)
//   5     6      ext +z                           parallel along +z
//   6     1      none ext (IG cell)               perspective from the cell center
//
// Every axis, plane normal and DoP is along z in canonical form. Domain faces: the external faces,
// or all six for case 6. With these parameters the projection direction at any point of the closed
// cell never points towards a non-domain face, so every point projects onto a domain face.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include <cuberelief/cells/cells.h>
#include <cuberelief/cells/projection.h>
#include <cuberelief/mesh/mesh.h>

namespace cr {

enum class BaseCase : uint8_t {
  Case0,
  Case1,
  Case2a,
  Case2b,
  Case3a,
  Case3b,
  Case4a,
  Case4b,
  Case5,
  Case6
};
inline constexpr int kBaseCaseCount = 10;
inline constexpr uint8_t kAllFaces = 0x3f;

const char* baseCaseName(BaseCase c);  // "0", "1", "2a", ...

// A proper rotation of the cube about its center: a signed permutation matrix of determinant +1.
struct CubeRotation {
  glm::mat3 matrix;             // entries 0 and +-1: a canonical direction d goes to matrix * d
  std::array<uint8_t, 6> face;  // face[f]: the face that canonical face f is rotated onto
};
// All 24, identity first, in a fixed order.
const std::array<CubeRotation, 24>& cubeRotations();
uint8_t rotateFaceMask(const CubeRotation& r, uint8_t mask);
// Rotation of a cell-local point about the cell center (exact for coordinates 0, 1/2, 1).
glm::vec3 rotateCellPoint(const CubeRotation& r, glm::vec3 q);
glm::vec3 rotateDirection(const CubeRotation& r, glm::vec3 d);

struct FaceConfiguration {
  BaseCase baseCase;
  uint8_t rotation;  // index into cubeRotations(): rotating canonicalExternalMask(baseCase) by it
                     // gives the configuration
};

// For each of the 64 masks of external faces (bit f = face f external).
const FaceConfiguration& classifyFaces(uint8_t externalMask);
uint8_t canonicalExternalMask(BaseCase c);
int projectionKind(BaseCase c);  // glsl::kProjection*
// The external faces, or all six for an IG cell (mask 0).
inline uint8_t domainFaceMask(uint8_t externalMask) {
  return externalMask == 0 ? kAllFaces : externalMask;
}

// The paper's projection for a G cell with these external faces, in cell-local coordinates.
glsl::CellProjection paperProjection(uint8_t externalMask);

// Projection parameters fitted to a target point (the centroid of the cell's geometry), keeping the
// guarantee: only the coordinates of the origin that the case leaves free move (the CoP anywhere in
// the cell for 0 and 6, on the internal face for 1, on the internal edge for 2a; the axis' position
// for 2b and 3a; the plane's height for 4a; nothing for 3b, 4b, 5), each clamped to
// [kFitMargin, 1 - kFitMargin].
glsl::CellProjection fittedProjection(uint8_t externalMask, glm::vec3 target);
// The paper's parameters keep every domain face at least 1/2 cell from the CoP, axis or plane, so
// every texel's projection line is at least 1/2 long; fitted ones keep 1/4. That bounds how much a
// unorm16 distance, a fraction of the line's length, can be coarser than in the paper.
inline constexpr float kFitMargin = 0.25f;
// Which coordinates of the origin fittedProjection may move (true = free), for this mask.
glm::bvec3 freeOriginCoordinates(uint8_t externalMask);

enum class ProjectionFit {
  Paper,     // the paper's parameters (cell center, face and edge middles)
  Centroid,  // origin moved towards the centroid of the cell's geometry (`--cop centroid`)
};

// One projection per G cell, indexed like cells.greyCells.
std::vector<glsl::CellProjection> buildCellProjections(const CellComplex& cells, const Mesh& mesh,
                                                       ProjectionFit fit);

}  // namespace cr
