// SPDX-License-Identifier: MIT
// The relief search through the cell complex (paper section 3.5.2), written once for the CPU oracle
// (src/search/relief_cpu.cpp) and the GPU (compute and fragment shaders). Needs projection.glsl and
// octahedral.glsl before it, and these functions, defined by the includer over its own storage
// (GL textures and buffers, or C++ arrays):
//   int reliefCellEntry(ivec3 cell)             G index >= 0, or kReliefWhite, kReliefBlack
//   CellProjection reliefCellProjection(int g)  the G cell's projection (cell-local)
//   int reliefFirstLayer(int g)                 its first map layer
//   uint reliefFaceLayers(int layer)            the face's packFaceLayers word (representation.h)
//   uint reliefDistanceCode(int layer, ivec2 texel)  unorm16 code (distance/normal layer)
//   uint reliefNormalCode(int layer, ivec2 texel)    16-bit octahedral code (oct16Unpack)
//   uint reliefColorCode(int layer, ivec2 texel)     RGB8, sRGB-encoded, R in the low byte
//   bool reliefFacePointInside(int layer, ivec2 texel)  the face point status (representation.h)
//
// The search: samples along the ray, h = cellSize / linearSteps apart inside G cells; a W or B cell
// is crossed in one step (its state is known without a lookup: the flood fill classified it). A
// sample in a G cell is inside when it lies farther along its projection line than the stored
// surface: the face point's status (outside, except on an IG cell's faces: src/DESIGN.md 3.2)
// toggled by every stored crossing of its line closer than the sample (the paper's test is the
// case of one stored crossing and an outside face point). The first sample
// whose state differs from the ray's starting state is refined by binary search against the one
// before it, as in relief mapping. Rays may start anywhere: outside the grid (outside the solid),
// in a W cell, in a B cell (inside), or in a G cell, where the test at the origin decides, except
// within kReliefStartBand of the stored surface: there the origin is on the surface (a secondary
// ray), and which way the ray leaves it is read from the stored normal (src/DESIGN.md 3.6).

const int kReliefWhite = -1;
const int kReliefBlack = -2;

// Half-width of the band around the stored surface where a ray origin counts as on it, in texels of
// the cell's maps: the reconstruction is off by up to about one texel's footprint on slopes (nearest
// codes) plus the secondary ray's few-ULP offset, so two texels covers it with margin.
const float kReliefStartBandTexels = 2.0f;
// Push past a W or B cell's exit so the next sample lands in the next cell despite rounding.
const float kReliefCellNudge = 1.0e-4f;
// Baseline of the start band's measure of which way the ray crosses a sheet (reliefGapSlope), in
// texels of the cell's maps.
const float kReliefSlopeTexels = 2.0f;

struct ReliefParams {
  vec3 gridLo;
  float cellSize;
  int gridN;
  int mapSize;
  int linearSteps;  // samples per cell length inside G cells
  int binarySteps;  // bisections of the interval holding the first crossing
  int layerCount;   // domain faces: distance/normal layers past these hold the extra crossings
  bool twoSided;    // SurfaceRule::TwoSided (representation.h): the state is local to each G cell
  int subcells;     // B: sub-cells per G cell side of the skip tables (relief_skip.glsl)
  bool raysFromOutside;  // every ray starts outside the grid (a camera's, from an eye outside it):
                         // the skip search then needs no start rule (relief_skip.glsl)
};

struct ReliefSample {
  bool inside;
  int grey;     // G index, or kReliefWhite / kReliefBlack
  int layer;    // map layer of the sample's domain face (G cells)
  int crossingLayer;  // distance/normal layer of the stored crossing nearest to the sample
  vec2 uv;      // on that face
  vec3 lineDir; // unit direction of the sample's projection line, into the cell
  float gap;    // world distance from the sample to the nearest stored crossing along its line:
                // > 0 before it, <= 0 beyond it; kNoExit where the line holds no surface
};

struct ReliefHit {
  bool hit;
  float t;
  vec3 p;
  vec3 n;
  vec3 color;
  float samples;  // state evaluations (map lookups) the search made
};

// The stored distance at (layer, uv) as a fraction of the line length, bilinear between the four
// nearest texel centers; nearest texel where one of the four is empty (a jump to "no surface" must
// not be averaged); -1 where the nearest texel is empty. In the half texel along the face's border
// there is no texel center beyond, and the value is extrapolated linearly from the last two rather
// than held constant: a constant puts the surface up to half a texel's slope off at the face edges
// (measured 6e-3 of the cell on a sphere at N = 1, T = 64, against 2e-4 extrapolated).
CR_CPU_GPU float reliefStoredFraction(int layer, vec2 uv, int mapSize) {
  vec2 st = uv * float(mapSize) - vec2(0.5f);
  ivec2 a = clamp(ivec2(floor(st)), ivec2(0), ivec2(mapSize - 2));
  ivec2 b = a + ivec2(1);
  vec2 f = st - vec2(a);
  uint c00 = reliefDistanceCode(layer, ivec2(a.x, a.y));
  uint c10 = reliefDistanceCode(layer, ivec2(b.x, a.y));
  uint c01 = reliefDistanceCode(layer, ivec2(a.x, b.y));
  uint c11 = reliefDistanceCode(layer, ivec2(b.x, b.y));
  const uint kEmpty = kDistanceEmpty;
  if (c00 == kEmpty || c10 == kEmpty || c01 == kEmpty || c11 == kEmpty) {
    ivec2 n = clamp(ivec2(floor(uv * float(mapSize))), ivec2(0), ivec2(mapSize - 1));
    uint c = reliefDistanceCode(layer, n);
    return c == kEmpty ? -1.0f : float(c) / float(kDistanceMaxCode);
  }
  float top = mix(float(c00), float(c10), f.x);
  float bottom = mix(float(c01), float(c11), f.x);
  return mix(top, bottom, f.y) / float(kDistanceMaxCode);
}

// The stored normal at (layer, uv): the four nearest texels' normals blended bilinearly, empty
// texels left out (their code is 0, which decodes to a valid but meaningless direction).
CR_CPU_GPU vec3 reliefStoredNormal(int layer, vec2 uv, int mapSize) {
  vec2 st = uv * float(mapSize) - vec2(0.5f);
  ivec2 i0 = ivec2(floor(st));
  vec2 f = st - vec2(i0);
  vec3 sum = vec3(0.0f);
  for (int k = 0; k < 4; ++k) {
    ivec2 o = ivec2(k % 2, k / 2);
    ivec2 tx = clamp(i0 + o, ivec2(0), ivec2(mapSize - 1));
    float w = (o.x == 1 ? f.x : 1.0f - f.x) * (o.y == 1 ? f.y : 1.0f - f.y);
    if (reliefDistanceCode(layer, tx) != kDistanceEmpty) {
      sum = sum + w * oct16Unpack(reliefNormalCode(layer, tx));
    }
  }
  if (dot(sum, sum) == 0.0f) {
    ivec2 n = clamp(ivec2(floor(uv * float(mapSize))), ivec2(0), ivec2(mapSize - 1));
    return oct16Unpack(reliefNormalCode(layer, n));
  }
  return normalize(sum);
}

CR_CPU_GPU float reliefSrgbDecode(float c) {
  return c <= 0.04045f ? c / 12.92f : pow((c + 0.055f) / 1.055f, 2.4f);
}

CR_CPU_GPU vec3 reliefStoredColor(int layer, vec2 uv, int mapSize) {
  ivec2 n = clamp(ivec2(floor(uv * float(mapSize))), ivec2(0), ivec2(mapSize - 1));
  uint c = reliefColorCode(layer, n);
  vec3 srgb = vec3(float(c & 255u), float((c >> 8u) & 255u), float((c >> 16u) & 255u)) / 255.0f;
  return vec3(reliefSrgbDecode(srgb.x), reliefSrgbDecode(srgb.y), reliefSrgbDecode(srgb.z));
}

CR_CPU_GPU ReliefSample reliefSampleAt(ReliefParams P, vec3 p) {
  ivec3 cell = cellContaining(P.gridLo, P.cellSize, P.gridN, p);
  ReliefSample s;
  s.grey = reliefCellEntry(cell);
  s.inside = s.grey == kReliefBlack;
  s.layer = 0;
  s.crossingLayer = 0;
  s.uv = vec2(0.0f);
  s.lineDir = vec3(0.0f);
  s.gap = 0.0f;
  if (s.grey < 0) {
    return s;
  }
  CellProjection proj = reliefCellProjection(s.grey);
  vec3 local = worldToCellLocal(P.gridLo, P.cellSize, cell, p);
  CellPoint pt = projectInCell(proj, local);
  uint below = proj.domainMask & ((1u << uint(pt.face)) - 1u);
  s.layer = reliefFirstLayer(s.grey) + bitCount(below);
  s.crossingLayer = s.layer;
  s.uv = pt.uv;
  s.lineDir = pt.dist > 0.0f ? (clamp(local, vec3(0.0f), vec3(1.0f)) - pt.facePoint) / pt.dist
                             : -faceOutwardNormal(pt.face);
  // The face point's status (representation.h). A closed surface does not cross an external face
  // (the cell beyond would be G), so only an IG cell's face points (domain faces all six) may be
  // inside there; on a two-sided (open) model any face point may lie behind a sheet.
  bool inside = false;
  if (proj.domainMask == 63u || P.twoSided) {
    ivec2 n = clamp(ivec2(floor(pt.uv * float(P.mapSize))), ivec2(0), ivec2(P.mapSize - 1));
    inside = reliefFacePointInside(s.layer, n);
  }
  float stored = reliefStoredFraction(s.layer, pt.uv, P.mapSize);
  if (stored < 0.0f) {
    s.gap = kNoExit;
    s.inside = inside;
    return s;
  }
  // Toggle past each stored crossing the sample lies beyond; the crossings ascend along the line.
  float gap = stored * pt.lineLength - pt.dist;
  if (gap <= 0.0f) {
    inside = !inside;
    uint faceLayers = reliefFaceLayers(s.layer);
    int count = int(faceLayers & 15u);
    int extra = P.layerCount + int(faceLayers >> 4u) - 1;
    for (int m = 1; m < count; ++m) {
      float sm = reliefStoredFraction(extra + m, pt.uv, P.mapSize);
      if (sm < 0.0f) {
        break;
      }
      float g = sm * pt.lineLength - pt.dist;
      if (abs(g) < abs(gap)) {
        gap = g;
        s.crossingLayer = extra + m;
      }
      if (g > 0.0f) {
        break;
      }
      inside = !inside;
    }
  }
  s.gap = gap * P.cellSize;
  s.inside = inside;
  return s;
}

// The ray's parameter interval inside the grid's cube, (t0, t1); empty when t0 >= t1.
CR_CPU_GPU vec2 reliefBoxInterval(vec3 lo, vec3 hi, vec3 o, vec3 d) {
  float t0 = -kNoExit;
  float t1 = kNoExit;
  for (int a = 0; a < 3; ++a) {
    if (d[a] != 0.0f) {
      float ta = (lo[a] - o[a]) / d[a];
      float tb = (hi[a] - o[a]) / d[a];
      t0 = max(t0, min(ta, tb));
      t1 = min(t1, max(ta, tb));
    } else if (o[a] < lo[a] || o[a] > hi[a]) {
      t1 = -kNoExit;
    }
  }
  return vec2(t0, t1);
}

// Whether a sample lies on the stored surface, within `band` of it (world). The gap is measured
// along the sample's projection line, which may meet the surface at a grazing angle: a point on the
// surface then shows a gap of the reconstruction's error over the cosine, so the gap is taken
// across the surface (times |cos|) once it exceeds the band, up to a quarter of a cell.
CR_CPU_GPU bool reliefOnSurface(ReliefParams P, ReliefSample s, float band) {
  if (s.grey < 0 || !(s.gap < kNoExit)) {
    return false;
  }
  float g = abs(s.gap);
  if (g < band) {
    return true;
  }
  if (g > 0.25f * P.cellSize) {
    return false;
  }
  vec3 n = reliefStoredNormal(s.crossingLayer, s.uv, P.mapSize);
  return g * abs(dot(n, s.lineDir)) < band;
}

// The way the ray crosses a sample's nearest stored crossing, from the stored distances' own
// geometry: +1 where it moves to that sheet's outside, -1 to its inside, 0 where the slope is not
// known. `gap` is the sample's signed gap to the crossing (> 0 before it), `slope` d gap / d t along
// the ray, `inside` the sample's state: a ray that nears the crossing goes to the other side, one
// that recedes from it stays on its own.
CR_CPU_GPU float reliefSheetSide(float gap, float slope, bool inside) {
  if (slope == 0.0f) {
    return 0.0f;
  }
  bool toInside = ((slope < 0.0f) == (gap > 0.0f)) != inside;
  return toInside ? -1.0f : 1.0f;
}

// A start-band sample on the sheet the ray leaves: on the stored surface (reliefOnSurface), its
// nearest stored crossing not facing the ray, so that the band ends at another sheet within it (a
// crevice, a crease, the far side of a thin part) and the search sees that sheet. Which way the ray
// crosses the sheet is `side` (reliefSheetSide, from the stored distances); the stored normal, the
// mesh's smoothed shading normal, decides only where the distances give no slope (`side` 0); what
// each rule fixed, measured, is in src/DESIGN.md 3.6. `leaving` is +1 where the ray leaves to the
// outside, -1 to the inside.
CR_CPU_GPU bool reliefOnStartSheet(ReliefParams P, ReliefSample s, float band, vec3 d, float leaving,
                                   float side) {
  if (!reliefOnSurface(P, s, band)) {
    return false;
  }
  if (side != 0.0f) {
    return leaving * side > 0.0f;
  }
  vec3 n = reliefStoredNormal(s.crossingLayer, s.uv, P.mapSize);
  return leaving * dot(d, n) >= 0.0f;
}

// Whether reliefStoredFraction at (layer, uv) is bilinear: none of the four texels is empty. Near
// the edge of a sheet it is the nearest texel's value instead, a step that no slope measures.
CR_CPU_GPU bool reliefBilinearAt(int layer, vec2 uv, int mapSize) {
  vec2 st = uv * float(mapSize) - vec2(0.5f);
  ivec2 a = clamp(ivec2(floor(st)), ivec2(0), ivec2(mapSize - 2));
  const uint kEmpty = kDistanceEmpty;
  return reliefDistanceCode(layer, a) != kEmpty && reliefDistanceCode(layer, a + ivec2(1, 0)) != kEmpty &&
         reliefDistanceCode(layer, a + ivec2(0, 1)) != kEmpty &&
         reliefDistanceCode(layer, a + ivec2(1, 1)) != kEmpty;
}

// The gap (world) at the world point p of G cell g's `cell` to the stored crossing of layer
// `crossingLayer` on p's line, when that line starts on the domain face of layer `layer`; kNoExit
// where p is off the cell or that face, or the lookup there is not bilinear (reliefBilinearAt).
CR_CPU_GPU float reliefGapTo(ReliefParams P, int g, ivec3 cell, int layer, int crossingLayer, vec3 p) {
  vec3 local = worldToCellLocal(P.gridLo, P.cellSize, cell, p);
  if (min(min(local.x, local.y), local.z) < 0.0f || max(max(local.x, local.y), local.z) > 1.0f) {
    return kNoExit;
  }
  CellProjection proj = reliefCellProjection(g);
  CellPoint pt = projectInCell(proj, local);
  uint below = proj.domainMask & ((1u << uint(pt.face)) - 1u);
  if (reliefFirstLayer(g) + bitCount(below) != layer) {
    return kNoExit;
  }
  float stored = reliefStoredFraction(crossingLayer, pt.uv, P.mapSize);
  return stored < 0.0f || !reliefBilinearAt(crossingLayer, pt.uv, P.mapSize)
             ? kNoExit
             : (stored * pt.lineLength - pt.dist) * P.cellSize;
}

// d gap / d t along the ray of unit direction d at the world point p of G cell g, to the stored
// crossing of layer crossingLayer on the face of layer `layer` (a sample's nearest): the secant
// over kReliefSlopeTexels texels ahead of p, or behind it where ahead leaves the cell or the face;
// 0 where both do. The bilinear patch's own slope is no measure at a grazing ray: the stored codes
// scatter by about 1/100 texel, which tilts neighbouring patches by +-0.03 against one another
// (bones.off, N = 32), three times the cosine of a reflection at validReflection's floor.
CR_CPU_GPU float reliefGapSlope(ReliefParams P, int g, int layer, int crossingLayer, vec3 p, vec3 d) {
  ivec3 cell = cellContaining(P.gridLo, P.cellSize, P.gridN, p);
  float g0 = reliefGapTo(P, g, cell, layer, crossingLayer, p);
  if (!(g0 < kNoExit)) {
    return 0.0f;
  }
  float e = kReliefSlopeTexels * P.cellSize / float(P.mapSize);
  float ga = reliefGapTo(P, g, cell, layer, crossingLayer, p + e * d);
  if (ga < kNoExit) {
    return (ga - g0) / e;
  }
  float gb = reliefGapTo(P, g, cell, layer, crossingLayer, p - e * d);
  return gb < kNoExit ? (g0 - gb) / e : 0.0f;
}

// reliefOnStartSheet for the linear search's sample s at p.
CR_CPU_GPU bool reliefOnStartSheetAt(ReliefParams P, ReliefSample s, vec3 p, float band, vec3 d,
                                     float leaving) {
  if (!reliefOnSurface(P, s, band)) {
    return false;
  }
  float slope = reliefGapSlope(P, s.grey, s.layer, s.crossingLayer, p, d);
  return reliefOnStartSheet(P, s, band, d, leaving, reliefSheetSide(s.gap, slope, s.inside));
}

CR_CPU_GPU ReliefHit reliefMiss() {
  ReliefHit h;
  h.hit = false;
  h.t = 0.0f;
  h.p = vec3(0.0f);
  h.n = vec3(0.0f);
  h.color = vec3(0.0f);
  h.samples = 0.0f;
  return h;
}

// Samples a linear search may take: the ray crosses at most sqrt(3) N cell lengths of G cells
// (linearSteps each) and at most 3 N cells in all (one step each), plus the start; two-sided, one
// more sample before each cell's exit.
CR_CPU_GPU int reliefMaxLinearSamples(ReliefParams P) {
  return 2 * P.gridN * (P.linearSteps + 3) + 4 + (P.twoSided ? 3 * P.gridN : 0);
}

// The part of (tmin, tmax] inside the grid's cube, (t0, t1); empty when t0 >= t1. The ray comes
// from outside the grid exactly when t0 > tmin.
CR_CPU_GPU vec2 reliefGridSpan(ReliefParams P, vec3 o, vec3 d, float tmin, float tmax) {
  vec3 hi = P.gridLo + vec3(P.cellSize * float(P.gridN));
  vec2 span = reliefBoxInterval(P.gridLo, hi, o, d);
  return vec2(max(span.x, tmin), min(span.y, tmax));
}

// The linear search's next point after the sample s at tPrev: a step in a G cell; a W or B cell is
// crossed whole, to its exit along the ray; two-sided, a G cell's last sample lies just before its
// exit, since the next cell's state is not comparable.
CR_CPU_GPU float reliefLinearNext(ReliefParams P, vec3 o, vec3 d, ReliefSample s, float tPrev,
                                  float t1) {
  float nudge = kReliefCellNudge * P.cellSize;
  float tNext = tPrev + P.cellSize / float(P.linearSteps);
  if (s.grey < 0 || P.twoSided) {
    ivec3 cell = cellContaining(P.gridLo, P.cellSize, P.gridN, o + tPrev * d);
    vec3 clo = P.gridLo + P.cellSize * vec3(cell);
    float tExit = reliefBoxInterval(clo, clo + vec3(P.cellSize), o, d).y;
    if (s.grey < 0) {
      tNext = tExit + nudge;
    } else if (tNext > tExit - nudge) {
      tNext = tPrev < tExit - 2.0f * nudge ? tExit - nudge : tExit + nudge;
    }
  }
  return min(max(tNext, tPrev + nudge), t1);
}

// The paper's search (section 3.5.2): linear steps to the first sample whose state differs from
// the ray's, then bisection of that interval.
CR_CPU_GPU ReliefHit traceRelief(ReliefParams P, vec3 o, vec3 d, float tmin, float tmax) {
  ReliefHit h = reliefMiss();
  vec2 span = reliefGridSpan(P, o, d, tmin, tmax);
  float t0 = span.x;
  float t1 = span.y;
  if (!(t0 < t1)) {
    return h;
  }
  float step = P.cellSize / float(P.linearSteps);
  float band = kReliefStartBandTexels * P.cellSize / float(P.mapSize);

  ReliefSample s = reliefSampleAt(P, o + t0 * d);
  h.samples = s.grey >= 0 ? 1.0f : 0.0f;
  bool state = s.inside;
  bool inStartBand = false;
  if (t0 > tmin) {
    // The ray comes from outside the grid, so from outside the solid; two-sided, the state is the
    // side of the entry cell's sheets it enters on.
    state = P.twoSided ? s.inside : false;
  } else if (reliefOnSurface(P, s, band)) {
    state = dot(d, reliefStoredNormal(s.crossingLayer, s.uv, P.mapSize)) < 0.0f;
    inStartBand = true;
  }
  // The side the ray leaves to, as the sign of its direction against a sheet's outward normal.
  float leaving = state ? -1.0f : 1.0f;
  // A ray that starts in a G cell off the stored surface by its own line's measure may still start
  // on the surface (a secondary ray whose origin's line does not see the sheet it leaves): a first
  // crossing within the band of the origin is then that surface, and the search goes on past it
  // (crossings within the representation's error of the origin are ignored: src/DESIGN.md,
  // "Secondary rays").
  bool maySelfHit = t0 <= tmin && s.grey >= 0 && !inStartBand;

  float tPrev = t0;
  int maxSamples = reliefMaxLinearSamples(P);
  for (int it = 0; it < maxSamples; ++it) {
    if (!(tPrev < t1)) {
      break;
    }
    float tNext = reliefLinearNext(P, o, d, s, tPrev, t1);
    ReliefSample sn = reliefSampleAt(P, o + tNext * d);
    h.samples += sn.grey >= 0 ? 1.0f : 0.0f;
    if (P.twoSided && (sn.grey < 0 || sn.grey != s.grey)) {
      // Two-sided (an open surface): inside and outside are only the two sides of the sheets in
      // one cell, so the state starts afresh in every cell the ray enters, from its first sample
      // there (or from the stored normal, where the ray is still leaving the surface it started on).
      if (inStartBand && reliefOnStartSheetAt(P, sn, o + tNext * d, band, d, leaving)) {
        state = dot(d, reliefStoredNormal(sn.crossingLayer, sn.uv, P.mapSize)) < 0.0f;
      } else {
        inStartBand = false;
        state = sn.inside;
      }
      tPrev = tNext;
      s = sn;
      continue;
    }
    if (inStartBand) {
      if (reliefOnStartSheetAt(P, sn, o + tNext * d, band, d, leaving)) {
        tPrev = tNext;
        s = sn;
        continue;
      }
      inStartBand = false;
    }
    maySelfHit = maySelfHit && tNext - t0 < 2.0f * step;
    if (sn.inside != state) {
      // Bisect [tPrev, tNext]: tPrev keeps the starting state, tNext the other one.
      float a = tPrev;
      float b = tNext;
      ReliefSample sb = sn;
      ReliefSample sa = s;
      for (int k = 0; k < P.binarySteps; ++k) {
        float m = 0.5f * (a + b);
        ReliefSample sm = reliefSampleAt(P, o + m * d);
        h.samples += sm.grey >= 0 ? 1.0f : 0.0f;
        if (sm.inside == state) {
          a = m;
          sa = sm;
        } else {
          b = m;
          sb = sm;
        }
      }
      // Two-sided, a change of side away from every stored crossing is no surface: it is where
      // two lines disagree about the side of a sheet that ends in the cell (an open boundary).
      bool ghost = P.twoSided && !reliefOnSurface(P, sa, band) && !reliefOnSurface(P, sb, band);
      if (ghost || (maySelfHit && 0.5f * (a + b) - t0 < band)) {
        maySelfHit = false;
        state = sn.inside;
        tPrev = tNext;
        s = sn;
        continue;
      }
      h.hit = true;
      h.t = 0.5f * (a + b);
      h.p = o + h.t * d;
      // Attributes from the G-cell side of the crossing (one side may be a W or B cell).
      ReliefSample at = sb.grey >= 0 ? sb : sa;
      if (at.grey >= 0) {
        h.n = reliefStoredNormal(at.crossingLayer, at.uv, P.mapSize);
        h.color = reliefStoredColor(at.layer, at.uv, P.mapSize);
      } else {
        h.n = -d;
        h.color = vec3(1.0f);
      }
      return h;
    }
    tPrev = tNext;
    s = sn;
  }
  return h;
}
