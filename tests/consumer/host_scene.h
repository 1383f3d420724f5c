// SPDX-License-Identifier: MIT
// The host renderer of the consumer test (host_scene.cpp): the host's own Embree scene holding a
// relief model as user geometry.
#pragma once
#include <string>

#include <cuberelief/mesh/mesh.h>
#include <cuberelief/representation/representation.h>

// Renders a ground plane and two instances of `rep` (the representation of `mesh`) with shadows,
// writes the image to `png_path`, and checks it against the same scene with the mesh's triangles
// under the instances. Prints what it measured; true when every check holds.
bool renderHostScene(const cr::Mesh& mesh, const cr::Representation& rep,
                     const std::string& png_path);
