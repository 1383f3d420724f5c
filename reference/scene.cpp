// SPDX-License-Identifier: MIT
#include <cuberelief/reference/scene.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <nlohmann/json.hpp>

#include <cuberelief/mesh/mesh.h>
#include <cuberelief/representation/ccr_format.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>
#include <cuberelief/util/stopwatch.h>

namespace cr {

namespace fs = std::filesystem;
using nlohmann::json;

const char* materialTypeName(MaterialType t) {
  switch (t) {
    case MaterialType::Mirror: return "mirror";
    case MaterialType::Glass: return "glass";
    default: return "diffuse";
  }
}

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

std::string objectLabel(size_t index, const std::string& name) {
  const std::string label = "object " + std::to_string(index);
  return name.empty() || name == label ? label : label + " (\"" + name + "\")";
}

namespace {

// Errors name the file and where in it: "scene.json: object 2 ("bunny"): transform.scale: ...".
struct Where {
  const std::string& path;
  std::string at;
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(ExitCode::BadInput, path + ": " + (at.empty() ? "" : at + ": ") + what);
  }
  Where sub(const std::string& field) const {
    return {path, at.empty() ? field : at + ": " + field};
  }
};

float number(const json& v, const Where& w) {
  if (!v.is_number()) w.fail("expected a number, found " + v.dump());
  const double d = v.get<double>();
  // Scene coordinates share the mesh reader's bound on magnitudes (and no NaN or Inf).
  if (!std::isfinite(d) || std::abs(d) > 1e15)
    w.fail("expected a finite number, found " + v.dump());
  return float(d);
}

glm::vec3 vec3(const json& v, const Where& w) {
  if (!v.is_array() || v.size() != 3) w.fail("expected an array of 3 numbers, found " + v.dump());
  return {number(v[0], w), number(v[1], w), number(v[2], w)};
}

glm::vec3 unitVec3(const json& v, const Where& w) {
  const glm::vec3 d = vec3(v, w);
  const float len = glm::length(d);
  if (!(len > 0.0f) || !std::isfinite(len)) w.fail("expected a nonzero vector, found " + v.dump());
  return d / len;
}

void checkKeys(const json& o, std::initializer_list<const char*> keys, const Where& w) {
  for (auto it = o.begin(); it != o.end(); ++it)
    if (std::none_of(keys.begin(), keys.end(), [&](const char* k) { return it.key() == k; })) {
      std::string list;
      for (const char* k : keys) list += std::string(list.empty() ? "" : ", ") + k;
      w.fail("unknown key '" + it.key() + "' (expected " + list + ")");
    }
}

SceneMaterial parseMaterial(const json& m, const Where& w) {
  if (!m.is_object()) w.fail("expected an object, found " + m.dump());
  checkKeys(m, {"type", "color", "ior"}, w);
  SceneMaterial mat;
  if (m.contains("type")) {
    const json& t = m["type"];
    if (t == "diffuse")
      mat.type = MaterialType::Diffuse;
    else if (t == "mirror")
      mat.type = MaterialType::Mirror;
    else if (t == "glass")
      mat.type = MaterialType::Glass;
    else
      w.sub("type").fail("expected \"diffuse\", \"mirror\" or \"glass\", found " + t.dump());
  }
  if (m.contains("color")) {
    const glm::vec3 c = vec3(m["color"], w.sub("color"));
    if (glm::any(glm::lessThan(c, glm::vec3(0.0f))) ||
        glm::any(glm::greaterThan(c, glm::vec3(1.0f))))
      w.sub("color").fail("expected components in [0, 1], found " + m["color"].dump());
    mat.color = c;
  }
  if (m.contains("ior")) {
    mat.ior = number(m["ior"], w.sub("ior"));
    // The range the CLI's --ior accepts: vacuum to beyond diamond.
    if (mat.ior < 1.0f || mat.ior > 4.0f)
      w.sub("ior").fail("expected a value in [1, 4], found " + m["ior"].dump());
  }
  return mat;
}

glm::mat4 parseTransform(const json& t, const Where& w) {
  if (!t.is_object()) w.fail("expected an object, found " + t.dump());
  checkKeys(t, {"translate", "rotate_deg", "scale", "matrix"}, w);
  if (t.contains("matrix")) {
    if (t.size() != 1) w.fail("'matrix' excludes translate, rotate_deg and scale");
    const json& m = t["matrix"];
    const Where wm = w.sub("matrix");
    if (!m.is_array() || m.size() != 4) wm.fail("expected 4 rows of 4 numbers");
    glm::mat4 out(1.0f);
    for (int r = 0; r < 4; ++r) {
      if (!m[size_t(r)].is_array() || m[size_t(r)].size() != 4)
        wm.fail("expected 4 rows of 4 numbers");
      for (int c = 0; c < 4; ++c)
        out[c][r] = number(m[size_t(r)][size_t(c)], wm);  // rows as written
    }
    if (out[0][3] != 0.0f || out[1][3] != 0.0f || out[2][3] != 0.0f || out[3][3] != 1.0f)
      wm.fail("expected an affine matrix (last row 0 0 0 1)");
    return out;
  }
  // Applied to the object in the order scale, rotate, translate.
  glm::mat4 s(1.0f), r(1.0f), tr(1.0f);
  if (t.contains("scale")) {
    const json& v = t["scale"];
    s = glm::scale(glm::mat4(1.0f),
                   v.is_array() ? vec3(v, w.sub("scale")) : glm::vec3(number(v, w.sub("scale"))));
  }
  if (t.contains("rotate_deg")) {
    const json& v = t["rotate_deg"];
    const Where wr = w.sub("rotate_deg");
    if (v.is_object()) {
      checkKeys(v, {"axis", "angle"}, wr);
      if (!v.contains("axis") || !v.contains("angle"))
        wr.fail("expected {\"axis\": [x, y, z], \"angle\": degrees}");
      r = glm::rotate(glm::mat4(1.0f), glm::radians(number(v["angle"], wr.sub("angle"))),
                      unitVec3(v["axis"], wr.sub("axis")));
    } else {
      // Euler angles in degrees about x, then y, then z (world axes).
      const glm::vec3 e = glm::radians(vec3(v, wr));
      r = glm::rotate(glm::mat4(1.0f), e.z, glm::vec3(0, 0, 1)) *
          glm::rotate(glm::mat4(1.0f), e.y, glm::vec3(0, 1, 0)) *
          glm::rotate(glm::mat4(1.0f), e.x, glm::vec3(1, 0, 0));
    }
  }
  if (t.contains("translate"))
    tr = glm::translate(glm::mat4(1.0f), vec3(t["translate"], w.sub("translate")));
  return tr * r * s;
}

// A transform whose linear part cannot be inverted flattens the object (and its normals' inverse
// transpose does not exist); one near that loses the hit points to rounding.
void checkInvertible(const glm::mat4& m, const Where& w) {
  const glm::mat3 a(m);
  const float scale = std::max({glm::length(a[0]), glm::length(a[1]), glm::length(a[2])});
  const float det = glm::determinant(a);
  if (!std::isfinite(det) || !(std::abs(det) > 1e-6f * scale * scale * scale))
    w.fail("the transform is not invertible (determinant " + std::to_string(det) + ")");
}

std::string resolvePath(const json& v, const std::string& base, const Where& w) {
  if (!v.is_string() || v.get<std::string>().empty())
    w.fail("expected a file path, found " + v.dump());
  const fs::path p(v.get<std::string>());
  return (p.is_absolute() ? p : fs::path(base) / p).lexically_normal().string();
}

void parseSize(const json& v, SceneDesc& d, const Where& w) {
  if (v.is_string()) {
    try {
      parseImageSize(v.get<std::string>(), d.width, d.height);
    } catch (const Error& e) {
      w.fail(e.what());
    }
    return;
  }
  if (!v.is_array() || v.size() != 2 || !v[0].is_number_integer() || !v[1].is_number_integer())
    w.fail("expected \"WxH\" or [w, h], found " + v.dump());
  const int64_t a = v[0].get<int64_t>(), b = v[1].get<int64_t>();
  if (a < 1 || b < 1 || a > kMaxImageSide || b > kMaxImageSide)
    w.fail("expected sizes in [1, " + std::to_string(kMaxImageSide) + "], found " + v.dump());
  d.width = int(a);
  d.height = int(b);
}

}  // namespace

SceneDesc parseScene(const json& j, const std::string& path, const std::string& base_dir) {
  const Where top{path, ""};
  if (!j.is_object()) top.fail("expected a JSON object at the top level");
  checkKeys(j, {"camera", "size", "objects", "ground", "light"}, top);
  SceneDesc d;
  d.path = path;
  if (j.contains("size")) parseSize(j["size"], d, top.sub("size"));
  if (j.contains("camera")) {
    const json& c = j["camera"];
    const Where wc = top.sub("camera");
    if (!c.is_object()) wc.fail("expected an object, found " + c.dump());
    if (c.contains("view")) {
      checkKeys(c, {"view"}, wc);
      const json& v = c["view"];
      if (!v.is_number_integer() || v.get<int64_t>() < 0 || v.get<int64_t>() >= kStandardViewCount)
        wc.sub("view").fail("expected a standard view 0.." +
                            std::to_string(kStandardViewCount - 1) + ", found " + v.dump());
      d.view = int(v.get<int64_t>());
    } else {
      checkKeys(c, {"eye", "target", "up", "fov_deg"}, wc);
      if (!c.contains("eye") || !c.contains("target"))
        wc.fail(
            "expected {\"view\": K} or {\"eye\": [..], \"target\": [..], \"up\": [..], "
            "\"fov_deg\": ..}");
      Camera cam;
      cam.eye = vec3(c["eye"], wc.sub("eye"));
      cam.target = vec3(c["target"], wc.sub("target"));
      if (c.contains("up")) cam.up = unitVec3(c["up"], wc.sub("up"));
      if (c.contains("fov_deg")) cam.fov_y_deg = number(c["fov_deg"], wc.sub("fov_deg"));
      if (!(cam.fov_y_deg > 0.0f && cam.fov_y_deg < 180.0f))
        wc.sub("fov_deg").fail("expected a field of view in (0, 180) degrees");
      const glm::vec3 view = cam.target - cam.eye;
      if (!(glm::length(view) > 0.0f)) wc.fail("eye and target are the same point");
      if (!(glm::length(glm::cross(view, cam.up)) > 1e-6f * glm::length(view)))
        wc.fail("up is parallel to the view direction");
      d.camera = cam;
    }
  }
  if (j.contains("light")) d.light = unitVec3(j["light"], top.sub("light"));
  if (!j.contains("objects") || !j["objects"].is_array() || j["objects"].empty())
    top.fail("expected \"objects\": a non-empty array");
  const json& objs = j["objects"];
  for (size_t i = 0; i < objs.size(); ++i) {
    const json& o = objs[i];
    SceneObject obj;
    obj.name = "object " + std::to_string(i);
    if (o.is_object() && o.contains("name") && o["name"].is_string())
      obj.name = o["name"].get<std::string>();
    const Where w{path, objectLabel(i, obj.name)};
    if (!o.is_object()) w.fail("expected an object, found " + o.dump());
    checkKeys(o, {"name", "mesh", "model", "transform", "material"}, w);
    if (o.contains("mesh")) obj.mesh = resolvePath(o["mesh"], base_dir, w.sub("mesh"));
    if (o.contains("model")) obj.model = resolvePath(o["model"], base_dir, w.sub("model"));
    if (obj.mesh.empty() && obj.model.empty()) w.fail("has neither a mesh nor a model");
    if (o.contains("transform")) obj.transform = parseTransform(o["transform"], w.sub("transform"));
    checkInvertible(obj.transform, w.sub("transform"));
    if (o.contains("material")) obj.material = parseMaterial(o["material"], w.sub("material"));
    d.objects.push_back(std::move(obj));
  }
  if (j.contains("ground")) {
    const json& g = j["ground"];
    const Where wg = top.sub("ground");
    if (!g.is_object()) wg.fail("expected an object, found " + g.dump());
    checkKeys(g, {"height", "point", "normal", "size", "material"}, wg);
    SceneGround ground;
    if (g.contains("height") && g.contains("point"))
      wg.fail("'height' and 'point' exclude each other");
    if (g.contains("height")) ground.point = {0.0f, number(g["height"], wg.sub("height")), 0.0f};
    if (g.contains("point")) ground.point = vec3(g["point"], wg.sub("point"));
    if (g.contains("normal")) ground.normal = unitVec3(g["normal"], wg.sub("normal"));
    if (g.contains("size")) {
      ground.size = number(g["size"], wg.sub("size"));
      if (!(ground.size > 0.0f)) wg.sub("size").fail("expected a positive size");
    }
    if (g.contains("material")) ground.material = parseMaterial(g["material"], wg.sub("material"));
    d.ground = ground;
  }
  return d;
}

SceneDesc loadSceneFile(const std::string& path) {
  std::string bytes;
  try {
    bytes = readFileBytes(path);
  } catch (const Error& e) {
    throw Error(ExitCode::BadInput, std::string("scene ") + e.what());
  }
  json j;
  try {
    j = json::parse(bytes);
  } catch (const json::exception& e) {
    throw Error(ExitCode::BadInput, path + ": not valid JSON (" + e.what() + ")");
  }
  return parseScene(j, path, fs::path(path).parent_path().string());
}

Camera sceneCamera(const SceneDesc& desc, const Bounds3& bounds) {
  if (desc.camera) {
    Camera c = *desc.camera;
    c.width = desc.width;
    c.height = desc.height;
    return c;
  }
  return standardView(desc.view, bounds, desc.width, desc.height);
}

// ---------------------------------------------------------------------------------------------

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
  Rgb8Image img;
  img.width = result.camera.width;
  img.height = result.camera.height;
  const size_t n = size_t(img.width) * size_t(img.height);
  img.rgb.resize(n * 3);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 256), [&](const auto& range) {
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const Ray& r = primary.rays[i];
      const Hit& h = primary.hits[i];
      glm::vec3 c = sky(r.d);
      if (h.hit) {
        const SceneMaterial& m = scene.material(h.object);
        const glm::vec3 tint = m.color.value_or(glm::vec3(1.0f));
        if (m.type == MaterialType::Diffuse) {
          c = direct(scene, r, h);
        } else if (m.type == MaterialType::Mirror) {
          c = tint * seenBy(scene, reflected, i);
        } else {
          // Schlick's approximation of the Fresnel reflectance at the entry.
          const float r0 = std::pow((m.ior - 1.0f) / (m.ior + 1.0f), 2.0f);
          const float cosI = std::abs(glm::dot(h.n, r.d));
          const float f = std::clamp(r0 + (1.0f - r0) * std::pow(1.0f - cosI, 5.0f), 0.0f, 1.0f);
          c = f * seenBy(scene, reflected, i) + (1.0f - f) * tint * seenBy(scene, refracted, i);
        }
      }
      for (int k = 0; k < 3; ++k) img.rgb[i * 3 + size_t(k)] = toSrgb8(c[k]);
    }
  });
  return img;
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
