// SPDX-License-Identifier: MIT
// Scenes: several meshes and relief models, each placed by a transform and given a material, on an
// optional ground plane, traced through one Embree top-level scene (README "Scenes"; the file is
// read by scene_file.h).
//
//   SceneDesc desc = loadSceneFile("scene.json");          // cr::Error naming file and object
//   SceneBackend backend(device, desc, SceneMode::Mesh);   // or Relief, or Auto (model if given)
//   RenderResult r = renderAll(backend, sceneCamera(desc, backend.bounds()), backend.integrator());
//   Rgb8Image img = shadeScene(r, backend);                // materials, lights and shadow rays
//
// Every distinct mesh file is one child triangle scene and every distinct .ccr one child scene of
// its ReliefGeometry, whatever the number of objects using it (so instances share the BVH and the
// maps); each object is an Embree instance of its child with its object-to-world transform; the
// ground is two triangles in the top scene. Hits are in world space, with Hit::object the index of
// the object in the file (the ground is object objects.size()).
#pragma once
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <embree3/rtcore.h>
#include <glm/glm.hpp>
#include <nlohmann/json_fwd.hpp>

#include <cuberelief/reference/embree_backend.h>
#include <cuberelief/reference/relief_geometry.h>
#include <cuberelief/reference/scene_file.h>
#include <cuberelief/render/aov.h>
#include <cuberelief/render/camera.h>
#include <cuberelief/render/integrator.h>
#include <cuberelief/representation/representation.h>

namespace cr {

// What each object is traced as.
enum class SceneMode {
  Auto,    // the model where an object has one, else its mesh
  Mesh,    // every object's mesh (an object without one is an error)
  Relief,  // every object's model (an object without one is an error)
};
SceneMode parseSceneMode(const std::string& s);  // "auto", "mesh", "relief"; cr::Error(Usage)
const char* sceneModeName(SceneMode m);

class SceneBackend final : public RayBackend, private EmbreeHitSink {
 public:
  // Loads the meshes and models the mode needs (each file once) and builds the scenes. Throws
  // cr::Error naming the scene file and object for an object the mode cannot trace, a
  // non-invertible transform, or a file that does not load.
  SceneBackend(EmbreeDevice& device, const SceneDesc& desc, SceneMode mode,
               EmbreeCall call = EmbreeCall::Auto);
  ~SceneBackend() override;
  SceneBackend(const SceneBackend&) = delete;
  SceneBackend& operator=(const SceneBackend&) = delete;

  std::string name() const override { return std::string("scene-") + sceneModeName(mode_); }
  void trace(std::span<const Ray> rays, std::span<Hit> hits, const BatchHints& hints) override;

  // True when something lies on o + t d for t in (tmin, tmax] (shadow rays; rtcOccluded1).
  bool occluded(const glm::vec3& o, const glm::vec3& d, float tmin, float tmax) const;

  const SceneDesc& desc() const { return desc_; }
  SceneMode mode() const { return mode_; }
  // World bounds of the objects (the ground left out, so a large ground does not shrink them in a
  // standard view), from the meshes' bounds or the models' source bounds, transformed.
  const Bounds3& bounds() const { return bounds_; }
  // The material of Hit::object (the ground's for objects.size()).
  const SceneMaterial& material(uint32_t object) const;
  // Options for renderAll: every hit refracts with its object's index of refraction.
  IntegratorOptions integrator() const;
  // Counts for the progress lines and stats.json.
  size_t meshFiles() const { return meshes_.size(); }
  size_t modelFiles() const { return models_.size(); }
  size_t triangles() const;  // of the objects traced as meshes, per instance, and the ground
  const std::vector<const Representation*> models() const;
  double buildSeconds() const { return build_seconds_; }

 private:
  struct MeshChild;
  struct ModelChild;
  struct Instance {
    bool relief = false;
    const MeshChild* mesh = nullptr;
    const ModelChild* model = nullptr;
    InstanceTransform xf;
  };
  void fill(const Ray& ray, const EmbreeHitRecord& record, Hit& hit) const override;

  EmbreeDevice& device_;
  SceneDesc desc_;
  SceneMode mode_;
  EmbreeCall call_;
  std::map<std::string, std::unique_ptr<MeshChild>> meshes_;
  std::map<std::string, std::unique_ptr<ModelChild>> models_;
  std::vector<Instance> instances_;            // per object
  std::map<unsigned, uint32_t> objectOfInst_;  // instance geometry ID in the top scene -> object
  unsigned groundGeom_ = RTC_INVALID_GEOMETRY_ID;
  glm::vec3 groundNormal_{0.0f, 1.0f, 0.0f};
  SceneMaterial groundMaterial_;
  Bounds3 bounds_;
  RTCScene scene_ = nullptr;
  double build_seconds_ = 0.0;
};

// What a person looks at: diffuse objects lit by the scene's light with a shadow ray through the
// same scene (and an ambient term), mirrors showing the reflected hit so shaded, glass a Schlick
// Fresnel mix of the reflected hit and of the refracted ray leaving it.
Rgb8Image shadeScene(const RenderResult& result, const SceneBackend& scene);

// The "scene" block of stats.json and report.json.
nlohmann::json sceneJson(const SceneBackend& scene);

}  // namespace cr
