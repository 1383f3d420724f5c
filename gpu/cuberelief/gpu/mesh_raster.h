// SPDX-License-Identifier: MIT
// Geometry-based rendering of a representation on the GPU (paper section 3.5.1): the
// maps are geometry images, rasterized without a stored mesh. One draw of 4 vertices per 2 x 2
// group of texels and no vertex buffer: the vertex shader (shaders/mesh_raster.vert) unprojects
// each corner texel of a level of the distance maps (distance_lod.h) with its cell's projection,
// the geometry shader (mesh_raster.geom) makes the group's triangles as
// src/cuberelief/lod/reconstruct.h makes them on the CPU; the fragment shader (mesh_raster.frag)
// writes the primary hit, with the normal from the level-0 normal map by hardware filtering.
//
// The raster gives primary hits only. As a RayBackend it answers the set camera's primary image
// with the raster and hands every other batch (reflected and refracted rays, spawned by the
// integrator from the raster's hits) to the relief compute search (ReliefGpuBackend), whose cell
// records and maps it shares (bindRepresentation) instead of uploading them twice.
#pragma once
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <cuberelief/gl/gl_context.h>
#include <cuberelief/gl/gl_program.h>
#include <cuberelief/gl/gl_util.h>
#include <cuberelief/gpu/relief_gpu.h>
#include <cuberelief/render/camera.h>
#include <cuberelief/render/ray.h>
#include <cuberelief/representation/representation.h>

namespace cr {

// The raster path's name in stats.json and report.json ("path" per ray kind, "primary_path").
inline constexpr const char* kMeshRasterPathName = "mesh";

class MeshRasterBackend final : public RayBackend {
 public:
  // Uploads level `lod` of the distance and normal maps (buildDistanceLevels), the level-0 normal
  // and color maps as filterable textures, and builds the program. `relief` traces what the raster
  // does not and must outlive this backend; `context` must be current. Throws cr::Error(Usage) when
  // `lod` is outside [0, maxDistanceLevels(rep) - 1], cr::Error(Failure) when the GPU cannot hold
  // the maps (more distance layers than GL_MAX_ARRAY_TEXTURE_LAYERS, or a draw of more than 2^31
  // vertices) or a shader does not build.
  MeshRasterBackend(GlContext& context, const Representation& rep, ReliefGpuBackend& relief,
                    int lod = 0);
  ~MeshRasterBackend() override;
  MeshRasterBackend(const MeshRasterBackend&) = delete;
  MeshRasterBackend& operator=(const MeshRasterBackend&) = delete;

  std::string name() const override { return "relief-mesh"; }
  // The raster for the set camera's primary image (as ReliefGpuBackend's fragment path decides),
  // the relief backend's trace() for anything else.
  void trace(std::span<const Ray> rays, std::span<Hit> hits, const BatchHints& hints) override;
  void setCamera(const Camera& camera) { camera_ = camera; }

  // The camera's image, one hit per pixel (row-major from the top row). Hits have prim = kNoPrim,
  // ng = n (the maps store one normal, as for the ray-cast search) and samples = 0.
  void rasterize(const Camera& camera, std::span<Hit> hits);
  // A small raster of a few groups and the relief backend's warm-up, so first-use compilation
  // is not timed.
  double warmUp();

  // Groups out to each face's border (the default; mesh_raster.vert) or only between texel
  // centers, the CPU reconstruction's triangles exactly (for tests).
  void setBorderGroups(bool on);
  // Count the triangles drawn (an atomic in the vertex shader, which doubles the draw's time on
  // llvmpipe; off by default).
  void setCountTriangles(bool on) { count_triangles_ = on; }

  int level() const { return level_; }
  int levelSize() const { return level_size_; }
  // The 2 x 2 groups drawn: those with three or more crossings, of (S - 1)^2 per distance layer
  // (S + 1)^2 with the border groups); each is a GL_LINES_ADJACENCY primitive of 4 vertices.
  uint64_t groupCount() const { return group_count_; }
  uint64_t vertexCount() const { return 4u * group_count_; }
  // Triangles the last raster drew, with setCountTriangles(true) (0 without): the groups' two,
  // one or none after the jump test.
  uint64_t lastTriangles() const { return last_triangles_; }
  // Bytes this backend allocated on the GPU (the relief backend's are its own).
  size_t gpuBytes() const;

  // The last trace() call's timing: the raster's, or the relief backend's; and which path ran.
  const ReliefGpuTiming& lastTiming() const {
    return raster_last_ ? raster_timing_ : relief_.lastTiming();
  }
  const char* lastPathName() const;

 private:
  void ensureFramebuffer(int width, int height);
  void uploadGroups();

  ReliefGpuBackend& relief_;
  std::optional<Camera> camera_;
  glm::vec3 grid_lo_{0.0f};
  float grid_side_ = 1.0f;
  uint32_t distance_layers_ = 0;
  int level_ = 0, level_size_ = 0;
  bool border_ = true, count_triangles_ = false;
  std::vector<uint16_t> level_distance_;  // the level's codes, for the group list
  uint64_t group_count_ = 0;

  GlBuffer distance_, normal_codes_, layers_, counter_, groups_;
  GlTexture distance_texture_, normal_code_texture_;  // the level's codes as buffer textures
  MapTiling tiling_;                                  // of normal_map_ and color_map_
  GlTexture normal_map_, color_map_;
  GlProgram program_;
  GlVertexArrayHandle vertex_array_;
  GlFramebufferHandle framebuffer_;
  glm::ivec2 framebuffer_size_{0};
  GlTexture position_target_, normal_target_, color_target_, depth_target_;
  std::vector<glm::vec4> read_positions_, read_normals_, read_colors_;

  uint64_t last_triangles_ = 0;
  bool raster_last_ = false;
  ReliefGpuTiming raster_timing_;
};

}  // namespace cr
