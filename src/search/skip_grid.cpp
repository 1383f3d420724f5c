// SPDX-License-Identifier: MIT
#include <cuberelief/search/skip_grid.h>

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cstddef>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cuberelief/search/relief_cpu_env.h>
#include <cuberelief/search/search_options.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/stopwatch.h>

namespace cr {

namespace {

// A W or B cell's reach is capped: a box of 2 * 16 + 1 cells already crosses most grids in a step,
// and the cap bounds the dilation passes that measure it.
constexpr int kMaxCellReach = 16;

// What one stored crossing layer does on the lines of one quad (four texel centers and, at the
// face's border, the half texel beyond them that the lookup extrapolates into).
struct LayerSpan {
  bool present = false;  // some line of the quad has this crossing (a fraction >= 0)
  bool partial = false;  // and some line has none
  float lo = 0.0f;       // the fraction's range where present
  float hi = 0.0f;
};

struct QuadProfile {
  std::array<LayerSpan, kMaxCrossingLayers> layers{};
  int count = 0;             // layers the search may read (it stops at the first absent one)
  bool status = false;       // the face point's status, where the four agree
  bool mixedStatus = false;  // they do not (only where the search reads the status)
};

// A range of delta on the lines of one quad where the inside test may change.
struct Span {
  float lo, hi;
};

// One domain face of the cell being built.
struct FaceInfo {
  int face = 0;
  uint32_t layer = 0;
};

// For each cell of an n x n x n grid (x + n (y + n z)) that is not marked: how many cells it
// reaches along every axis before a marked one (the Chebyshev distance to the nearest marked cell,
// less one), at most `cap`; -1 for marked cells. The chessboard distance transform: two raster
// passes over the 3 x 3 x 3 neighbourhood, exact for this metric (Rosenfeld and Pfaltz 1966;
// Borgefors 1984 for any dimension).
std::vector<int> reachToMarked(const std::vector<uint8_t>& marked, int n, int cap) {
  // On a copy padded by one cell of `far` on every side, so the passes need no bounds checks.
  const int m = n + 2;
  const auto at = [m](int x, int y, int z) {
    return ptrdiff_t(x) + ptrdiff_t(m) * (ptrdiff_t(y) + ptrdiff_t(m) * ptrdiff_t(z));
  };
  const int far = cap + 1;
  std::vector<int> dist(size_t(m) * size_t(m) * size_t(m), far);
  bool any = false;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
        if (marked[size_t(x) + size_t(n) * (size_t(y) + size_t(n) * size_t(z))]) {
          dist[size_t(at(x + 1, y + 1, z + 1))] = 0;
          any = true;
        }
  // The 13 neighbours before a cell in raster order; the other 13 are their opposites.
  std::array<ptrdiff_t, 13> before{};
  int count = 0;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if ((dz != 0 ? dz : dy != 0 ? dy : dx) < 0) before[size_t(count++)] = at(dx, dy, dz);
  if (any) {
    for (int pass = 0; pass < 2; ++pass) {
      const ptrdiff_t sign = pass == 0 ? 1 : -1;
      for (int i = 1; i <= n; ++i)
        for (int j = 1; j <= n; ++j)
          for (int k = 1; k <= n; ++k) {
            const ptrdiff_t p = pass == 0 ? at(k, j, i) : at(m - 1 - k, m - 1 - j, m - 1 - i);
            int best = dist[size_t(p)];
            for (ptrdiff_t o : before) best = std::min(best, dist[size_t(p + sign * o)] + 1);
            dist[size_t(p)] = best;
          }
    }
  }
  std::vector<int> reach(marked.size());
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const size_t c = size_t(x) + size_t(n) * (size_t(y) + size_t(n) * size_t(z));
        reach[c] = marked[c] ? -1 : std::min(dist[size_t(at(x + 1, y + 1, z + 1))] - 1, cap);
      }
  return reach;
}

class CellBuilder {
 public:
  CellBuilder(const Representation& rep, glsl::ReliefCpuEnv env,
              const glsl::ReliefCpuEnv::ReliefParams& params, int subcells)
      : rep_(rep), env_(env), params_(params), b_(subcells), t_(rep.texture_size) {
    // Quad i spans [grid_[i], grid_[i + 1]] of u (and of v): from texel center to texel center,
    // out to the face's border at both ends.
    grid_.resize(size_t(t_));
    for (int k = 0; k < t_; ++k) grid_[size_t(k)] = (float(k) + 0.5f) / float(t_);
    grid_.front() = 0.0f;
    grid_.back() = 1.0f;
  }

  // The codes of G cell g, B^3 of them, into `out`; returns the occupied count.
  size_t build(uint32_t g, uint8_t* out) {
    const GreyCellRecord& cell = rep_.cells[g];
    proj_ = cell.projection;
    cornerFace_ = -1;
    readStatus_ = proj_.domainMask == 63u || rep_.surface == SurfaceRule::TwoSided;
    occupied_.assign(size_t(b_) * size_t(b_) * size_t(b_), 0);
    faces_.clear();
    uint32_t layer = cell.first_layer;
    for (int f = 0; f < 6; ++f)
      if (glsl::isDomainFace(proj_, f)) faces_.push_back({f, layer++});

    for (const FaceInfo& fi : faces_) {
      setFace(fi);
      for (int j = 0; j + 1 < t_; ++j)
        for (int i = 0; i + 1 < t_; ++i) {
          const QuadProfile q = profile(fi, i, j);
          markChanges(fi, i, j, q);
        }
    }
    // Where two faces' regions meet: the lines through their common edge.
    for (size_t x = 0; x < faces_.size(); ++x)
      for (size_t y = x + 1; y < faces_.size(); ++y)
        if (faces_[x].face / 2 != faces_[y].face / 2) markEdge(faces_[x], faces_[y]);
    // Planar: the two faces' lines meet at the plane (delta = 1).
    if (proj_.kind == glsl::kProjectionPlanar && faces_.size() == 2 &&
        faces_[0].face / 2 == faces_[1].face / 2)
      for (int j = 0; j + 1 < t_; ++j)
        for (int i = 0; i + 1 < t_; ++i) {
          const QuadProfile p = profile(faces_[0], i, j), q = profile(faces_[1], i, j);
          if (!uncertain(p, 1.0f) && !uncertain(q, 1.0f) && state(p, 1.0f) != state(q, 1.0f)) {
            mark(faces_[0], i, j, {1.0f, 1.0f});
            mark(faces_[1], i, j, {1.0f, 1.0f});
          }
        }
    return encode(g, cell, out);
  }

 private:
  size_t index(int x, int y, int z) const {
    return size_t(x) + size_t(b_) * (size_t(y) + size_t(b_) * size_t(z));
  }

  uint16_t code(uint32_t layer, int i, int j) const {
    return rep_.distance[(size_t(layer) * size_t(t_) + size_t(j)) * size_t(t_) + size_t(i)];
  }

  uint32_t crossingLayer(const FaceInfo& f, int m) const {
    return m == 0 ? f.layer : rep_.layer_count + rep_.extraFirst(f.layer) + uint32_t(m) - 1;
  }

  // relief_skip.glsl's skipSampleCell over the quad (i, j): the range of each layer's fraction, as
  // bilinear (extrapolated at the border) or nearest-texel lookups give it, and the status.
  QuadProfile profile(const FaceInfo& f, int i, int j) const {
    QuadProfile q;
    const float wx0 = i == 0 ? -0.5f : 0.0f, wx1 = i == t_ - 2 ? 1.5f : 1.0f;
    const float wy0 = j == 0 ? -0.5f : 0.0f, wy1 = j == t_ - 2 ? 1.5f : 1.0f;
    const int layers = int(rep_.crossingLayers(f.layer));
    for (int m = 0; m < layers; ++m) {
      const uint32_t l = crossingLayer(f, m);
      const std::array<uint16_t, 4> c = {code(l, i, j), code(l, i + 1, j), code(l, i, j + 1),
                                         code(l, i + 1, j + 1)};
      const int empty = int(std::count(c.begin(), c.end(), kDistanceEmpty));
      LayerSpan& s = q.layers[size_t(m)];
      if (empty == 4) break;
      if (empty > 0) {
        // The nearest-texel fallback: one of the codes present, or none.
        s.present = s.partial = true;
        s.lo = 1.0f;
        s.hi = 0.0f;
        for (uint16_t v : c)
          if (v != kDistanceEmpty) {
            s.lo = std::min(s.lo, float(v) / 65534.0f);
            s.hi = std::max(s.hi, float(v) / 65534.0f);
          }
      } else {
        const auto at = [&](float wx, float wy) {
          const float top = float(c[0]) + (float(c[1]) - float(c[0])) * wx;
          const float bottom = float(c[2]) + (float(c[3]) - float(c[2])) * wx;
          return (top + (bottom - top) * wy) / 65534.0f;
        };
        const std::array<float, 4> v = {at(wx0, wy0), at(wx1, wy0), at(wx0, wy1), at(wx1, wy1)};
        s.lo = *std::min_element(v.begin(), v.end());
        s.hi = *std::max_element(v.begin(), v.end());
        if (s.hi < 0.0f) break;  // extrapolated below 0 everywhere: read as no crossing
        s.present = true;
        if (s.lo < 0.0f) {  // below 0 on part of the quad: no crossing there
          s.partial = true;
          s.lo = 0.0f;
        }
      }
      q.count = m + 1;
    }
    if (readStatus_) {
      const size_t row = size_t(f.layer) * size_t(t_) * size_t(t_);
      int inside = 0;
      for (int dj = 0; dj < 2; ++dj)
        for (int di = 0; di < 2; ++di)
          inside += rep_.insideAt(row + size_t(j + dj) * size_t(t_) + size_t(i + di));
      q.status = inside == 4;
      q.mixedStatus = inside != 0 && inside != 4;
    }
    return q;
  }

  // The ranges of delta where the inside test may change along the quad's lines.
  // Marks the ranges of delta where the inside test may change along the quad's lines.
  void markChanges(const FaceInfo& f, int i, int j, const QuadProfile& q) {
    if (q.mixedStatus) {
      mark(f, i, j, {0.0f, 1.0f});
      return;
    }
    for (int m = 0; m < q.count; ++m) {
      const LayerSpan& s = q.layers[size_t(m)];
      const float lo = std::max(s.lo, 0.0f), hi = s.partial ? 1.0f : std::min(s.hi, 1.0f);
      if (lo <= 1.0f && lo <= hi) mark(f, i, j, {lo, hi});
    }
  }

  static bool uncertain(const QuadProfile& q, float delta) {
    if (q.mixedStatus) return true;
    for (int m = 0; m < q.count; ++m) {
      const LayerSpan& s = q.layers[size_t(m)];
      if (delta >= s.lo && (s.partial || delta <= s.hi)) return true;
    }
    return false;
  }

  // The inside test at delta on the quad's lines, where it is not uncertain.
  static bool state(const QuadProfile& q, float delta) {
    bool inside = q.status;
    for (int m = 0; m < q.count && q.layers[size_t(m)].lo <= delta; ++m) inside = !inside;
    return inside;
  }

  // The face's lines at the quad grid's corners: P' and E - P' (E the line's end).
  void setFace(const FaceInfo& f) {
    if (cornerFace_ == f.face) return;
    cornerFace_ = f.face;
    start_.resize(size_t(t_) * size_t(t_));
    toEnd_.resize(start_.size());
    for (int j = 0; j < t_; ++j)
      for (int i = 0; i < t_; ++i) {
        const glm::vec3 s = glsl::facePointFromUV(f.face, {grid_[size_t(i)], grid_[size_t(j)]});
        start_[size_t(j) * size_t(t_) + size_t(i)] = s;
        toEnd_[size_t(j) * size_t(t_) + size_t(i)] = glsl::projectionLineEnd(proj_, s) - s;
      }
  }

  // Marks the sub-cells the points P' + delta (E - P') of quad (i, j), delta in s, may touch.
  void mark(const FaceInfo& f, int i, int j, Span s) {
    setFace(f);
    glm::vec3 lo(2.0f), hi(-2.0f);
    for (int dj = 0; dj < 2; ++dj)
      for (int di = 0; di < 2; ++di) {
        const size_t k = size_t(j + dj) * size_t(t_) + size_t(i + di);
        for (float delta : {s.lo, s.hi}) {
          const glm::vec3 p = start_[k] + delta * toEnd_[k];
          lo = glm::min(lo, p);
          hi = glm::max(hi, p);
        }
      }
    const glm::ivec3 a = glm::clamp(glm::ivec3(glm::floor((lo - kSkipDilation) * float(b_))),
                                    glm::ivec3(0), glm::ivec3(b_ - 1));
    const glm::ivec3 c = glm::clamp(glm::ivec3(glm::floor((hi + kSkipDilation) * float(b_))),
                                    glm::ivec3(0), glm::ivec3(b_ - 1));
    for (int z = a.z; z <= c.z; ++z)
      for (int y = a.y; y <= c.y; ++y)
        for (int x = a.x; x <= c.x; ++x) occupied_[index(x, y, z)] = 1;
  }

  // The quad of face f along its border towards face `toward` (another axis), at position p along
  // the common edge.
  glm::ivec2 edgeQuad(const FaceInfo& f, const FaceInfo& toward, int p) const {
    const int a = f.face / 2, b = toward.face / 2;
    const int border = toward.face % 2 == 1 ? t_ - 2 : 0;
    return (a + 1) % 3 == b ? glm::ivec2(border, p) : glm::ivec2(p, border);
  }

  void markEdge(const FaceInfo& f, const FaceInfo& f2) {
    for (int p = 0; p + 1 < t_; ++p) {
      const glm::ivec2 qa = edgeQuad(f, f2, p), qb = edgeQuad(f2, f, p);
      const QuadProfile pa = profile(f, qa.x, qa.y), pb = profile(f2, qb.x, qb.y);
      std::vector<float> cuts = {0.0f, 1.0f};
      for (const QuadProfile* q : {&pa, &pb})
        for (int m = 0; m < q->count; ++m) {
          cuts.push_back(std::clamp(q->layers[size_t(m)].lo, 0.0f, 1.0f));
          cuts.push_back(std::clamp(q->layers[size_t(m)].hi, 0.0f, 1.0f));
        }
      std::sort(cuts.begin(), cuts.end());
      for (size_t k = 0; k + 1 < cuts.size(); ++k) {
        const float lo = cuts[k], hi = cuts[k + 1];
        const float mid = 0.5f * (lo + hi);
        if (!(lo < hi) || uncertain(pa, mid) || uncertain(pb, mid)) continue;
        if (state(pa, mid) != state(pb, mid)) {
          mark(f, qa.x, qa.y, {lo, hi});
          mark(f2, qb.x, qb.y, {lo, hi});
        }
      }
    }
  }

  // Occupied sub-cells to 0; the others to their constant state and the reach of the empty box
  // around them (the Chebyshev distance to the nearest occupied one, less one).
  size_t encode(uint32_t g, const GreyCellRecord& cell, uint8_t* out) {
    const std::vector<int> reach = reachToMarked(occupied_, b_, b_ - 1);
    size_t occupied = 0;
    for (uint8_t o : occupied_) occupied += o;
    const glm::ivec3 c(int(cell.cell % uint32_t(rep_.grid_n)),
                       int((cell.cell / uint32_t(rep_.grid_n)) % uint32_t(rep_.grid_n)),
                       int(cell.cell / (uint32_t(rep_.grid_n) * uint32_t(rep_.grid_n))));
    // One state per connected region of empty sub-cells: two face-adjacent empty sub-cells hold
    // no change between them (every change's box is dilated across a shared face), so the maps
    // are asked once per region, at its first sub-cell's center.
    std::vector<int8_t> state(occupied_.size(), -1);
    std::vector<glm::ivec3> stack;
    for (int z = 0; z < b_; ++z)
      for (int y = 0; y < b_; ++y)
        for (int x = 0; x < b_; ++x) {
          if (occupied_[index(x, y, z)] || state[index(x, y, z)] >= 0) continue;
          const glm::vec3 center = (glm::vec3(x, y, z) + 0.5f) / float(b_);
          const int8_t inside = env_.skipInsideAt(params_, int(g), c, center) ? 1 : 0;
          stack.assign(1, glm::ivec3(x, y, z));
          state[index(x, y, z)] = inside;
          while (!stack.empty()) {
            const glm::ivec3 p = stack.back();
            stack.pop_back();
            for (int axis = 0; axis < 3; ++axis)
              for (int dir : {-1, 1}) {
                glm::ivec3 q = p;
                q[axis] += dir;
                if (q[axis] < 0 || q[axis] >= b_) continue;
                const size_t i = index(q.x, q.y, q.z);
                if (occupied_[i] || state[i] >= 0) continue;
                state[i] = inside;
                stack.push_back(q);
              }
          }
        }
    for (size_t i = 0; i < occupied_.size(); ++i)
      out[i] = occupied_[i] ? 0 : uint8_t((reach[i] + 1) | (state[i] ? kSubcellInside : 0));
    return occupied;
  }

  const Representation& rep_;
  glsl::ReliefCpuEnv env_;
  const glsl::ReliefCpuEnv::ReliefParams& params_;
  int b_, t_;
  std::vector<float> grid_;
  glsl::CellProjection proj_{};
  bool readStatus_ = false;
  std::vector<FaceInfo> faces_;
  std::vector<uint8_t> occupied_;
  int cornerFace_ = -1;  // the face start_ and toEnd_ hold (-1: none yet in this cell)
  std::vector<glm::vec3> start_, toEnd_;
};

// Per grid cell: G index, or the W or B code with its reach (capped at kMaxCellReach).
std::vector<int32_t> cellEntries(const Representation& rep) {
  const std::vector<int32_t> kinds = buildCellEntryTable(rep);  // G index, -1 W, -2 B
  const int n = rep.grid_n;
  const size_t total = kinds.size();
  std::vector<int32_t> out(total);
  std::vector<uint8_t> other(total);
  for (int32_t kind : {-1, -2}) {
    for (size_t c = 0; c < total; ++c) other[c] = kinds[c] != kind;
    const std::vector<int> reach = reachToMarked(other, n, kMaxCellReach);
    for (size_t c = 0; c < total; ++c)
      if (kinds[c] == kind) out[c] = skipEntryCode(kind == -2, reach[c]);
  }
  for (size_t c = 0; c < total; ++c)
    if (kinds[c] >= 0) out[c] = kinds[c];
  return out;
}

}  // namespace

std::vector<int32_t> buildCellEntryTable(const Representation& rep) {
  const size_t n = size_t(rep.grid_n);
  std::vector<int32_t> entries(n * n * n, -1);
  for (uint32_t b : rep.black_cells) entries[b] = -2;
  for (size_t g = 0; g < rep.cells.size(); ++g) entries[rep.cells[g].cell] = int32_t(g);
  return entries;
}

SkipGrid buildSkipGrid(const Representation& rep, int subcells) {
  if (subcells < 1 || subcells > kMaxSubcells)
    throw Error(ExitCode::Usage, "Sub-cells per G cell side must be in 1.." +
                                     std::to_string(kMaxSubcells) + ", not " +
                                     std::to_string(subcells) + ".");
  if (rep.texture_size < 2)
    throw Error(ExitCode::BadInput, "A representation with " + std::to_string(rep.texture_size) +
                                        "x" + std::to_string(rep.texture_size) +
                                        " maps cannot be searched: the bilinear lookup needs 2x2.");
  const auto t0 = std::chrono::steady_clock::now();
  SkipGrid grid;
  grid.subcells = subcells;
  grid.entries = cellEntries(rep);
  const size_t perCell = size_t(subcells) * size_t(subcells) * size_t(subcells);
  grid.codes.resize(rep.cells.size() * perCell);

  glsl::ReliefCpuEnv env = reliefCpuEnv(rep, nullptr, nullptr);
  const glsl::ReliefCpuEnv::ReliefParams params =
      reliefParams(rep, ReliefSearchOptions{}, subcells);
  std::vector<size_t> occupied(rep.cells.size());
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, uint32_t(rep.cells.size()), 4),
                    [&](const tbb::blocked_range<uint32_t>& range) {
                      CellBuilder builder(rep, env, params, subcells);
                      for (uint32_t g = range.begin(); g != range.end(); ++g)
                        occupied[g] = builder.build(g, grid.codes.data() + g * perCell);
                    });
  for (size_t o : occupied) grid.occupied += o;
  grid.seconds = secondsSince(t0);
  return grid;
}

}  // namespace cr
