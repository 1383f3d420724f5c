// SPDX-License-Identifier: MIT
// Scene files (README "Scenes"): the JSON that places meshes and relief models by transforms,
// gives them materials, and names a ground plane, a light and a camera, read and checked into a
// SceneDesc. scene.h traces what it describes.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json_fwd.hpp>

#include <cuberelief/render/camera.h>
#include <cuberelief/util/bounds.h>

namespace cr {

enum class MaterialType { Diffuse, Mirror, Glass };
const char* materialTypeName(MaterialType t);

struct SceneMaterial {
  MaterialType type = MaterialType::Diffuse;
  std::optional<glm::vec3> color;  // linear RGB; unset: the surface's own (vertex or stored) color
  float ior = 1.5f;                // glass; outside every object is vacuum (1.0)
};

struct SceneObject {
  std::string name;           // "name" in the file, else "object K"
  std::string mesh;           // resolved path, empty if none
  std::string model;          // resolved .ccr path, empty if none
  glm::mat4 transform{1.0f};  // object to world
  SceneMaterial material;
};

struct SceneGround {
  glm::vec3 point{0.0f};
  glm::vec3 normal{0.0f, 1.0f, 0.0f};  // unit; the plane's front side
  float size = 0.0f;  // side of the square; 0: 2.5 times the objects' largest world extent
  SceneMaterial material;
};

struct SceneDesc {
  std::string path;  // the scene file, for messages
  std::vector<SceneObject> objects;
  std::optional<SceneGround> ground;
  // The camera: a standard view framing the objects' world bounds, or an explicit one.
  int view = 0;
  std::optional<Camera> camera;  // explicit eye/target/up/fov_deg (its size is width x height)
  int width = 512, height = 512;
  glm::vec3 light{-0.4f, -1.0f, -0.3f};  // direction the light travels, unit (towards -y: down)
};

// "object 2 (\"bunny\")": how messages name an object of the file.
std::string objectLabel(size_t index, const std::string& name);

// Parses the scene JSON (README "Scenes"); relative paths are resolved against base_dir.
// Throws cr::Error(BadInput) naming `path` and the object (index and name) or field at fault.
SceneDesc parseScene(const nlohmann::json& j, const std::string& path, const std::string& base_dir);
// Reads and parses a scene file; cr::Error(BadInput) for a missing, unreadable or malformed file.
SceneDesc loadSceneFile(const std::string& path);

// The camera the scene names: its explicit one, or standard view `view` framing `bounds`, at
// width x height.
Camera sceneCamera(const SceneDesc& desc, const Bounds3& bounds);

}  // namespace cr
