// SPDX-License-Identifier: MIT
// Octahedral unit-vector encoding (Meyer et al. 2010; Cigolle et al., "A Survey of Efficient
// Representations for Independent Unit Vectors", JCGT 2014), written once for the CPU (C++ through
// GLM: src/cuberelief/cells/octahedral.h) and the GPU (GLSL 4.50), in the common subset of glsl_compat.h.
//
// A unit vector n maps to the octahedron |x|+|y|+|z| = 1, whose upper half (z >= 0) is unfolded
// onto the square |u|+|v| <= 1 and whose lower half folds out onto the square's four corners, so
// (u,v) in [-1,1]^2 covers the sphere once. Stored as two signed-normalized 16-bit integers (the
// layout of GLSL's packSnorm2x16: u in the low 16 bits, code = round(u * 32767)), written out here
// with integer arithmetic so both sides agree bit for bit on the packing. Zero and the axes are
// exact codes (snorm has a code for 0, unorm has not), so flat surfaces keep their exact normals.

#ifndef CR_CPU_GPU
#define CR_CPU_GPU
#endif

const float kOctSnormScale = 32767.0f;

// +1 for x >= 0, -1 otherwise (GLSL's sign() gives 0 at 0, which would collapse the fold).
CR_CPU_GPU float octSignNotZero(float x) {
  return x >= 0.0f ? 1.0f : -1.0f;
}

// Unit vector (any non-zero vector) to the square [-1,1]^2.
CR_CPU_GPU vec2 octEncode(vec3 n) {
  float l1 = abs(n.x) + abs(n.y) + abs(n.z);
  vec2 p = vec2(n.x / l1, n.y / l1);
  if (n.z < 0.0f) {
    p = vec2((1.0f - abs(p.y)) * octSignNotZero(p.x), (1.0f - abs(p.x)) * octSignNotZero(p.y));
  }
  return p;
}

// The point of the octahedron |x|+|y|+|z| = 1 for a point of the square [-1,1]^2. The fold is
// undone by moving x and y towards zero by max(-z, 0) (Rune Stubbe's branch-free form), which is
// continuous across the square's diagonals.
CR_CPU_GPU vec3 octDecodeOnOctahedron(vec2 e) {
  vec3 n = vec3(e.x, e.y, 1.0f - abs(e.x) - abs(e.y));
  float t = max(-n.z, 0.0f);
  n.x += n.x >= 0.0f ? -t : t;
  n.y += n.y >= 0.0f ? -t : t;
  return n;
}

// The square [-1,1]^2 back to a unit vector.
CR_CPU_GPU vec3 octDecode(vec2 e) {
  return normalize(octDecodeOnOctahedron(e));
}

// Codes of `bits` bits per component (16 or 8), u in the low half: two's complement of
// round(u * (2^(bits-1) - 1)); the most negative code (never written) clamps to -1 as GLSL's
// unpackSnorm2x16 does.
CR_CPU_GPU uint octPackCodesOf(int cu, int cv, int bits) {
  uint mask = (1u << uint(bits)) - 1u;
  return (uint(cu) & mask) | ((uint(cv) & mask) << uint(bits));
}

CR_CPU_GPU float octUnpackComponentOf(uint code, int bits) {
  int halfRange = 1 << (bits - 1);
  int c = int(code & uint(2 * halfRange - 1));
  if (c >= halfRange) {
    c -= 2 * halfRange;
  }
  return max(float(c) / float(halfRange - 1), -1.0f);
}

CR_CPU_GPU vec2 octUnpackSquareOf(uint code, int bits) {
  return vec2(octUnpackComponentOf(code, bits), octUnpackComponentOf(code >> uint(bits), bits));
}

// Of the four codes around the exact (u,v), the one whose decoded vector is closest to n
// ("oct32P" in Cigolle et al.): about two thirds of the nearest-rounding error, at four decodes
// per encode, which only construction pays. Closest by sin^2 of the angle, |d x n|^2 / |d|^2 with d
// the unnormalized decode: small numbers that float resolves, where 1 - cos (from a dot product)
// at these angles (1e-5 rad) is below float's resolution near 1, and no square root.
CR_CPU_GPU uint octPackPreciseOf(vec3 n, int bits) {
  int top = (1 << (bits - 1)) - 1;
  vec3 unit = normalize(n);
  vec2 e = clamp(octEncode(unit), vec2(-1.0f), vec2(1.0f)) * float(top);
  int u0 = int(floor(e.x));
  int v0 = int(floor(e.y));
  uint best = octPackCodesOf(u0, v0, bits);
  float bestError = 2.0f;  // above any sin^2
  for (int k = 0; k < 4; ++k) {
    uint code = octPackCodesOf(min(u0 + (k & 1), top), min(v0 + (k >> 1), top), bits);
    vec3 d = octDecodeOnOctahedron(octUnpackSquareOf(code, bits));
    vec3 c = cross(d, unit);
    // The candidates lie within a few code steps of n, so never on the opposite side, where
    // sin^2 would be small too.
    float err = dot(c, c) / dot(d, d);
    if (err < bestError) {
      bestError = err;
      best = code;
    }
  }
  return best;
}

// 32-bit codes: two signed-normalized 16-bit components (packSnorm2x16's layout).
CR_CPU_GPU uint octPackCodes(int cu, int cv) {
  return octPackCodesOf(cu, cv, 16);
}

CR_CPU_GPU vec2 octUnpackSquare(uint code) {
  return octUnpackSquareOf(code, 16);
}

CR_CPU_GPU vec3 octUnpack(uint code) {
  return octDecode(octUnpackSquare(code));
}

// Rounds each component to its nearest code: the fast encoder (what a shader would write).
CR_CPU_GPU uint octPackNearest(vec3 n) {
  vec2 e = clamp(octEncode(n), vec2(-1.0f), vec2(1.0f)) * kOctSnormScale;
  return octPackCodes(int(floor(e.x + 0.5f)), int(floor(e.y + 0.5f)));
}

CR_CPU_GPU uint octPackPrecise(vec3 n) {
  return octPackPreciseOf(n, 16);
}

// The stored normals' codes (representation.h): the same square at two signed 8-bit components in
// 16 bits, u in the low byte. The precise encoder at this step errs by at most 0.64 degrees, 0.47
// at the p90 of bunny00's normals; the search blends four of them (reliefStoredNormal), which
// halves that on a smooth surface.
CR_CPU_GPU vec3 oct16Unpack(uint code) {
  return octDecode(octUnpackSquareOf(code, 8));
}

CR_CPU_GPU uint oct16PackPrecise(vec3 n) {
  return octPackPreciseOf(n, 8);
}
