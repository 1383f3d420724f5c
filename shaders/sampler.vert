// SPDX-License-Identifier: MIT
// The GPU sampler's vertex stage for the perspective, planar and parallel cells (paper section
// 3.3.2): these projections map a triangle onto the triangle of its vertices' images
// (projection.glsl facePlaneImage: projective for perspective, affine for the others), so each
// vertex is projected on its own, here, and the rasterizer does the rest; the paper's geometry
// shader is needed only for the axial cells (sampler_axial.geom). Each domain face is one indirect
// draw of its cell's triangle list into its tile of the atlas, its slot the instanced attribute.
// GL's clipping removes what lies behind the CoP (w <= 0), the clip distances what falls outside
// the face. Composed as projection.glsl + sampler_layout.glsl + sampler_common.glsl + this file.

layout(location = kSamplerPositionLocation) in vec3 aPosition;
layout(location = kSamplerSlotLocation) in uint aSlot;

out gl_PerVertex {
  vec4 gl_Position;
  float gl_ClipDistance[4];
};

flat out uint gSlot;

void main() {
  SamplerGpuFace f = samplerFaces[aSlot];
  vec3 q = worldToCellLocal(uGridLo, uCellSize, f.cell.xyz, aPosition);
  vec3 h = facePlaneImage(samplerProjection(f), f.cell.w, q);
  gl_Position = samplerClipPosition(samplerTile(aSlot), h);
  vec4 d = samplerClipDistances(h);
  gl_ClipDistance[0] = d.x;
  gl_ClipDistance[1] = d.y;
  gl_ClipDistance[2] = d.z;
  gl_ClipDistance[3] = d.w;
  gSlot = aSlot;
}
