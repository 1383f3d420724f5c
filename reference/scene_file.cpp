// SPDX-License-Identifier: MIT
// Scene files read and checked into a SceneDesc (scene_file.h): every field's type and range,
// each error naming the file and the object or field at fault.
#include <cuberelief/reference/scene_file.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <initializer_list>

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>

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

}  // namespace cr
