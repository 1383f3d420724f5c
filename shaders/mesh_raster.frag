// SPDX-License-Identifier: MIT
// The mesh raster's per-pixel outputs, those the ray-cast render writes for a primary hit: the
// point on the triangle at the pixel center (perspective-correct interpolation puts it on the
// pixel's ray) and its distance from the eye, the normal from the level-0 normal map by hardware
// (bilinear) filtering at the fragment's uv, as the paper does, and the face's color. The depth
// test keeps the nearest fragment. Composed as mesh_raster_layout.glsl + this file.

layout(binding = kMeshNormalUnit) uniform sampler2DArray uMeshNormal;
layout(binding = kMeshColorUnit) uniform sampler2DArray uMeshColor;
layout(std430, binding = kMeshLayerBinding) readonly buffer MeshLayers {
  uvec4 meshLayers[];
};

uniform vec3 uEye;
uniform float uDepthScale;  // gl_FragDepth = t * uDepthScale: linear, like the fragment path's

in vec3 vWorld;
in vec2 vUV;
flat in int vLayer;

layout(location = kMeshPositionAttachment) out vec4 outPositionT;
layout(location = kMeshNormalAttachment) out vec4 outNormal;
layout(location = kMeshColorAttachment) out vec4 outColorHit;

void main() {
  float t = length(vWorld - uEye);
  gl_FragDepth = clamp(t * uDepthScale, 0.0, 1.0);
  // Empty texels hold the zero vector, so the filter's weighted sum is over the stored normals.
  vec3 n = texture(uMeshNormal, vec3(vUV, float(vLayer))).xyz * 2.0 - 1.0;
  float len = length(n);
  outPositionT = vec4(vWorld, t);
  outNormal = vec4(len > 0.0 ? n / len : vec3(0.0), 0.0);
  outColorHit = vec4(texture(uMeshColor, vec3(vUV, float(meshLayers[vLayer].x))).rgb, 1.0);
}
