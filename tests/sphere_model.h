// SPDX-License-Identifier: MIT
// A unit icosphere and its representation at a given grid and texture size: the model most
// search and raster tests check against the analytic sphere.
#pragma once
#include <utility>

#include <cuberelief/construction/construction.h>
#include <cuberelief/construction/embree_scene.h>
#include <cuberelief/mesh/mesh.h>
#include <cuberelief/mesh/procedural.h>
#include <cuberelief/representation/representation.h>

namespace cr::test {

inline constexpr float kSphereRadius = 1.0f;

// A mesh and the representation built from it.
struct MeshModel {
  Mesh mesh;
  Representation rep;
};

// `subdivisions`: the makeIcosphere level (each level quarters the triangles' area).
inline MeshModel buildSphereModel(int grid, int tex, int subdivisions) {
  static EmbreeDevice device;
  MeshModel m{makeIcosphere(subdivisions, kSphereRadius), {}};
  BuildOptions o;
  o.grid = grid;
  o.texture_size = tex;
  m.rep = buildRepresentation(m.mesh, o, device);
  return m;
}

}  // namespace cr::test
