// SPDX-License-Identifier: MIT
// The GPU sampler's fragment stage: one texel of a domain face and one triangle of its cell. The
// rasterizer found the texel center inside the triangle's image (to its precision: see the edge
// slack below); the surface point is then where the texel's own projection line (projection.glsl
// projectionLine, the line the CPU sampler traces) meets the triangle's plane, found exactly per
// fragment rather than interpolated from the vertices: the distance along a
// perspective or axial projection does not interpolate linearly across the image (paper section
// 3.3.2), and the line is the definition the CPU sampler and the renderer share. A point off the
// line's segment in the cell (0 <= d <= L) is no sample of this texel: the triangle overlaps the
// cell but this part of it lies beyond the face or the CoP / axis / plane, or outside the cell.
// Depth is d / L, so the depth test keeps the texel's closest surface point, as the paper does;
// the stencil counts the fragments that get here (the surface points on the texel's line).
// Composed as projection.glsl + octahedral.glsl + sampler_layout.glsl + sampler_common.glsl +
// this file, with SAMPLER_AXIAL defined after sampler_axial.geom, which names the triangle; after
// sampler.vert the triangle is the gl_PrimitiveID-th of its face's draw.

flat in uint gSlot;
#ifdef SAMPLER_AXIAL
flat in uint gTriangle;
#endif

layout(location = kSamplerSampleAttachment) out uvec4 outSample;

// 1: every vertex has the same color, whose code (cr::encodeColorSrgb8 of the clamped color) is
// uUniformColorCode: the CPU sampler then skips the interpolation too (sampling.h).
uniform int uUniformColor;
uniform uint uUniformColorCode;

// IEC 61966-2-1, as cr::srgbEncode; cr::encodeColorSrgb8 rounds the same curve through a table of
// exact code boundaries, so the two may differ by one code where a channel is within float
// rounding of a boundary.
float srgbEncode(float linear) {
  float c = clamp(linear, 0.0, 1.0);
  return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

uint encodeColorSrgb8(vec3 linear) {
  uvec3 code = uvec3(floor(vec3(srgbEncode(linear.x), srgbEncode(linear.y),
                                srgbEncode(linear.z)) * 255.0 + 0.5));
  return 0xff000000u | code.x | (code.y << 8u) | (code.z << 16u);
}

void main() {
  ivec2 pixel = ivec2(gl_FragCoord.xy);
  ivec2 tile = pixel / uMapSize;
  // The clip distances keep a triangle in its own tile; a texel center is half a texel from any
  // border, so this only guards against a driver that clips coarsely.
  if (tile.y * uAtlasTiles.x + tile.x != int(gSlot)) {
    discard;
  }
  SamplerGpuFace f = samplerFaces[gSlot];
#ifdef SAMPLER_AXIAL
  uint triangle = gTriangle;
#else
  uint triangle = samplerDrawTriangles[f.meta.z + uint(gl_PrimitiveID)];
#endif
  CellProjection c = samplerProjection(f);
  ProjectionLine line = projectionLine(c, f.cell.w, texelCenterUV(pixel - tile * uMapSize,
                                                                   uMapSize));
  vec3 q0 = samplerCellLocalVertex(f, triangle, 0u);
  vec3 e1 = samplerCellLocalVertex(f, triangle, 1u) - q0;
  vec3 e2 = samplerCellLocalVertex(f, triangle, 2u) - q0;
  vec3 n = cross(e1, e2);
  float across = dot(n, line.dir);
  if (across == 0.0) {
    discard;  // the line lies in the triangle's plane: a grazing line, which Embree misses too
  }
  float t = dot(n, q0 - line.start) / across;
  if (!(t >= 0.0 && t <= line.length)) {
    discard;
  }
  // Barycentric coordinates of the point in the plane (x = b.y e1 + b.z e2). The rasterizer put
  // the texel center inside the triangle's image, but to its own precision: a center within
  // rounding of an edge may come to this side of it, and where the line grazes the plane a tiny
  // error in the image is a long way along the line. Points outside the triangle by more than
  // kSamplerEdgeSlackTexels (the distance to the edge's line: -b_i times the altitude |n| / |e_i|)
  // are no sample; closer ones are clamped onto it for the attributes.
  vec3 x = line.start + t * line.dir - q0;
  float nn = dot(n, n);
  vec3 b;
  b.y = dot(cross(x, e2), n) / nn;
  b.z = dot(cross(e1, x), n) / nn;
  b.x = 1.0 - b.y - b.z;
  vec3 edgeLengths = vec3(length(e2 - e1), length(e2), length(e1));  // opposite vertex 0, 1, 2
  vec3 outside = -b * sqrt(nn) / max(edgeLengths, vec3(1e-30));
  if (max(max(outside.x, outside.y), outside.z) > kSamplerEdgeSlackTexels / float(uMapSize)) {
    discard;
  }
  b = max(b, vec3(0.0));
  b /= b.x + b.y + b.z;

  uint i0 = samplerTriangles[3u * triangle];
  uint i1 = samplerTriangles[3u * triangle + 1u];
  uint i2 = samplerTriangles[3u * triangle + 2u];
  // The shading normal as the CPU sampler interpolates it (rtcInterpolate0 of the vertex normals,
  // normalized; the geometric normal where they cancel).
  vec3 normal = b.x * samplerVertices[i0].normal.xyz + b.y * samplerVertices[i1].normal.xyz +
                b.z * samplerVertices[i2].normal.xyz;
  float len = length(normal);
  if (len > 0.0 && !isinf(len)) {
    normal /= len;
  } else {
    vec3 p0 = samplerVertices[i0].position.xyz;
    normal = normalize(cross(samplerVertices[i1].position.xyz - p0,
                             samplerVertices[i2].position.xyz - p0));
  }
  uint color = uUniformColorCode;
  if (uUniformColor == 0) {
    color = encodeColorSrgb8(clamp(b.x * samplerVertices[i0].color.xyz +
                                       b.y * samplerVertices[i1].color.xyz +
                                       b.z * samplerVertices[i2].color.xyz,
                                   vec3(0.0), vec3(1.0)));
  }
  // The face point's status in the alpha byte (representation.h; the CPU sampler's rules):
  // inside when the line's first crossing leaves the solid, i.e. meets the triangle from its back
  // (n is Embree's Ng: counter-clockwise is front), on every face. (Empty texels: the caller.)
  bool inside = across >= 0.0;
  uint rule = kSamplerStatusFirstCrossing;
  color = (color & 0x00ffffffu) | ((inside ? rule : 255u - rule) << 24u);
  // cr::encodeDistance: round(d / L * kDistanceMaxCode); L >= 1/4 (cases.h kFitMargin).
  float depth = clamp(t / line.length, 0.0, 1.0);
  uint code = uint(depth * float(kDistanceMaxCode) + 0.5);
  // The top bit of the triangle: the line meets it from its back (for the orientation check).
  outSample = uvec4(code, oct16PackPrecise(normal), color,
                    triangle | (across >= 0.0 ? 0x80000000u : 0u));
  gl_FragDepth = depth;
}
