// SPDX-License-Identifier: MIT
// What the subcommands share beyond their options: the option groups several of them take (the
// output folder, the input files, the GL device), writing JSON and index.html, the messages every
// render writes, and opening GL with a hint at the option that works without it.
#pragma once
#include <chrono>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cuberelief/gl/gl_context.h>
#include <cuberelief/search/model_bytes.h>

namespace cr::cmd {

// -o,--output: the folder a command writes its outputs into (required).
void addOutputFolder(CLI::App& sub, std::string& out);
// The positional .ccr file a command reads (required).
void addModelFile(CLI::App& sub, std::string& model);
// The positional mesh a comparison's reference traces (required).
void addSourceMesh(CLI::App& sub, std::string& mesh);
// --ior: the object's index of refraction, 1.5 unless told.
void addIorOption(CLI::App& sub, float& ior);
// --embree-config: the Embree device's configuration string.
void addEmbreeConfigOption(CLI::App& sub, std::string& config);
// --no-html: a comparison's report.json and images without index.html.
void addNoHtmlFlag(CLI::App& sub, bool& no_html);

// --gl-device and --gl-debug as given, for the commands that open GL (build's GPU sampler, the
// relief backend).
struct GlCliOptions {
  std::string device = "auto";
  bool debug = false;
};
// Adds --gl-device and --gl-debug; `when` (" for --sampler gpu", or empty) says when they apply.
void addGlCliOptions(CLI::App& sub, GlCliOptions& o, const std::string& when);
// The context they ask for; throws cr::Error(Usage) on a bad --gl-device.
GlOptions resolveGlCliOptions(const GlCliOptions& o);

// `j` as indented JSON with a final newline, written atomically.
void writeJsonFile(const std::filesystem::path& path, const nlohmann::json& j);

// How a command that writes a report ends: says it wrote out/file, then writes out/index.html
// from it (writeHtmlReport) unless `no_html`, and says where that is.
void finishReport(const std::string& out, const std::string& file, bool no_html);

// The line a render's outputs end with: the files trace-ref, render and trace-scene write.
void printWroteRenderOutputs(const std::string& out);

// A model's bytes (model_bytes.h) as `info --json` and the reports write them: an object with
// "maps", "tables", "skip", "total", "mesh", "file" and "total_over_mesh".
nlohmann::json modelBytesJson(const ModelBytes& b);

// A fraction of report.json as a percentage with three decimals, "-" where it is null.
std::string percentOrDash(const nlohmann::json& v);

// Creates the GL context in `context` and prints its renderer, version and EGL device. Where there
// is no GL (ExitCode::NoGL) the error says `without`: what to run instead.
void openGlContext(std::optional<GlContext>& context, const GlOptions& gl,
                   const std::string& without);

// A debug context's high-severity messages on stderr, if it has any.
void printSevereGlMessages(const GlContext& context);

// A one-line progress bar on stderr, only when stderr is a terminal (logs get the per-stage lines
// on stdout and nothing else), and only once a stage has run for a second. update() may be called
// from worker threads.
class ProgressBar {
 public:
  ProgressBar();
  void start(const std::string& label);
  void update(size_t done, size_t total);
  void finish();

 private:
  using Clock = std::chrono::steady_clock;
  static constexpr std::chrono::milliseconds kFrame{100};
  bool enabled_;
  std::mutex mutex_;
  std::string label_;
  Clock::time_point t0_, last_;
  bool drawn_ = false;
};

}  // namespace cr::cmd
