// SPDX-License-Identifier: MIT
// What the subcommands share beyond their options (cli_util.h).
#include "cli_util.h"

#include <cstdio>

#include <unistd.h>

#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>
#include "comparison.h"

namespace cr::cmd {

namespace fs = std::filesystem;

void addOutputFolder(CLI::App& sub, std::string& out) {
  sub.add_option("-o,--output", out, "Output folder")->required();
}

void addModelFile(CLI::App& sub, std::string& model) {
  sub.add_option("model", model, "Representation file (.ccr)")->required();
}

void addSourceMesh(CLI::App& sub, std::string& mesh) {
  sub.add_option("mesh", mesh, "Source mesh (PLY, OFF, OBJ, STL)")->required();
}

void addIorOption(CLI::App& sub, float& ior) {
  sub.add_option("--ior", ior, "Index of refraction of the object")
      ->default_val(1.5f)
      ->check(CLI::Range(1.0f, 4.0f));
}

void addEmbreeConfigOption(CLI::App& sub, std::string& config) {
  sub.add_option(
      "--embree-config", config,
      "Embree device configuration, e.g. isa=avx2 to pin the ISA for reproducible images");
}

void addNoHtmlFlag(CLI::App& sub, bool& no_html) {
  sub.add_flag("--no-html", no_html, "Write report.json and images, not index.html");
}

void addGlCliOptions(CLI::App& sub, GlCliOptions& o, const std::string& when) {
  sub.add_option(
         "--gl-device", o.device,
         "EGL device" + when + ": auto, surfaceless, or an index (cuberelief_gl_probe --list)")
      ->default_val("auto");
  sub.add_flag("--gl-debug", o.debug,
               "Debug GL context" + when + "; prints GL errors and high-severity messages");
}

GlOptions resolveGlCliOptions(const GlCliOptions& o) {
  GlOptions gl;
  gl.device = parseGlDeviceOption(o.device);
  gl.debug = o.debug;
  return gl;
}

void writeJsonFile(const fs::path& path, const nlohmann::json& j) {
  writeFileAtomic(path.string(), j.dump(2) + "\n");
}

void finishReport(const std::string& out, const std::string& file, bool no_html) {
  std::printf("wrote %s/%s\n", out.c_str(), file.c_str());
  if (!no_html && writeHtmlReport({out}, out))
    std::printf("report: %s\n", (fs::absolute(out) / "index.html").string().c_str());
}

void printWroteRenderOutputs(const std::string& out) {
  std::printf(
      "wrote %s/{camera.json, primary.exr, reflected.exr, refracted.exr, shaded.png, stats.json}\n",
      out.c_str());
}

nlohmann::json modelBytesJson(const ModelBytes& b) {
  return {
      {"maps", b.maps},
      {"tables", b.tables},
      {"skip", b.skip},
      {"total", b.total},
      {"mesh", b.mesh},
      {"file", b.file},
      {"total_over_mesh", b.mesh ? nlohmann::json(b.totalOverMesh()) : nlohmann::json(nullptr)}};
}

std::string percentOrDash(const nlohmann::json& v) {
  if (v.is_null()) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.3f%%", 100.0 * v.get<double>());
  return b;
}

void openGlContext(std::optional<GlContext>& context, const GlOptions& gl,
                   const std::string& without) {
  try {
    context.emplace(gl);
  } catch (const Error& e) {
    if (e.code() != ExitCode::NoGL) throw;
    throw Error(ExitCode::NoGL, std::string(e.what()) + " (" + without + ")");
  }
  std::printf("GL: %s, %s (%s)\n", context->renderer().c_str(), context->version().c_str(),
              context->eglDescription().c_str());
}

void printSevereGlMessages(const GlContext& context) {
  if (context.debug() && context.hasSevereDebugMessages())
    std::fprintf(stderr, "cuberelief: GL reported:\n%s\n",
                 context.describeSevereDebugMessages().c_str());
}

ProgressBar::ProgressBar() : enabled_(::isatty(STDERR_FILENO) == 1) {}

void ProgressBar::start(const std::string& label) {
  std::lock_guard<std::mutex> lock(mutex_);
  label_ = label;
  t0_ = Clock::now();
  last_ = t0_;
  drawn_ = false;
}

void ProgressBar::update(size_t done, size_t total) {
  if (!enabled_ || total == 0) return;
  std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return;  // another worker is drawing; skipping a frame is fine
  const auto now = Clock::now();
  if (now - t0_ < std::chrono::seconds(1) || (now - last_ < kFrame && done < total)) return;
  last_ = now;
  const int width = 30;
  const int filled = int(double(done) / double(total) * width);
  std::fprintf(stderr, "\r%s [%s%s] %3d%% (%zu/%zu faces)", label_.c_str(),
               std::string(size_t(filled), '#').c_str(),
               std::string(size_t(width - filled), '.').c_str(), int(100.0 * done / total), done,
               total);
  std::fflush(stderr);
  drawn_ = true;
}

void ProgressBar::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (enabled_ && drawn_) std::fprintf(stderr, "\r\033[K");
  drawn_ = false;
}

}  // namespace cr::cmd
