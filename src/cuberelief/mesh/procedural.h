// SPDX-License-Identifier: MIT
// Meshes made in code, so tests need no files. All closed, outward-facing, CCW.
#pragma once
#include <span>
#include <utility>

#include <cuberelief/mesh/mesh.h>

namespace cr {

// Subdivided icosahedron projected on the sphere; 20 * 4^level faces.
Mesh makeIcosphere(int level, float radius = 1.0f, glm::vec3 center = glm::vec3(0.0f));
// Torus around the z axis: major radius R, minor r, `nu` x `nv` quads split in two.
Mesh makeTorus(float R, float r, int nu, int nv, glm::vec3 center = glm::vec3(0.0f));
// Axis-aligned box [lo, hi], each face split in `n` x `n` quads.
Mesh makeBox(glm::vec3 lo, glm::vec3 hi, int n = 1);
// Several such boxes, {lo, hi} each, in one mesh (separate pieces; bounds set).
Mesh makeBoxes(std::span<const std::pair<glm::vec3, glm::vec3>> boxes, int n = 1);
// Icosphere whose vertices are displaced radially by amplitude * sin-based bumps of the given
// frequency; a "bumpy" closed surface with many small slopes.
Mesh makeBumpySphere(int level, float radius, float amplitude, float frequency);

}  // namespace cr
