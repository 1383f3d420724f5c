// SPDX-License-Identifier: MIT
// The relief search that skips empty space (the default; relief_trace.glsl's traceRelief is the
// linear search it replaced, kept as `--search linear`). Written once for the CPU and the GPU, like
// relief_trace.glsl, which it needs before it, with these storage functions beyond that file's:
//   int reliefSkipEntry(ivec3 cell)        G index >= 0, or a W or B cell with its reach (below)
//   uint reliefSubcellCode(int g, int sub) sub-cell sub = x + B (y + B z) of G cell g (below)
//   uvec4 reliefDistanceQuad(int layer, ivec2 a)  the codes of texels a, a + (1,0), a + (0,1),
//                                                 a + (1,1) (the four of a bilinear lookup)
// and the constants of skip_constants.glsl. The tables come from src/cuberelief/search/skip_grid.h,
// which proves each empty region empty:
// - a W or B cell's entry is -1 - (2 r + black): every cell within r cells of it (in each axis) is
//   of its kind, so the ray crosses that whole box in one step;
// - each G cell is cut into B x B x B sub-cells. Code 0: the stored surface (any crossing layer,
//   its bilinear patch, the walls where the inside test jumps) may pass through it. Else bit 7 is
//   the inside test's constant answer there and bits 0..6 hold r + 1: the sub-cells within r of it,
//   in this cell, are all empty too.
//
// The search (paper section 3.5.2 with the skips): from the ray's start, each step either crosses
// an empty box to its exit (no map lookup: its state is in the table) or, in an occupied sub-cell,
// takes a linear step of a cell length / linearSteps to a sample. The state is carried unchanged
// across empty boxes, since it only changes where the stored surface is. The first point whose
// state differs from the ray's brackets the crossing with the point before it, and the bracket is
// refined by regula falsi (Illinois) on the sample's signed gap to its nearest stored crossing,
// bisecting where a bracket end has no gap (a table point), until the crossing is known within
// kReliefRefineTexels texels, or until a sample lies within kReliefNewtonTexels of it by Newton's
// step on its gap (most hits: one or two probes). Each G cell's projection is set up once when the
// ray enters it; a sample is then the projection of one point, one gather of four distance codes
// per layer it tests, and the face point's status where that is read. The start rule, the
// two-sided rule and the self-hit rule are relief_trace.glsl's.

#ifndef CR_CPU_GPU_FLATTEN
#define CR_CPU_GPU_FLATTEN
#endif

// Below this 1 - delta the sample is at the projection's CoP, axis or plane.
const float kSkipMinK = 1.0e-30f;

// A G cell's projection as the search uses it, set up once per cell the ray enters. Every kind's
// direction is (q - origin) * mask (perspective: all of it; axial: across the axis; planar and
// parallel: along it, the parallel origin lying on the opposite face), and the face point is
// where that direction, from the origin, leaves the cell: the domain face of largest
// k_a = dir_a / (side_a - origin_a). 1 - k is then the sample's distance along its line as a
// fraction of the line (delta), so the inside test is stored fraction <= 1 - k, no square root.
struct SkipCell {
  int g;             // G index; -1 when no cell is set up
  int firstLayer;
  uint domainMask;
  bool readStatus;   // the face point's status is read: IG cells, two-sided models
  vec3 lo;           // the cell's corner (world)
  vec3 origin;       // CellProjection.origin
  vec3 mask;
  vec3 invHi;        // per axis 1 / (1 - origin), 0 where the + face is no domain face
  vec3 invLo;        // per axis 1 / (0 - origin), 0 where the - face is no domain face
};

// A sample of the maps in a G cell.
struct SkipSample {
  bool inside;
  int layer;          // map layer of the sample's domain face
  int crossingLayer;  // distance/normal layer of the stored crossing nearest to the sample
  vec2 uv;
  float gap;          // stored fraction - delta of that crossing (> 0 before it, <= 0 beyond);
                      // kNoExit where the line holds no surface
  vec3 dir;           // projection direction (cell-local, towards the face)
  float k;            // 1 - delta
  float slope;        // d gap / d t along the ray (world t), 0 where unknown (a nearest-texel
                      // fallback, no crossing)
};

// A point of the ray, evaluated: where it lies, and its state, from the tables or the maps.
struct SkipPoint {
  int cell;         // linear index of the grid cell holding it
  int g;            // its G index, -1 in a W or B cell
  bool coarse;      // in a W or B cell
  bool empty;       // in a W or B box or an empty sub-cell box: the state is the table's
  bool mapped;      // sampled: s holds the maps' answer
  bool inside;
  float exitT;      // empty: where the empty box ends along the ray
  float cellExitT;  // two-sided: where the ray leaves the grid cell
  SkipSample s;
};

CR_CPU_GPU float skipFaceInverse(uint domainMask, int face, float span) {
  return ((domainMask >> uint(face)) & 1u) != 0u ? 1.0f / span : 0.0f;
}

// 1 / d per component, a zero component standing for a tiny positive one: box exits along it are
// then far away and finite.
CR_CPU_GPU vec3 skipInverse(vec3 d) {
  return vec3(d.x != 0.0f ? 1.0f / d.x : 1.0e30f, d.y != 0.0f ? 1.0f / d.y : 1.0e30f,
              d.z != 0.0f ? 1.0f / d.z : 1.0e30f);
}

// Where the ray o + t d, inside the box [lo, hi], leaves it (invD = skipInverse(d)).
CR_CPU_GPU float skipBoxExit(vec3 lo, vec3 hi, vec3 o, vec3 invD) {
  vec3 far = mix(lo, hi, greaterThanEqual(invD, vec3(0.0f)));
  vec3 t = (far - o) * invD;
  return min(min(t.x, t.y), t.z);
}

CR_CPU_GPU SkipCell skipNoCell() {
  SkipCell c;
  c.g = -1;
  c.firstLayer = 0;
  c.domainMask = 0u;
  c.readStatus = false;
  c.lo = vec3(0.0f);
  c.origin = vec3(0.0f);
  c.mask = vec3(0.0f);
  c.invHi = vec3(0.0f);
  c.invLo = vec3(0.0f);
  return c;
}

CR_CPU_GPU SkipCell skipCellSetup(ReliefParams P, int g, ivec3 cell) {
  CellProjection proj = reliefCellProjection(g);
  SkipCell c;
  c.g = g;
  c.firstLayer = reliefFirstLayer(g);
  c.domainMask = proj.domainMask;
  c.readStatus = proj.domainMask == 63u || P.twoSided;
  c.lo = P.gridLo + P.cellSize * vec3(cell);
  c.origin = proj.origin;
  vec3 along = abs(proj.axis);
  c.mask = proj.kind == kProjectionPerspective
               ? vec3(1.0f)
               : (proj.kind == kProjectionAxial ? vec3(1.0f) - along : along);
  // The case parameters keep the origin off every domain face (cases.h), so the spans are > 0.
  vec3 o1 = vec3(1.0f) - proj.origin;
  uint m = proj.domainMask;
  c.invHi = vec3(skipFaceInverse(m, 1, o1.x), skipFaceInverse(m, 3, o1.y),
                 skipFaceInverse(m, 5, o1.z));
  c.invLo = vec3(skipFaceInverse(m, 0, -proj.origin.x), skipFaceInverse(m, 2, -proj.origin.y),
                 skipFaceInverse(m, 4, -proj.origin.z));
  return c;
}

// The stored fraction of a quad's codes at (w, nearest): bilinear with weights w, or the nearest
// texel's code where one of the four is empty, -1 where that one is empty too (as
// reliefStoredFraction, from one gather).
CR_CPU_GPU float skipStoredFraction(uvec4 c, vec2 w, ivec2 nearest) {
  const uint kEmpty = kDistanceEmpty;
  if (c.x == kEmpty || c.y == kEmpty || c.z == kEmpty || c.w == kEmpty) {
    uint n = nearest.y == 0 ? (nearest.x == 0 ? c.x : c.y) : (nearest.x == 0 ? c.z : c.w);
    return n == kEmpty ? -1.0f : float(n) / float(kDistanceMaxCode);
  }
  float top = mix(float(c.x), float(c.y), w.x);
  float bottom = mix(float(c.z), float(c.w), w.x);
  return mix(top, bottom, w.y) / float(kDistanceMaxCode);
}

// d (stored fraction) / d t of a quad's bilinear patch at weights w, the face point moving by
// dst (texels per unit t); 0 for the nearest-texel fallback, which is flat.
CR_CPU_GPU float skipFractionSlope(uvec4 c, vec2 w, vec2 dst) {
  const uint kEmpty = kDistanceEmpty;
  if (c.x == kEmpty || c.y == kEmpty || c.z == kEmpty || c.w == kEmpty) {
    return 0.0f;
  }
  float du = mix(float(c.y) - float(c.x), float(c.w) - float(c.z), w.y);
  float dv = mix(float(c.z) - float(c.x), float(c.w) - float(c.y), w.x);
  return (du * dst.x + dv * dst.y) / float(kDistanceMaxCode);
}

// The maps' answer at the world point p of the set-up cell (relief_trace.glsl's reliefSampleAt,
// with the projection from the cell's set-up), and the slope of its gap along the ray of unit
// direction d (for the refinement's Newton step; d = 0 where there is no ray).
CR_CPU_GPU SkipSample skipSampleCell(ReliefParams P, SkipCell c, vec3 p, vec3 d) {
  vec3 q = clamp((p - c.lo) / P.cellSize, vec3(0.0f), vec3(1.0f));
  vec3 dir = (q - c.origin) * c.mask;
  vec3 inv = mix(c.invLo, c.invHi, greaterThanEqual(dir, vec3(0.0f)));
  vec3 k3 = dir * inv;
  // Ties (an edge) go to the lower axis, as in projectInCell.
  int axis = k3.x >= k3.y ? (k3.x >= k3.z ? 0 : 2) : (k3.y >= k3.z ? 1 : 2);
  float k = max(max(k3.x, k3.y), k3.z);
  float dirAxis = axis == 0 ? dir.x : (axis == 1 ? dir.y : dir.z);
  int face = 2 * axis + (dirAxis >= 0.0f ? 1 : 0);
  if (!(k > 0.0f)) {
    // At the CoP, on the axis or on the plane: as projectionDirection, the first domain face.
    face = findLSB(c.domainMask);
    axis = face / 2;
  }
  float kc = max(k, kSkipMinK);
  vec3 f = clamp(q + (1.0f / kc - 1.0f) * dir, vec3(0.0f), vec3(1.0f));
  SkipSample s;
  s.uv = axis == 0 ? vec2(f.y, f.z) : (axis == 1 ? vec2(f.z, f.x) : vec2(f.x, f.y));
  // Along the ray (q' = d / cellSize): dir' = q' * mask, k' = dir'[axis] inv[axis], and the face
  // point f = q + (1/k - 1) dir moves by q' + (1/k - 1) dir' - (k' / k^2) dir.
  vec3 dq = d / P.cellSize;
  vec3 ddir = dq * c.mask;
  float dk = axis == 0 ? ddir.x * inv.x : (axis == 1 ? ddir.y * inv.y : ddir.z * inv.z);
  vec3 df = dq + (1.0f / kc - 1.0f) * ddir - (dk / (kc * kc)) * dir;
  vec2 dst = float(P.mapSize) *
             (axis == 0 ? vec2(df.y, df.z) : (axis == 1 ? vec2(df.z, df.x) : vec2(df.x, df.y)));
  s.layer = c.firstLayer + bitCount(c.domainMask & ((1u << uint(face)) - 1u));
  s.crossingLayer = s.layer;
  s.dir = dir;
  s.k = k;
  float delta = 1.0f - k;
  vec2 st = s.uv * float(P.mapSize) - vec2(0.5f);
  ivec2 a = clamp(ivec2(floor(st)), ivec2(0), ivec2(P.mapSize - 2));
  vec2 w = st - vec2(a);
  ivec2 nearest =
      clamp(ivec2(floor(s.uv * float(P.mapSize))), ivec2(0), ivec2(P.mapSize - 1)) - a;
  bool inside = false;
  if (c.readStatus) {
    inside = reliefFacePointInside(s.layer, a + nearest);
  }
  // Toggle past each stored crossing the sample lies beyond; the crossings ascend along the line,
  // so the first one beyond the sample, or an empty one, ends the walk. One loop for all layers:
  // most samples read the first layer only.
  uint faceLayers = reliefFaceLayers(s.layer);
  int count = int(faceLayers & 15u);
  int extra = P.layerCount + int(faceLayers >> 4u) - 1;
  float gap = kNoExit;
  s.slope = 0.0f;
  for (int m = 0; m < count; ++m) {
    int layer = m == 0 ? s.layer : extra + m;
    uvec4 codes = reliefDistanceQuad(layer, a);
    float sm = skipStoredFraction(codes, w, nearest);
    if (sm < 0.0f) {
      break;
    }
    float gm = sm - delta;
    if (abs(gm) < abs(gap)) {
      gap = gm;
      s.crossingLayer = layer;
      s.slope = skipFractionSlope(codes, w, dst) + dk;  // gap = fraction - (1 - k)
    }
    if (gm > 0.0f) {
      break;
    }
    inside = !inside;
  }
  s.gap = gap;
  s.inside = inside;
  return s;
}

// The state at the cell-local point q of G cell g (the skip grid's builder asks this of each
// empty sub-cell's center).
CR_CPU_GPU bool skipInsideAt(ReliefParams P, int g, ivec3 cell, vec3 q) {
  SkipCell c = skipCellSetup(P, g, cell);
  return skipSampleCell(P, c, c.lo + P.cellSize * q, vec3(0.0f)).inside;
}

// relief_trace.glsl's reliefOnSurface for a skip sample: within `band` (world) of its nearest
// stored crossing along its line, or across the surface from it at a grazing line.
CR_CPU_GPU bool skipOnSurface(ReliefParams P, SkipSample s, float band) {
  if (!(s.gap < kNoExit)) {
    return false;
  }
  float len = length(s.dir);
  float g = abs(s.gap) * len / max(s.k, kSkipMinK) * P.cellSize;
  if (g < band) {
    return true;
  }
  if (g > 0.25f * P.cellSize || !(len > 0.0f)) {
    return false;
  }
  vec3 n = reliefStoredNormal(s.crossingLayer, s.uv, P.mapSize);
  return g * abs(dot(n, s.dir)) / len < band;
}

// relief_trace.glsl's reliefOnStartSheet for a skip sample: on the stored surface and not on a
// sheet that faces the ray, by the secant of its gap (reliefGapSlope, reliefSheetSide), else its
// stored normal. g is the sample's G index, p its world point.
CR_CPU_GPU bool skipOnStartSheet(ReliefParams P, int g, SkipSample s, vec3 p, float band, vec3 d,
                                 float leaving) {
  if (!skipOnSurface(P, s, band)) {
    return false;
  }
  float slope = reliefGapSlope(P, g, s.layer, s.crossingLayer, p, d);
  float side = reliefSheetSide(s.gap, slope, s.inside);
  if (side != 0.0f) {
    return leaving * side > 0.0f;
  }
  vec3 n = reliefStoredNormal(s.crossingLayer, s.uv, P.mapSize);
  return leaving * dot(d, n) >= 0.0f;
}

CR_CPU_GPU SkipSample skipNoSample() {
  SkipSample s;
  s.inside = false;
  s.layer = 0;
  s.crossingLayer = 0;
  s.uv = vec2(0.0f);
  s.gap = kNoExit;
  s.dir = vec3(0.0f);
  s.k = 0.0f;
  s.slope = 0.0f;
  return s;
}

// Where the point p of the ray lies: in a W or B box (every cell within the entry's reach), in an
// empty sub-cell box (within its reach, in its G cell), or in an occupied sub-cell; and the
// table's state of an empty one. No sample.
CR_CPU_GPU SkipPoint skipLocate(ReliefParams P, vec3 o, vec3 invD, vec3 p) {
  ivec3 cell = cellContaining(P.gridLo, P.cellSize, P.gridN, p);
  int e = reliefSkipEntry(cell);
  SkipPoint r;
  r.cell = cell.x + P.gridN * (cell.y + P.gridN * cell.z);
  r.g = max(e, -1);
  r.coarse = e < 0;
  r.mapped = false;
  r.s = skipNoSample();
  int B = P.subcells;
  vec3 cellLo = P.gridLo + P.cellSize * vec3(cell);
  ivec3 sub = clamp(ivec3(floor((p - cellLo) * (float(B) / P.cellSize))), ivec3(0), ivec3(B - 1));
  uint code = reliefSubcellCode(max(e, 0), sub.x + B * (sub.y + B * sub.z));
  int coarseCode = -e - 1;
  // The empty box: a W or B cell's reach in cells of the grid, an empty sub-cell's in sub-cells of
  // its cell (both codes store reach + 1 where 0 would mean occupied).
  int reach = r.coarse ? coarseCode >> 1 : int(code & kSubcellReachMask) - 1;
  r.empty = r.coarse || reach >= 0;
  r.inside = r.coarse ? (coarseCode & 1) != 0 : code >= kSubcellInside;
  float unit = r.coarse ? P.cellSize : P.cellSize / float(B);
  vec3 base = r.coarse ? P.gridLo : cellLo;
  ivec3 at = r.coarse ? cell : sub;
  ivec3 limit = ivec3(r.coarse ? P.gridN : B);
  vec3 lo = base + unit * vec3(max(at - ivec3(reach), ivec3(0)));
  vec3 hi = base + unit * vec3(min(at + ivec3(reach + 1), limit));
  r.exitT = skipBoxExit(lo, hi, o, invD);
  r.cellExitT = kNoExit;
  if (P.twoSided) {
    r.cellExitT = skipBoxExit(cellLo, cellLo + vec3(P.cellSize), o, invD);
  }
  return r;
}

// The linear search's next point after the point at t (relief_trace.glsl): a lattice step in a G
// cell, the exit of a W or B box (where the lattice starts again), the first lattice point past an
// empty sub-cell box; two-sided, a G cell's last point lies just before its exit. Returns the next
// point and the lattice's start after it.
CR_CPU_GPU vec2 skipNextPoint(ReliefParams P, SkipPoint at, float t, float tStart, float t1) {
  float step = P.cellSize / float(P.linearSteps);
  float nudge = kReliefCellNudge * P.cellSize;
  float tNext = t + step;
  bool restart = false;
  if (at.coarse) {
    tNext = at.exitT + nudge;
    restart = true;
  } else if (at.empty) {
    tNext = max(tStart + ceil((at.exitT - tStart) / step) * step, t + step);
  }
  if (P.twoSided && !at.coarse && tNext > at.cellExitT - nudge) {
    tNext = t < at.cellExitT - 2.0f * nudge ? at.cellExitT - nudge : at.cellExitT + nudge;
    restart = true;
  }
  tNext = min(max(tNext, t + nudge), t1);
  return vec2(tNext, restart ? tNext : tStart);
}

// Whether a bracket's ends measured their gap to the same stored crossing (the same face and
// layer), so that the gaps are one continuous function of t between them: the secant's premise.
CR_CPU_GPU bool skipSameCrossing(SkipPoint a, SkipPoint b) {
  return a.mapped && b.mapped && a.s.gap < kNoExit && b.s.gap < kNoExit &&
         a.s.gap * b.s.gap < 0.0f && a.s.layer == b.s.layer &&
         a.s.crossingLayer == b.s.crossingLayer;
}

// Iterations the search may take: each crosses an empty box or takes a linear step, and a ray
// crosses at most 3 N cells, each in at most 3 B sub-cell boxes and sqrt(3) linearSteps steps,
// with a few more at the boundaries; then the refinements.
CR_CPU_GPU int reliefSkipMaxIterations(ReliefParams P) {
  return 3 * P.gridN * (3 * P.subcells + 2 * P.linearSteps + 4) + 8;
}

// The grid coordinates of the cell of linear index `cell` (i + N (j + N k)).
CR_CPU_GPU ivec3 skipCellCoords(ReliefParams P, int cell) {
  int n = P.gridN;
  return ivec3(cell % n, (cell / n) % n, cell / (n * n));
}

// The state a ray's search starts its loop with: the ray and what follows from it and the model,
// and the walk as the start and the start band leave it (its last point, its state). The loop
// keeps its own state in locals, which the CPU holds in registers: the same loop over the fields
// of a struct passed by reference ran 10% slower there, and llvmpipe's vector passes slowed too.
struct SkipSearch {
  vec3 o;
  vec3 d;
  vec3 invD;
  float t0;  // the ray's span in the grid
  float t1;
  float band;       // the start band (world)
  float texel;      // a texel's side (world)
  float tolerance;  // the refinement's (world)
  float step;       // a linear step (world)
  int maxIterations;
  SkipCell cell;    // the G cell set up last
  SkipPoint cur;    // the last point, whose state is the ray's
  float t;          // cur's
  float tStart;     // where the linear steps started
  bool state;       // the ray's state: inside the solid (two-sided: behind the cell's sheets)
  bool maySelfHit;  // a crossing within the band of the start may be the surface the ray leaves
  bool startBand;   // the ray starts on the surface it leaves and is still on it
  bool pending;     // the start band's first point off that surface, sampled there, at tPending
  float tPending;
  float samples;
};

// The start: from outside the grid the ray is outside the solid (two-sided: on the side of the
// entry cell's sheets it enters on) and needs no sample; inside it the origin's sample, and the
// start rule while the ray is within the band of the surface it leaves. A batch whose rays all
// start outside the grid compiles none of it (raysFromOutside, a constant in the shaders).
// `entered`: as traceReliefSkipFrom's.
CR_CPU_GPU SkipSearch skipSearchStart(ReliefParams P, vec3 o, vec3 d, vec2 span, float tmin,
                                      bool entered) {
  SkipSearch S;
  S.o = o;
  S.d = d;
  S.invD = skipInverse(d);
  S.t0 = span.x;
  S.t1 = span.y;
  S.band = kReliefStartBandTexels * P.cellSize / float(P.mapSize);
  S.texel = P.cellSize / float(P.mapSize);
  S.tolerance = kReliefRefineTexels * S.texel;
  S.step = P.cellSize / float(P.linearSteps);
  S.maxIterations = reliefSkipMaxIterations(P);
  S.cell = skipNoCell();
  vec3 p0 = o + S.t0 * d;
  S.cur = skipLocate(P, o, S.invD, p0);
  S.t = S.t0;
  S.tStart = S.t0;
  S.state = false;
  S.maySelfHit = false;
  S.startBand = false;
  S.pending = false;
  S.tPending = S.t0;
  S.samples = 0.0f;
  bool fromOutside = P.raysFromOutside || S.t0 > tmin || entered;
  bool solidEntry = fromOutside && !P.twoSided && !entered;
  if (!P.raysFromOutside || P.twoSided) {
    if (S.cur.g >= 0) {
      S.cell = skipCellSetup(P, S.cur.g, skipCellCoords(P, S.cur.cell));
      S.cur.s = skipSampleCell(P, S.cell, p0, d);
      S.cur.mapped = !solidEntry && (!fromOutside || !S.cur.empty);
    }
    if (S.cur.mapped) {
      S.cur.inside = S.cur.s.inside;
    }
    S.samples = S.cur.mapped ? 1.0f : 0.0f;
    S.state = solidEntry ? false : S.cur.inside;
  }
  if (!P.raysFromOutside) {
    if (!fromOutside && S.cur.mapped && skipOnSurface(P, S.cur.s, S.band)) {
      S.state = dot(d, reliefStoredNormal(S.cur.s.crossingLayer, S.cur.s.uv, P.mapSize)) < 0.0f;
      S.startBand = true;
    }
    S.maySelfHit = !fromOutside && S.cur.mapped && !S.startBand;
  }
  return S;
}

// The start band: samples at the lattice points while they lie on the surface the ray leaves.
// The first point off it is compared in the search (`pending`).
CR_CPU_GPU_FLATTEN SkipSearch skipStartBand(ReliefParams P, SkipSearch S) {
  float leaving = S.state ? -1.0f : 1.0f;
  for (int it = 0; it < S.maxIterations && S.startBand; ++it) {
    if (!(S.t < S.t1)) {
      S.startBand = false;
      break;
    }
    vec2 n = skipNextPoint(P, S.cur, S.t, S.tStart, S.t1);
    S.tStart = n.y;
    vec3 p = S.o + n.x * S.d;
    SkipPoint next = skipLocate(P, S.o, S.invD, p);
    if (next.g >= 0) {
      if (next.g != S.cell.g) {
        S.cell = skipCellSetup(P, next.g, skipCellCoords(P, next.cell));
      }
      next.s = skipSampleCell(P, S.cell, p, S.d);
      next.mapped = true;
      next.inside = next.s.inside;
    }
    S.samples += next.mapped ? 1.0f : 0.0f;
    bool on = next.mapped && skipOnStartSheet(P, next.g, next.s, p, S.band, S.d, leaving);
    if (P.twoSided && next.cell != S.cur.cell) {
      // Two-sided, the state starts afresh in each cell (relief_trace.glsl).
      if (on) {
        S.state =
            dot(S.d, reliefStoredNormal(next.s.crossingLayer, next.s.uv, P.mapSize)) < 0.0f;
      } else {
        S.startBand = false;
        S.state = next.inside;
      }
      S.t = n.x;
      S.cur = next;
      continue;
    }
    if (on) {
      S.t = n.x;
      S.cur = next;
      continue;
    }
    S.startBand = false;
    S.pending = true;
    S.tPending = n.x;
  }
  return S;
}

// A bracket [t, tb] of a crossing: its near end is the walk's point (t, cur), whose state is the
// ray's; the far end b, at tb, differs from it.
struct SkipBracket {
  float tb;
  SkipPoint b;
  float ga;  // the secant's weights: the ends' gaps, Illinois-halved
  float gb;
  bool keptA;  // the last probe kept the near end (moved the far one)
  bool keptB;
  int refinements;
  float tResume;  // where the search goes on if the crossing is no hit
  SkipPoint resume;
};

// The bracket [t, te] between the walk's point a and the point b at te, which differs from it.
CR_CPU_GPU SkipBracket skipOpenBracket(SkipPoint a, SkipPoint b, float te) {
  SkipBracket br;
  br.tb = te;
  br.b = b;
  br.ga = a.s.gap;
  br.gb = b.s.gap;
  br.keptA = false;
  br.keptB = false;
  br.refinements = 0;
  br.tResume = te;
  br.resume = b;
  return br;
}

// Two-sided, a change of side away from every stored crossing is no surface: it is where two
// lines disagree about the side of a sheet that ends in the cell (an open boundary).
CR_CPU_GPU bool skipGhostCrossing(ReliefParams P, SkipPoint a, SkipPoint b, float band) {
  return P.twoSided && !(a.mapped && skipOnSurface(P, a.s, band)) &&
         !(b.mapped && skipOnSurface(P, b.s, band));
}

// The refinement's next probe in the bracket [t, tb] whose ends a and b measured gaps ga and gb
// (Illinois-weighted): by regula falsi where both measured their gap to the same stored crossing
// (`same`; Newton from the end nearer the crossing where its step stays inside), the probe a
// little past the estimate to the side of the end the last probe did not move (`keptA`: b moved),
// so that a good estimate is bracketed within the tolerance by two probes, each far enough from
// the crossing that rounding (FMA contraction on the GPU, not in C++) cannot decide its side.
// Bisection otherwise.
CR_CPU_GPU float skipRefinementProbe(float t, float tb, float ga, float gb, SkipSample a,
                                     SkipSample b, bool same, bool keptA, float tolerance) {
  float te = 0.5f * (t + tb);
  if (!same) {
    return te;
  }
  // Newton from the end nearer the crossing (the gap is smooth within a texel, where the bracket
  // soon lies), else the secant.
  float est = (t * gb - tb * ga) / (gb - ga);
  bool fromA = abs(a.gap) < abs(b.gap);
  float slope = fromA ? a.slope : b.slope;
  float newton = fromA ? t - a.gap / slope : tb - b.gap / slope;
  if (slope != 0.0f && newton > t && newton < tb) {
    est = newton;
  }
  float past = kReliefProbeOffset * tolerance;
  // After b moved (a kept), go below the estimate to move a; else above, to move b.
  te = keptA ? est - past : est + past;
  if (!(te > t && te < tb)) {
    te = keptA ? est + past : est - past;
  }
  if (!(te > t && te < tb)) {
    te = 0.5f * (t + tb);
  }
  return te;
}

// Where a refinement settles, as (1, the hit's t), or (0, 0) while it goes on (or while the
// search is not refining): a bracket [t, tb] within the tolerance, or within twice it where the
// gaps place the crossing by the secant inside it (`same`; the probes set at 0.45 tolerances either
// side of an estimate leave a bracket of up to about twice that when the estimate was off by a
// tolerance); or the probe s just taken at te is within kReliefNewtonTexels of the crossing both
// ends measure, by Newton's step on its gap, which lands inside the bracket: the hit is there; or
// the refinement steps are spent.
CR_CPU_GPU vec2 skipSettled(bool refining, float t, float tb, float ga, float gb, bool same,
                            SkipSample s, float te, int refinements, float tolerance,
                            float texel) {
  float settle = same ? 2.0f * tolerance : tolerance;
  float newtonHit = te - s.gap / s.slope;
  bool newtonSettles = refining && same && s.slope != 0.0f && newtonHit >= t && newtonHit <= tb &&
                       abs(newtonHit - te) <= kReliefNewtonTexels * texel;
  if (!(refining &&
        (newtonSettles || tb - t <= settle || refinements >= kReliefMaxRefinements))) {
    return vec2(0.0f);
  }
  return vec2(1.0f, newtonSettles
                        ? newtonHit
                        : (same ? clamp((t * gb - tb * ga) / (gb - ga), t, tb) : 0.5f * (t + tb)));
}

// The hit at tHit, with the normal and color of the sampled point attr (a table point has none).
CR_CPU_GPU ReliefHit skipHitAt(ReliefParams P, vec3 o, vec3 d, float tHit, SkipPoint attr) {
  ReliefHit h = reliefMiss();
  h.hit = true;
  h.t = tHit;
  h.p = o + tHit * d;
  if (attr.mapped) {
    h.n = reliefStoredNormal(attr.s.crossingLayer, attr.s.uv, P.mapSize);
    h.color = reliefStoredColor(attr.s.layer, attr.s.uv, P.mapSize);
  } else {
    h.n = -d;
    h.color = vec3(1.0f);
  }
  return h;
}

// The search. On a SIMD machine every lane runs every line of a loop's body while any lane is in
// the loop (llvmpipe runs each such body at least once), so the search is one loop whose body
// takes one sample, for a linear step or a refinement step alike, around an inner loop that only
// looks the tables up (the walk through empty space); the start and the start band before it and
// the hit's attributes after it. Each iteration: the next point, the walk, the sample, then the
// bracket or its refinement, until the ray leaves the grid or a crossing settles into a hit. The
// first point whose state differs from the ray's brackets a crossing with the point before; the
// bracket is refined (skipRefinementProbe) until it settles (skipSettled); Illinois: an end kept
// twice has its gap halved. `entered`: tmin is not the ray's origin but a point of it
// (reference/cuberelief/reference/relief_geometry.h searches cell by cell, from a point before each
// cell), so the state there is that point's test, without the start rule, from inside the grid as
// from outside it; the linear steps start there.
CR_CPU_GPU ReliefHit traceReliefSkipFrom(ReliefParams P, vec3 o, vec3 d, float tmin, float tmax,
                                         bool entered) {
  vec2 span = reliefGridSpan(P, o, d, tmin, tmax);
  if (!(span.x < span.y)) {
    return reliefMiss();
  }
  SkipSearch S = skipSearchStart(P, o, d, span, tmin, entered);
  if (!P.raysFromOutside && S.startBand) {
    S = skipStartBand(P, S);
  }
  SkipCell cell = S.cell;
  SkipPoint cur = S.cur;  // the bracket's near end while refining
  SkipPoint next = cur;
  float t = S.t;
  float tStart = S.tStart;
  bool state = S.state;
  bool maySelfHit = S.maySelfHit;
  bool pending = S.pending;
  float samples = S.samples;
  bool refining = false;
  SkipBracket br = skipOpenBracket(cur, cur, t);
  bool done = false;
  bool found = false;
  float tHit = t;
  SkipPoint attr = cur;
  for (int it = 0; it < S.maxIterations && !done && (pending || refining || t < S.t1); ++it) {
    float te = S.tPending;  // the pending point, the refinement's probe or the next lattice point
    if (!pending) {
      if (refining) {
        te = skipRefinementProbe(t, br.tb, br.ga, br.gb, cur.s, br.b.s,
                                 skipSameCrossing(cur, br.b), br.keptA, S.tolerance);
      } else {
        vec2 n = skipNextPoint(P, cur, t, tStart, S.t1);
        te = n.x;
        tStart = n.y;
      }
    }
    // The walk: past every empty box whose state is the ray's (two-sided: in the same cell).
    for (int k = 0; k < S.maxIterations; ++k) {
      next = skipLocate(P, o, S.invD, o + te * d);
      bool skip = !pending && !refining && next.empty && next.inside == state && te < S.t1 &&
                  (!P.twoSided || next.cell == cur.cell);
      if (!skip) {
        break;
      }
      t = te;
      cur = next;
      vec2 n = skipNextPoint(P, cur, t, tStart, S.t1);
      te = n.x;
      tStart = n.y;
    }
    if (!pending && !refining && !(te < S.t1) && next.empty && next.inside == state) {
      done = true;  // the ray leaves the grid (or its range) in an empty box of its state
      continue;
    }
    // The sample at te (in an empty box it is the table's state). A pending point was sampled,
    // and counted, in the start band.
    if (next.g >= 0) {
      if (next.g != cell.g) {
        cell = skipCellSetup(P, next.g, skipCellCoords(P, next.cell));
      }
      next.s = skipSampleCell(P, cell, o + te * d, d);
      next.mapped = true;
      next.inside = next.s.inside;
    }
    samples += next.mapped && !pending ? 1.0f : 0.0f;
    pending = false;
    if (!refining) {
      if (P.twoSided && next.cell != cur.cell) {
        state = next.inside;  // two-sided, the state starts afresh in each cell
        t = te;
        cur = next;
        continue;
      }
      maySelfHit = maySelfHit && te - S.t0 < 2.0f * S.step;
      refining = next.inside != state;
      if (refining) {
        br = skipOpenBracket(cur, next, te);
      } else {
        t = te;
        cur = next;
      }
    } else {
      ++br.refinements;  // the probe replaces the bracket end of its state
      bool moveA = next.inside == state;
      br.ga = moveA ? next.s.gap : br.ga * (br.keptA ? 0.5f : 1.0f);
      br.gb = moveA ? br.gb * (br.keptB ? 0.5f : 1.0f) : next.s.gap;
      br.keptA = !moveA;
      br.keptB = moveA;
      if (moveA) {
        t = te;
        cur = next;
      } else {
        br.tb = te;
        br.b = next;
      }
    }
    vec2 settled = skipSettled(refining, t, br.tb, br.ga, br.gb, skipSameCrossing(cur, br.b),
                               next.s, te, br.refinements, S.tolerance, S.texel);
    if (settled.x != 0.0f) {
      refining = false;
      tHit = settled.y;
      if (skipGhostCrossing(P, cur, br.b, S.band) || (maySelfHit && tHit - S.t0 < S.band)) {
        maySelfHit = false;
        state = br.resume.inside;
        t = br.tResume;
        cur = br.resume;
      } else {
        done = true;
        found = true;
        // Attributes from the sampled bracket end nearer the hit (a table end has none).
        attr = cur.mapped && (!br.b.mapped || tHit - t < br.tb - tHit) ? cur : br.b;
      }
    }
  }
  ReliefHit h = found ? skipHitAt(P, o, d, tHit, attr) : reliefMiss();
  h.samples = samples;
  return h;
}

// The search from the ray's origin at tmin (the start rule there), over the whole grid.
CR_CPU_GPU ReliefHit traceReliefSkip(ReliefParams P, vec3 o, vec3 d, float tmin, float tmax) {
  return traceReliefSkipFrom(P, o, d, tmin, tmax, false);
}
