// SPDX-License-Identifier: MIT
// The scene backend (scene.h): the Embree top-level scene of the objects' instances and the
// ground, the hits it fills, and the image a person looks at, shaded with the scene's materials
// and light.
#include <cuberelief/reference/scene.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include <cuberelief/mesh/mesh.h>
#include <cuberelief/render/shading.h>
#include <cuberelief/representation/ccr_format.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/stopwatch.h>

namespace cr {

using nlohmann::json;

SceneMode parseSceneMode(const std::string& s) {
  if (s == "auto") return SceneMode::Auto;
  if (s == "mesh") return SceneMode::Mesh;
  if (s == "relief") return SceneMode::Relief;
  throw Error(ExitCode::Usage, "--as '" + s + "' must be mesh, relief or auto");
}

const char* sceneModeName(SceneMode m) {
  switch (m) {
    case SceneMode::Mesh: return "mesh";
    case SceneMode::Relief: return "relief";
    default: return "auto";
  }
}

struct SceneBackend::MeshChild {
  Mesh mesh;
  std::unique_ptr<EmbreeScene> scene;
};

struct SceneBackend::ModelChild {
  Representation rep;
  std::unique_ptr<ReliefGeometry> geometry;
  RTCScene scene = nullptr;
  ~ModelChild() {
    if (scene) rtcReleaseScene(scene);
  }
};

namespace {

Bounds3 transformBounds(const Bounds3& b, const glm::mat4& m) {
  Bounds3 out;
  for (int k = 0; k < 8; ++k) {
    const glm::vec3 c((k & 1) ? b.hi.x : b.lo.x, (k & 2) ? b.hi.y : b.lo.y,
                      (k & 4) ? b.hi.z : b.lo.z);
    out.extend(glm::vec3(m * glm::vec4(c, 1.0f)));
  }
  return out;
}

}  // namespace

SceneBackend::SceneBackend(EmbreeDevice& device, const SceneDesc& desc, SceneMode mode,
                           EmbreeCall call)
    : device_(device), desc_(desc), mode_(mode), call_(call) {
  const auto t0 = std::chrono::steady_clock::now();
  instances_.resize(desc_.objects.size());
  for (size_t i = 0; i < desc_.objects.size(); ++i) {
    const SceneObject& o = desc_.objects[i];
    const std::string where = desc_.path + ": " + objectLabel(i, o.name);
    const bool relief = mode == SceneMode::Relief || (mode == SceneMode::Auto && !o.model.empty());
    if (relief && o.model.empty())
      throw Error(ExitCode::BadInput, where + " has no model to trace as relief (--as relief)");
    if (!relief && o.mesh.empty())
      throw Error(ExitCode::BadInput, where + " has no mesh to trace as a mesh (--as mesh)");
    Instance& inst = instances_[i];
    inst.relief = relief;
    inst.xf = InstanceTransform(o.transform);
    // The file's own message names it and the cause; the scene's names the object using it.
    try {
      if (relief) {
        auto& child = models_[o.model];
        if (!child) {
          child = std::make_unique<ModelChild>();
          child->rep = loadRepresentation(o.model);
          child->geometry = std::make_unique<ReliefGeometry>(child->rep);
          child->scene = rtcNewScene(device.get());
          child->geometry->attach(device.get(), child->scene);
          rtcCommitScene(child->scene);
          device.throwIfError("Embree could not build the relief geometry of " + o.model);
        }
        inst.model = child.get();
        // Files written before the source bounds were recorded have the grid's instead.
        Bounds3 own = child->rep.source_bounds;
        if (own.empty()) {
          own.extend(child->rep.grid_lo);
          own.extend(child->rep.grid_lo + child->rep.cell_size * float(child->rep.grid_n));
        }
        const Bounds3 b = transformBounds(own, o.transform);
        bounds_.extend(b.lo);
        bounds_.extend(b.hi);
      } else {
        auto& child = meshes_[o.mesh];
        if (!child) {
          child = std::make_unique<MeshChild>();
          child->mesh = loadMesh(o.mesh);
          child->scene = std::make_unique<EmbreeScene>(device, child->mesh);
        }
        inst.mesh = child.get();
        const Bounds3 b = transformBounds(child->mesh.bounds, o.transform);
        bounds_.extend(b.lo);
        bounds_.extend(b.hi);
      }
    } catch (const Error& e) {
      throw Error(e.code(), where + ": " + e.what());
    }
  }

  scene_ = rtcNewScene(device.get());
  for (size_t i = 0; i < instances_.size(); ++i) {
    const Instance& inst = instances_[i];
    const unsigned id =
        attachInstance(device.get(), scene_,
                       inst.relief ? inst.model->scene : inst.mesh->scene->get(), inst.xf.toWorld);
    objectOfInst_[id] = uint32_t(i);
  }
  if (desc_.ground) {
    const SceneGround& g = *desc_.ground;
    groundNormal_ = g.normal;
    groundMaterial_ = g.material;
    const glm::vec3 e = bounds_.extent();
    const float size = g.size > 0.0f ? g.size : 2.5f * std::max({e.x, e.y, e.z});
    // Two axes in the plane; the square is centred on the objects' centre projected onto it.
    const glm::vec3 n = g.normal;
    const glm::vec3 a = glm::normalize(std::abs(n.x) < 0.9f ? glm::cross(n, glm::vec3(1, 0, 0))
                                                            : glm::cross(n, glm::vec3(0, 1, 0)));
    const glm::vec3 b = glm::cross(n, a);
    const glm::vec3 c = bounds_.center() - glm::dot(bounds_.center() - g.point, n) * n;
    const float h = 0.5f * size;
    RTCGeometry geom = rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                          RTC_FORMAT_FLOAT3, 3 * sizeof(float), 4));
    const glm::vec3 corners[4] = {c - h * a - h * b, c + h * a - h * b, c + h * a + h * b,
                                  c - h * a + h * b};
    for (int k = 0; k < 4; ++k)
      for (int m = 0; m < 3; ++m) v[3 * k + m] = corners[k][m];
    auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), 2));
    // Counter-clockwise seen from the normal's side: (a, b, n) is right-handed.
    const unsigned tris[6] = {0, 1, 2, 0, 2, 3};
    std::copy(tris, tris + 6, idx);
    rtcCommitGeometry(geom);
    groundGeom_ = rtcAttachGeometry(scene_, geom);
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(scene_);
  device.throwIfError(desc_.path + ": Embree could not build the scene");
  build_seconds_ = secondsSince(t0);
}

SceneBackend::~SceneBackend() {
  if (scene_) rtcReleaseScene(scene_);
}

const SceneMaterial& SceneBackend::material(uint32_t object) const {
  if (object < desc_.objects.size()) return desc_.objects[object].material;
  return groundMaterial_;
}

IntegratorOptions SceneBackend::integrator() const {
  IntegratorOptions o;
  o.ior_of = [this](const Hit& h) { return material(h.object).ior; };
  return o;
}

size_t SceneBackend::triangles() const {
  size_t n = desc_.ground ? 2 : 0;
  for (const Instance& i : instances_)
    if (!i.relief) n += i.mesh->mesh.faceCount();
  return n;
}

const std::vector<const Representation*> SceneBackend::models() const {
  std::vector<const Representation*> out;
  for (const auto& [path, m] : models_) out.push_back(&m->rep);
  return out;
}

void SceneBackend::trace(std::span<const Ray> rays, std::span<Hit> hits, const BatchHints& hints) {
  traceEmbreeScene(scene_, call_, rays, hits, hints, *this);
  device_.throwIfError("Embree failed while tracing " + std::to_string(rays.size()) +
                       " rays through the scene " + desc_.path);
}

bool SceneBackend::occluded(const glm::vec3& o, const glm::vec3& d, float tmin, float tmax) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  setRtcRay(rh, o, d, tmin, tmax);
  rtcOccluded1(scene_, &ctx, &rh.ray);
  return rh.ray.tfar < 0.0f;  // Embree sets tfar to -inf when something is in the way
}

void SceneBackend::fill(const Ray& ray, const EmbreeHitRecord& rec, Hit& hit) const {
  hit.hit = true;
  hit.t = rec.t;
  hit.prim = rec.prim;
  hit.samples = 0.0f;
  if (rec.inst == RTC_INVALID_GEOMETRY_ID) {  // the ground, in the top scene
    hit.object = uint32_t(desc_.objects.size());
    hit.p = ray.o + rec.t * ray.d;
    hit.n = hit.ng = groundNormal_;
    hit.color = groundMaterial_.color.value_or(glm::vec3(0.8f));
    return;
  }
  const uint32_t object = objectOfInst_.at(rec.inst);
  const Instance& inst = instances_[object];
  if (inst.relief) {
    fillReliefHit(*inst.model->geometry, inst.xf, ray, rec, hit);
  } else {
    // As EmbreeBackend::fill, in object space, then to the world: the point from the barycentrics
    // lies on the triangle to float precision (which the secondary rays' offsets rely on).
    const Mesh& m = inst.mesh->mesh;
    const glm::uvec3 tri = m.triangles[rec.prim];
    const glm::vec3 p0 = m.positions[tri.x], p1 = m.positions[tri.y], p2 = m.positions[tri.z];
    const float w = 1.0f - rec.u - rec.v;
    hit.p = glm::vec3(inst.xf.toWorld * glm::vec4(w * p0 + rec.u * p1 + rec.v * p2, 1.0f));
    hit.ng = glm::normalize(inst.xf.normalToWorld * glm::cross(p1 - p0, p2 - p0));
    const glm::vec3 n =
        inst.xf.normalToWorld * inst.mesh->scene->interpolate(m.normals, rec.prim, rec.u, rec.v);
    const float len = glm::length(n);
    hit.n = len > 0.0f ? n / len : hit.ng;
    hit.color = inst.mesh->scene->interpolate(m.colors, rec.prim, rec.u, rec.v);
  }
  hit.object = object;
  if (const auto& c = desc_.objects[object].material.color) hit.color = *c;
}

// ---------------------------------------------------------------------------------------------

namespace {

glm::vec3 sky(const glm::vec3& d) {
  const float len = glm::length(d);
  const float up = len > 0.0f ? 0.5f * (d.y / len + 1.0f) : 0.5f;
  return glm::mix(glm::vec3(0.9f, 0.9f, 0.92f), glm::vec3(0.45f, 0.6f, 0.85f), up);
}

// The light's share that reaches a diffuse hit: an ambient quarter plus the cosine term where the
// shadow ray reaches the light.
constexpr float kAmbient = 0.25f;

glm::vec3 direct(const SceneBackend& scene, const Ray& r, const Hit& h) {
  const glm::vec3 toLight = -scene.desc().light;
  glm::vec3 n = h.n;
  if (glm::dot(n, r.d) > 0.0f) n = -n;  // the side the ray sees
  float lit = 0.0f;
  const float cosL = glm::dot(n, toLight);
  if (cosL > 0.0f) {
    glm::vec3 ng = h.ng;
    if (glm::dot(ng, r.d) > 0.0f) ng = -ng;
    const glm::vec3 o = offsetRayOrigin(h.p, ng);
    if (!scene.occluded(o, toLight, 0.0f, std::numeric_limits<float>::infinity())) lit = cosL;
  }
  return h.color * (kAmbient + (1.0f - kAmbient) * lit);
}

// What a secondary ray sees: the sky, or its hit lit directly (mirror and glass hits too: one
// bounce is what the passes hold).
glm::vec3 seenBy(const SceneBackend& scene, const RayPass& pass, size_t i) {
  const Ray& r = pass.rays[i];
  if (!(r.tmax > r.tmin)) return glm::vec3(0.0f);
  return pass.hits[i].hit ? direct(scene, r, pass.hits[i]) : sky(r.d);
}

}  // namespace

Rgb8Image shadeScene(const RenderResult& result, const SceneBackend& scene) {
  const RayPass& primary = result.pass(RayKind::Primary);
  const RayPass& reflected = result.pass(RayKind::Reflected);
  const RayPass& refracted = result.pass(RayKind::Refracted);
  return shadePixels(result.camera, [&](size_t i) {
    const Ray& r = primary.rays[i];
    const Hit& h = primary.hits[i];
    if (!h.hit) return sky(r.d);
    const SceneMaterial& m = scene.material(h.object);
    const glm::vec3 tint = m.color.value_or(glm::vec3(1.0f));
    if (m.type == MaterialType::Diffuse) return direct(scene, r, h);
    if (m.type == MaterialType::Mirror) return tint * seenBy(scene, reflected, i);
    // Schlick's approximation of the Fresnel reflectance at the entry.
    const float f = schlickFresnel(std::abs(glm::dot(h.n, r.d)), m.ior);
    return f * seenBy(scene, reflected, i) + (1.0f - f) * tint * seenBy(scene, refracted, i);
  });
}

json sceneJson(const SceneBackend& scene) {
  json objects = json::array();
  for (size_t i = 0; i < scene.desc().objects.size(); ++i) {
    const SceneObject& o = scene.desc().objects[i];
    objects.push_back({{"index", i},
                       {"name", o.name},
                       {"mesh", o.mesh.empty() ? json(nullptr) : json(o.mesh)},
                       {"model", o.model.empty() ? json(nullptr) : json(o.model)},
                       {"material", materialTypeName(o.material.type)},
                       {"ior", o.material.ior}});
  }
  return {
      {"file", scene.desc().path},
      {"mode", sceneModeName(scene.mode())},
      {"backend", scene.name()},
      {"objects", objects},
      {"ground", scene.desc().ground.has_value()},
      {"ground_object", scene.desc().ground ? json(scene.desc().objects.size()) : json(nullptr)},
      {"mesh_files", scene.meshFiles()},
      {"model_files", scene.modelFiles()},
      {"triangles", scene.triangles()},
      {"build_seconds", scene.buildSeconds()},
      {"bounds",
       {{"lo", {scene.bounds().lo.x, scene.bounds().lo.y, scene.bounds().lo.z}},
        {"hi", {scene.bounds().hi.x, scene.bounds().hi.y, scene.bounds().hi.z}}}}};
}

}  // namespace cr
