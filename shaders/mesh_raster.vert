// SPDX-License-Identifier: MIT
// Geometry-based rendering of the representation (paper section 3.5.1): the maps are geometry
// images. No mesh is stored: the draw is GL_LINES_ADJACENCY, one primitive of four vertices per
// 2 x 2 group of texels of a distance layer (one stored crossing of one domain face), and
// gl_VertexID names the group and its corner; this vertex shader reads the corner texel's distance
// and normal at the chosen level (distance_lod.h) and unprojects the texel's point P' along its
// cell's projection line (projection.glsl) to the surface point; mesh_raster.geom then makes the
// group's triangles from its four corners.
// Composed as projection.glsl + octahedral.glsl + relief_layout.glsl + relief_storage.glsl
// (RELIEF_MAPS_IN_BUFFERS: the level's distance and normal codes) + relief_trace.glsl +
// mesh_raster_layout.glsl + this file.
//
// Why a geometry stage: the triangles depend on all four corners, so a vertex shader alone (six
// vertices per group, each deciding the group) unprojects every corner six times; measured on
// llvmpipe, bunny00 level 0 at 256 x 256, one run each on the same busy machine: 6.9 s that way
// against 1.2 s with four vertices and one geometry invocation per group.
//
// The triangles are those of src/cuberelief/lod/reconstruct.h, the CPU reconstruction: a group whose four texels
// hold the crossing and are joined (continuousSurface, distance_lod.h: the jump test the levels
// are built with) gives two triangles, cut along the diagonal whose triangles agree best with the
// stored normals; a group with exactly three joined texels gives one; any other gives none. With
// the border groups (uBorder = 1, as extract's default ReconstructOptions): the groups go on past the last texel centers to the face's border,
// where a corner takes its edge texel's data for the tests and sits at the border on the
// distance relief_trace.glsl's reliefStoredFraction extrapolates there, the surface the ray-cast
// search sees; so the patches of neighbouring faces and cells meet instead of leaving a one-texel
// crack along every face edge.

layout(std430, binding = kMeshGroupBinding) readonly buffer MeshGroups {
  uvec2 meshGroups[];  // the groups drawn: distance layer, x | y << 16
};
layout(std430, binding = kMeshLayerBinding) readonly buffer MeshLayers {
  uvec4 meshLayers[];  // per distance layer: face layer, G index, face, crossing
};

uniform int uBorder;  // 1: groups out to the face border (see above); 0: the texel groups alone

out vec3 cPoint;   // the texel's surface point, cell-local (the jump test's point)
out vec3 cNormal;  // its stored normal
out vec3 cWorld;   // where the corner is drawn (world): cPoint, or at the border the surface
                   // extrapolated there
out vec2 cUV;      // on the face
flat out int cFull;   // 1 where the texel holds the crossing
flat out int cLayer;  // the distance layer

int reliefCellEntry(ivec3 cell) {
  return kReliefWhite;  // the search is not run here; relief_storage.glsl declares it
}

void main() {
  int size = uMapSize;  // the level's texels per side (relief_storage.glsl indexes with it)
  uvec2 group = meshGroups[gl_VertexID / 4];
  int corner = gl_VertexID % 4;  // at texel offset (corner % 2, corner / 2) in the group
  int layer = int(group.x);
  ivec2 k = ivec2(int(group.y & 0xffffu), int(group.y >> 16u)) + ivec2(corner % 2, corner / 2) -
            ivec2(uBorder);
  ivec2 texel = clamp(k, ivec2(0), ivec2(size - 1));
  uint code = reliefDistanceCode(layer, texel);
  cLayer = layer;
  cFull = code != kDistanceEmpty ? 1 : 0;
  cPoint = vec3(0.0f);
  cNormal = vec3(0.0f);
  cWorld = vec3(0.0f);
  cUV = vec2(0.0f);
  gl_Position = vec4(0.0f);  // the geometry shader writes the positions
  if (code == kDistanceEmpty) return;
  uvec4 info = meshLayers[layer];
  int grey = int(info.y);
  int face = int(info.z);
  CellProjection proj = reliefCellProjection(grey);
  ProjectionLine line = projectionLine(proj, face, texelCenterUV(texel, size));
  cPoint = line.start + (float(code) / float(kDistanceMaxCode)) * line.length * line.dir;
  cNormal = oct16Unpack(reliefNormalCode(layer, texel));
  cUV = clamp((vec2(k) + vec2(0.5f)) / float(size), vec2(0.0f), vec2(1.0f));
  vec3 at = cPoint;
  if (k != texel) {
    float f = reliefStoredFraction(layer, cUV, size);
    ProjectionLine edge = projectionLine(proj, face, cUV);
    at = edge.start + max(f, 0.0f) * edge.length * edge.dir;
    // Extrapolated across a jump (the last two texels on different sheets), the corner leaves the
    // surface: it keeps the edge texel's own distance instead (continuousSurface's test).
    if (abs(dot(at - cPoint, cNormal)) > 1.0f / float(size)) {
      at = edge.start + (float(code) / float(kDistanceMaxCode)) * edge.length * edge.dir;
    }
  }
  ivec3 cell = reliefGreyCell(grey);
  cWorld = cellLocalToWorld(uGridLo, uCellSize, cell, at);
}
