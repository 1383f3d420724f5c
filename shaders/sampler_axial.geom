// SPDX-License-Identifier: MIT
// The GPU sampler's geometry stage for the axial cells (paper section 3.3.2, cases 2b, 3a, 4b): one
// triangle of a G cell, projected with the cell's axial projection onto the plane of one of its
// domain faces and drawn into that face's tile of the framebuffer atlas (clip distances and GL's
// clipping as in sampler.vert). The axial projection bends straight edges into curves; the paper
// cuts long edges and draws the pieces' chords. Measured here (a torus at N = 8, T = 32, triangles
// a fifth of a cell long cut into 8 x 8 pieces, before sampler.frag checked that its point lies on
// the triangle) that kept only 91.5% of the axial cells' texels within a code of the CPU sampler's:
// near the axis the image of a piece is nothing like its chords, and a wrong chord there covers
// whole rows of texels. So a triangle is cut along the texel rows instead: the texel lines of one
// row (the texels with the same coordinate s along the axis) lie in the plane q[axis] = s, where
// the axial projection is a central projection from the axis within the plane. The triangle meets
// that plane in a segment whose image is exactly the interval between its end points' images
// (through infinity when the segment crosses the plane through the axis parallel to the face,
// which GL's clipping of w <= 0 handles), so a thin quad around the row's centers, from one end
// point's image to the other's, covers exactly the texels whose lines cross the triangle. Each
// point of the draw brings the rows [z, z + w) it covers (at most kSamplerRowsPerPoint); rows the
// triangle does not reach emit nothing.
// Composed as projection.glsl + sampler_layout.glsl + sampler_common.glsl + this file.

layout(points) in;
layout(triangle_strip, max_vertices = 4 * kSamplerRowsPerPoint) out;

out gl_PerVertex {
  vec4 gl_Position;
  float gl_ClipDistance[4];
};

flat in uvec4 vPoint[];
flat out uint gSlot;
flat out uint gTriangle;

// h = (u * w, v * w, w) on the face, into the face's tile of the atlas.
void emitOnFace(vec2 tile, vec3 h) {
  gl_Position = samplerClipPosition(tile, h);
  vec4 d = samplerClipDistances(h);
  gl_ClipDistance[0] = d.x;
  gl_ClipDistance[1] = d.y;
  gl_ClipDistance[2] = d.z;
  gl_ClipDistance[3] = d.w;
  gSlot = vPoint[0].x;
  gTriangle = vPoint[0].y;
  EmitVertex();
}

// Where the edge from `lo` (below the row's plane: dLo < 0) to `hi` (at or above it) crosses the
// plane. Both triangles on an edge find the same vertex below, so they compute the same point, bit
// for bit (`precise`: no fused multiply-add), and their quads meet without a gap or an overlap.
vec3 rowCrossing(vec3 lo, float dLo, vec3 hi, float dHi) {
  precise vec3 p = lo + (hi - lo) * (dLo / (dLo - dHi));
  return p;
}

void main() {
  uint slot = vPoint[0].x;
  uint triangle = vPoint[0].y;
  SamplerGpuFace f = samplerFaces[slot];
  CellProjection c = samplerProjection(f);
  int face = f.cell.w;
  vec2 tile = samplerTile(slot);
  vec3 q0 = samplerCellLocalVertex(f, triangle, 0u);
  vec3 q1 = samplerCellLocalVertex(f, triangle, 1u);
  vec3 q2 = samplerCellLocalVertex(f, triangle, 2u);
  // The axis runs along coordinate `b` of the cell, and along (u,v) component `along` of the face.
  vec3 m = abs(c.axis);
  int b = m.x >= m.y && m.x >= m.z ? 0 : (m.y >= m.z ? 1 : 2);
  int along = b == (face / 2 + 1) % 3 ? 0 : 1;
  // The quad spans the row's centers and no other row's: a quarter texel on either side.
  float halfHeight = 0.25 / float(uMapSize);
  vec3 qs[3] = vec3[3](q0, q1, q2);
  for (uint r = 0u; r < vPoint[0].w && r < uint(kSamplerRowsPerPoint); ++r) {
    float s = (float(vPoint[0].z + r) + 0.5) / float(uMapSize);
    vec3 p[2];
    int found = 0;
    for (int e = 0; e < 3; ++e) {
      vec3 a = qs[e];
      vec3 z = qs[(e + 1) % 3];
      float da = a[b] - s;
      float dz = z[b] - s;
      if ((da < 0.0) != (dz < 0.0) && found < 2) {
        p[found] = da < 0.0 ? rowCrossing(a, da, z, dz) : rowCrossing(z, dz, a, da);
        ++found;
      }
    }
    if (found != 2) {
      continue;  // the triangle does not reach this row
    }
    for (int k = 0; k < 2; ++k) {
      vec3 h = facePlaneImage(c, face, p[k]);
      vec3 lower = h;
      vec3 upper = h;
      lower[along] = (s - halfHeight) * h.z;
      upper[along] = (s + halfHeight) * h.z;
      emitOnFace(tile, lower);
      emitOnFace(tile, upper);
    }
    EndPrimitive();
  }
}
