// SPDX-License-Identifier: MIT
#include <cuberelief/render/camera.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>

namespace cr {

namespace {

struct Basis {
  glm::vec3 right, up, forward;
  float tan_half_y, aspect;
};

Basis cameraBasis(const Camera& c) {
  Basis b{};
  b.forward = glm::normalize(c.target - c.eye);
  b.right = glm::normalize(glm::cross(b.forward, c.up));
  b.up = glm::cross(b.right, b.forward);
  b.tan_half_y = std::tan(glm::radians(c.fov_y_deg) * 0.5f);
  b.aspect = float(c.width) / float(c.height);
  return b;
}

}  // namespace

Ray Camera::generateRay(int x, int y) const {
  const Basis b = cameraBasis(*this);
  const float sx = (2.0f * (float(x) + 0.5f) / float(width) - 1.0f) * b.tan_half_y * b.aspect;
  const float sy = (1.0f - 2.0f * (float(y) + 0.5f) / float(height)) * b.tan_half_y;
  Ray r;
  r.o = eye;
  r.d = glm::normalize(b.forward + sx * b.right + sy * b.up);
  r.tmin = 0.0f;
  r.tmax = std::numeric_limits<float>::infinity();
  return r;
}

std::vector<Ray> Camera::generateRays() const {
  const Basis b = cameraBasis(*this);
  std::vector<Ray> rays(size_t(width) * size_t(height));
  for (int y = 0; y < height; ++y) {
    const float sy = (1.0f - 2.0f * (float(y) + 0.5f) / float(height)) * b.tan_half_y;
    for (int x = 0; x < width; ++x) {
      const float sx = (2.0f * (float(x) + 0.5f) / float(width) - 1.0f) * b.tan_half_y * b.aspect;
      Ray& r = rays[size_t(y) * size_t(width) + size_t(x)];
      r.o = eye;
      r.d = glm::normalize(b.forward + sx * b.right + sy * b.up);
      r.tmin = 0.0f;
      r.tmax = std::numeric_limits<float>::infinity();
    }
  }
  return rays;
}

Camera standardView(int index, const Bounds3& bounds, int width, int height) {
  if (index < 0 || index >= kStandardViewCount)
    throw Error(ExitCode::Usage, "view " + std::to_string(index) + " does not exist (0.." +
                                     std::to_string(kStandardViewCount - 1) + ")");
  static const glm::vec3 kAxis[6] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                     {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
  glm::vec3 dir;
  if (index < 6) {
    dir = kAxis[index];
  } else {
    const int k = index - 6;
    dir = glm::normalize(
        glm::vec3((k & 4) ? -1.0f : 1.0f, (k & 2) ? -1.0f : 1.0f, (k & 1) ? -1.0f : 1.0f));
  }
  Camera c;
  c.width = width;
  c.height = height;
  c.fov_y_deg = 40.0f;
  c.target = bounds.center();
  const float radius = 0.5f * bounds.diagonal();
  // The narrower of the two fields of view decides the distance at which the sphere fits.
  const float half_y = glm::radians(c.fov_y_deg) * 0.5f;
  const float half_x = std::atan(std::tan(half_y) * float(width) / float(height));
  const float half = std::min(half_x, half_y);
  const float distance = 1.05f * radius / std::sin(half);
  c.eye = c.target + dir * distance;
  // Looking along +-y the y axis cannot be "up"; use z there, y elsewhere.
  c.up = (std::abs(dir.y) > 0.99f) ? glm::vec3(0, 0, dir.y > 0 ? -1.0f : 1.0f) : glm::vec3(0, 1, 0);
  return c;
}

std::string standardViewName(int index) {
  static const char* kNames[6] = {"+x", "-x", "+y", "-y", "+z", "-z"};
  if (index < 6) return kNames[index];
  const int k = index - 6;
  std::string s;
  s += (k & 4) ? "-x" : "+x";
  s += (k & 2) ? "-y" : "+y";
  s += (k & 1) ? "-z" : "+z";
  return s;
}

nlohmann::json cameraToJson(const Camera& c) {
  auto v = [](const glm::vec3& p) { return nlohmann::json::array({p.x, p.y, p.z}); };
  return {{"eye", v(c.eye)},          {"target", v(c.target)}, {"up", v(c.up)},
          {"fov_y_deg", c.fov_y_deg}, {"width", c.width},      {"height", c.height}};
}

Camera cameraFromJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(ExitCode::BadInput, path + ": cannot open camera file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error(ExitCode::BadInput, path + ": not valid JSON (" + e.what() + ")");
  }
  auto vec = [&](const char* key) {
    if (!j.contains(key) || !j[key].is_array() || j[key].size() != 3)
      throw Error(ExitCode::BadInput, path + ": camera field '" + key + "' must be [x, y, z]");
    glm::vec3 p;
    for (int i = 0; i < 3; ++i) {
      if (!j[key][i].is_number() || !std::isfinite(j[key][i].get<double>()))
        throw Error(ExitCode::BadInput,
                    path + ": camera field '" + key + "' must be finite numbers");
      p[i] = j[key][i].get<float>();
    }
    return p;
  };
  auto num = [&](const char* key, double lo, double hi) {
    if (!j.contains(key) || !j[key].is_number())
      throw Error(ExitCode::BadInput, path + ": camera field '" + key + "' must be a number");
    const double x = j[key].get<double>();
    if (!(x >= lo && x <= hi))
      throw Error(ExitCode::BadInput, path + ": camera field '" + key + "' = " + std::to_string(x) +
                                          " is outside [" + std::to_string(lo) + ", " +
                                          std::to_string(hi) + "]");
    return x;
  };
  Camera c;
  c.eye = vec("eye");
  c.target = vec("target");
  c.up = vec("up");
  c.fov_y_deg = float(num("fov_y_deg", 1.0, 179.0));
  c.width = int(num("width", 1, kMaxImageSide));
  c.height = int(num("height", 1, kMaxImageSide));
  if (glm::length(c.target - c.eye) <= 0.0f)
    throw Error(ExitCode::BadInput, path + ": camera eye and target coincide");
  if (glm::length(glm::cross(glm::normalize(c.target - c.eye), c.up)) < 1e-6f)
    throw Error(ExitCode::BadInput, path + ": camera up is parallel to the view direction");
  return c;
}

void writeCameraJson(const Camera& c, const std::string& path) {
  writeFileAtomic(path, cameraToJson(c).dump(2) + "\n");
}

void parseImageSize(const std::string& text, int& width, int& height) {
  int w = 0, h = 0;
  char x = 0, rest = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &rest) != 3 || (x != 'x' && x != 'X') ||
      w < 1 || h < 1 || w > kMaxImageSide || h > kMaxImageSide)
    throw Error(ExitCode::Usage, "--size '" + text + "' must be WxH with 1 <= W, H <= " +
                                     std::to_string(kMaxImageSide));
  width = w;
  height = h;
}

std::vector<int> parseViewList(const std::string& s) {
  std::vector<int> views;
  if (s == "all") {
    for (int v = 0; v < kStandardViewCount; ++v) views.push_back(v);
    return views;
  }
  std::stringstream ss(s);
  std::string item;
  auto bad = [&](const std::string& why) {
    return Error(ExitCode::Usage, "--views '" + s + "': " + why + " (views are 0.." +
                                      std::to_string(kStandardViewCount - 1) + ", or all)");
  };
  while (std::getline(ss, item, ',')) {
    int a = 0, b = 0;
    char dash = 0;
    std::istringstream is(item);
    if (is >> a) {
      if (is >> dash) {
        if (dash != '-' || !(is >> b)) throw bad("'" + item + "' is not a view or range");
      } else {
        b = a;
      }
    } else {
      throw bad("'" + item + "' is not a view or range");
    }
    if (!is.eof() && is.peek() != EOF) throw bad("'" + item + "' is not a view or range");
    if (a < 0 || b >= kStandardViewCount || a > b) throw bad("'" + item + "' is out of range");
    for (int v = a; v <= b; ++v) views.push_back(v);
  }
  if (views.empty()) throw bad("no views");
  return views;
}

}  // namespace cr
