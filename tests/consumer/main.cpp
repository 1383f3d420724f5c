// SPDX-License-Identifier: MIT
// A host renderer's use of the installed package, as a test: build the representation of a mesh,
// trace one batch of camera rays with the Embree reference and with the relief backend (on the CPU,
// and on the GPU through a headless GL context, compute and fragment paths), and check that the
// relief hits agree with the reference's; then render the host's own Embree scene with the relief
// model in it as user geometry, twice instanced beside a ground plane (host_scene.cpp), write it
// as a PNG (argv[1], else host_scene.png) and check it against the same scene of triangles.
// Exits non-zero when a check fails, or when no GL context can be made (unless
// CUBERELIEF_GL_OPTIONAL=1, as for the GL tests; the GPU part is then skipped).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include <cuberelief/construction/construction.h>
#include <cuberelief/gl/gl_context.h>
#include <cuberelief/gpu/relief_gpu.h>
#include <cuberelief/mesh/procedural.h>
#include <cuberelief/reference/embree_backend.h>
#include <cuberelief/render/camera.h>
#include <cuberelief/search/relief_cpu.h>
#include <cuberelief/search/relief_cpu_env.h>
#include <cuberelief/util/error.h>

#include "host_scene.h"

namespace {

using namespace cr;

// Relief against Embree on the same mesh. The representation samples the mesh's own surface
// (construction traces it with Embree), so hits differ by the map quantization: bilinear
// interpolation between texels 1/64 of a cell apart on a curved surface, the distance code's
// quantum and the refinement's tolerance (1/4096 of a cell), together well under a hundredth
// of a cell. Rays grazing the silhouette may go either way, hence a fraction, not all.
// Measured on llvmpipe and the CPU (sphere, N = 4, T = 64, 96 x 96 rays, 1992 hits, 2026-12-24):
// all 9216 rays the same hit or miss, largest position difference 0.0008 cells on every relief
// backend. The bounds: 2.5x that distance (room for another GL's rounding, which moves the
// refinement's answer by at most its 1/4096-cell interval), and 2 rays of 9216 on the silhouette
// (none measured; room for another ISA's or GPU's rounding to flip a grazing ray or two) and 1
// hit of 1992 beyond the distance.
constexpr double kMinHitAgreement = 0.9997;
constexpr float kPositionTolCells = 0.002f;
constexpr double kMinPositionAgreement = 0.999;

// GPU against CPU relief: the same relief_skip.glsl text on both, which differ only by GLSL's
// rounding latitude (fused multiply-adds, 2.5-ulp divisions). The refinement mostly ends in a
// Newton step on the same interpolated gap (kReliefNewtonTexels there), which lands both on the
// same root to rounding. Measured on llvmpipe (2026-12-24): all 9216 rays the same hit or miss, all
// 1992 hits within 7.2e-7 world units (1.4e-6 cells, a few float ulps at |p| ~ 1) of each other.
// Bounds: 2e-5 cells (1.0e-5 world units, 14x the measured: the rounding of another GPU, scaled
// by a grazing ray's 1 / cos) for all but 3 hits of 1992, which a probe moved across the crossing
// can end at another bracket end within the refinement interval (llvmpipe did on 3 hits when
// this test was written, 2026-12-18); 2 rays of 9216 another hit or miss. A GLSL path that reads
// the maps differently from the C++ one (a texel's offset, a filter's weights) moves most hits by
// far more than 1e-5, and often by less than the refinement interval (4.9e-4 world units), the
// bound before.
constexpr double kMinGpuCpuHitAgreement = 0.9997;
constexpr float kGpuCpuPositionTolCells = 2e-5f;
constexpr double kMinGpuCpuPositionAgreement = 0.998;

struct Agreement {
  double min_hit_agreement;
  float position_tol;  // world units
  double min_position_agreement;
};

// Prints the comparison of two backends' hits on the same rays; true when they agree as `need`
// asks.
bool agree(const char* what, const std::vector<Hit>& a, const std::vector<Hit>& b,
           const Agreement& need) {
  size_t same = 0, both = 0, close = 0, hits_a = 0, hits_b = 0;
  float worst = 0.0f;
  for (size_t i = 0; i < a.size(); ++i) {
    hits_a += a[i].hit;
    hits_b += b[i].hit;
    same += a[i].hit == b[i].hit;
    if (a[i].hit && b[i].hit) {
      ++both;
      const float d = glm::length(a[i].p - b[i].p);
      close += d <= need.position_tol;
      worst = std::max(worst, d);
    }
  }
  const double hit_agreement = double(same) / double(a.size());
  const double position_agreement = both ? double(close) / double(both) : 0.0;
  // A batch that hits nothing would agree trivially.
  const bool ok = both > a.size() / 10 && hit_agreement >= need.min_hit_agreement &&
                  position_agreement >= need.min_position_agreement;
  std::printf(
      "%s: %zu rays, hits %zu / %zu, same hit or miss %.5f (need %.4f), positions within "
      "%g of each other %.5f (need %.4f), largest difference %g: %s\n",
      what, a.size(), hits_a, hits_b, hit_agreement, need.min_hit_agreement,
      double(need.position_tol), position_agreement, need.min_position_agreement, double(worst),
      ok ? "ok" : "FAILED");
  return ok;
}

bool glOptional() {
  const char* v = std::getenv("CUBERELIEF_GL_OPTIONAL");
  return v != nullptr && std::string(v) == "1";
}

int run(const std::string& png_path) {
  EmbreeDevice device;
  // A convex mesh: every ray has one surface to find, which the single-layer maps hold (on a torus
  // at N = 8, 3.5% of the hits land on another sheet, the method's ghost surfaces of src/DESIGN.md
  // 3.1, which are not what this test is about).
  const Mesh mesh = makeIcosphere(5, 1.0f);
  BuildOptions options;
  options.grid = 4;  // fixed, so the test does not depend on the auto selection's threshold
  const Representation rep = buildRepresentation(mesh, options, device);
  std::printf("representation: N = %d, T = %d, %zu G cells, %u map layers, cell size %g\n",
              rep.grid_n, rep.texture_size, rep.cells.size(), rep.layer_count,
              double(rep.cell_size));

  const Camera camera = standardView(6, mesh.bounds, 96, 96);
  const std::vector<Ray> rays = camera.generateRays();
  const BatchHints hints{true, camera.width};

  EmbreeBackend embree(device, mesh);
  std::vector<Hit> reference(rays.size());
  embree.trace(rays, reference, hints);

  const float cell = rep.cell_size;
  const Agreement against_embree{kMinHitAgreement, kPositionTolCells * cell, kMinPositionAgreement};
  bool ok = true;

  ReliefCpuBackend cpu(rep);
  std::vector<Hit> cpu_hits(rays.size());
  cpu.trace(rays, cpu_hits, hints);
  ok &= agree("relief-cpu vs embree", cpu_hits, reference, against_embree);

  std::unique_ptr<GlContext> context;
  try {
    context = std::make_unique<GlContext>();
  } catch (const Error& e) {
    if (e.code() != ExitCode::NoGL || !glOptional()) throw;
    std::printf("relief-gpu: skipped, no GL context (CUBERELIEF_GL_OPTIONAL=1): %s\n", e.what());
  }
  if (context) {
    std::printf("GL_RENDERER %s, GL_VERSION %s\n", context->renderer().c_str(),
                context->version().c_str());
    ReliefGpuBackend gpu(*context, rep);
    std::vector<Hit> gpu_hits(rays.size());
    gpu.trace(rays, gpu_hits, hints);  // the compute path, the default for every batch
    ok &= agree("relief-gpu (compute) vs embree", gpu_hits, reference, against_embree);
    ok &= agree("relief-gpu (compute) vs relief-cpu", gpu_hits, cpu_hits,
                Agreement{kMinGpuCpuHitAgreement, kGpuCpuPositionTolCells * cell,
                          kMinGpuCpuPositionAgreement});

    // The paper's path for a camera's primary rays: the G cells' boxes rasterized.
    gpu.setCamera(camera);
    gpu.setPrimaryPath(PrimaryPath::Fragment);
    std::vector<Hit> fragment_hits(rays.size());
    gpu.trace(rays, fragment_hits, hints);
    if (gpu.lastTiming().path != PrimaryPath::Fragment) {
      std::printf("relief-gpu: the camera's image did not take the fragment path: FAILED\n");
      ok = false;
    }
    ok &= agree("relief-gpu (fragment) vs embree", fragment_hits, reference, against_embree);
  }
  ok &= renderHostScene(mesh, rep, png_path);
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc > 1 ? argv[1] : "host_scene.png");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cuberelief_consumer: %s\n", e.what());
    return 1;
  }
}
