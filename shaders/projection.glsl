// SPDX-License-Identifier: MIT
// The cell projections of "Relief Mapping on Cubic Cell Complexes" (Apaza and Andujar 2010,
// section 3.2), written once for the CPU (C++ through GLM: src/cuberelief/cells/projection.h) and the GPU (GLSL
// 4.50: prepend `#version 450` and embed this text). Keep to the subset listed in glsl_compat.h.
//
// CONVENTIONS (the one place they are written down; everything else refers here)
// - Cell-local coordinates: a point of cell (i,j,k) is q in [0,1]^3 with
//   world = gridLo + cellSize * (vec3(i,j,k) + q). All lengths below are cell-local (1 = one cell
//   edge); world distance = local distance * cellSize.
// - Faces: 0:-x 1:+x 2:-y 3:+y 4:-z 5:+z, i.e. face = 2 * axis + side, side 1 the + face; the face
//   lies in the plane q[axis] == side.
// - (u,v) on a face of axis a: u = q[(a+1)%3], v = q[(a+2)%3]. So x faces: (u,v) = (y,z); y faces:
//   (z,x); z faces: (x,y). Both faces of an axis share the same (u,v), in [0,1]^2.
// - Texels: a T x T map; texel (i,j) covers u in [i/T,(i+1)/T], v in [j/T,(j+1)/T]; its center is
//   ((i+0.5)/T, (j+0.5)/T) (texelCenterUV); stored row-major, index j*T + i.
// - Distance d of a point P: |P - P'| along the projection line, P' the point where the line
//   leaves the cell through a domain face. A texel's projection line runs from its face point P'
//   into the cell and ends at the CoP, at the axis, at the plane, or (parallel) at the opposite
//   face; its length L is what a quantized distance is normalized to (unorm16 of d / L). Every
//   point of the segment (P', P' + L * dir) projects back onto P' (projection_test checks this);
//   the end point itself is where the direction is undefined (CoP, axis) or a tie (plane).
//
// A G cell's projection is data (CellProjection), not a case number, so fitted parameters (a CoP
// at the geometry's centroid, cases.h) need no code here, and the shader branches on four kinds,
// not on the ten base cases.

#ifndef CR_CPU_GPU
#define CR_CPU_GPU
#endif

const int kProjectionPerspective = 0;  // from the point `origin` (cases 0, 1, 2a, 3b, 6)
const int kProjectionAxial = 1;        // away from the line origin + s * axis (cases 2b, 3a, 4b)
const int kProjectionPlanar = 2;       // along +-axis, away from the plane through origin (case 4a)
const int kProjectionParallel = 3;     // along axis; origin lies on the opposite face (case 5)

// Below this (cell-local) length the projection direction is undefined: the point is at the CoP
// or on the axis. Any direction perpendicular to the axis then works (the line from P in that
// direction still projects back to P), so we take a domain face's normal. 1e-20 keeps the exit
// parameter t = (1 - q) / dir under 1e20, far from float overflow (and from 0 * inf on GPUs).
const float kDegenerateDirection = 1e-20f;
const float kNoExit = 3.0e38f;

struct CellProjection {
  int kind;         // kProjection*
  uint domainMask;  // bit f set: face f is a domain face (holds a map)
  vec3 origin;      // CoP (perspective), a point on the axis, or on the plane (planar, parallel)
  vec3 axis;        // unit: axis direction (axial), plane normal (planar), DoP (parallel, pointing
                    // to the external face); unused for perspective
};

// Where a point of the cell projects to.
struct CellPoint {
  int face;          // the domain face
  vec2 uv;           // on that face, in [0,1]^2
  vec3 facePoint;    // P', cell-local
  float dist;        // |P - P'|, cell-local
  float lineLength;  // length L of the projection line through P' (dist <= L)
};

// The projection line of a face point: start + s * dir for s in [0, length].
struct ProjectionLine {
  vec3 start;    // P' on the face
  vec3 dir;      // unit, into the cell
  float length;  // L
};

CR_CPU_GPU vec3 faceOutwardNormal(int face) {
  vec3 n = vec3(0.0f);
  n[face / 2] = (face % 2) == 1 ? 1.0f : -1.0f;
  return n;
}

CR_CPU_GPU vec3 facePointFromUV(int face, vec2 uv) {
  int a = face / 2;
  vec3 q = vec3(0.0f);
  q[a] = float(face % 2);
  q[(a + 1) % 3] = uv.x;
  q[(a + 2) % 3] = uv.y;
  return q;
}

CR_CPU_GPU vec2 uvOnFace(int face, vec3 q) {
  int a = face / 2;
  return vec2(q[(a + 1) % 3], q[(a + 2) % 3]);
}

CR_CPU_GPU vec2 texelCenterUV(ivec2 texel, int mapSize) {
  return (vec2(texel) + vec2(0.5f)) / float(mapSize);
}

CR_CPU_GPU bool isDomainFace(CellProjection c, int face) {
  return ((c.domainMask >> uint(face)) & 1u) != 0u;
}

CR_CPU_GPU vec3 worldToCellLocal(vec3 gridLo, float cellSize, ivec3 cell, vec3 p) {
  return (p - gridLo) / cellSize - vec3(cell);
}

CR_CPU_GPU vec3 cellLocalToWorld(vec3 gridLo, float cellSize, ivec3 cell, vec3 q) {
  return gridLo + cellSize * (vec3(cell) + q);
}

// The cell whose half-open box [i, i+1) holds p, clamped to the grid (points on the grid's far
// boundary belong to the last cell).
CR_CPU_GPU ivec3 cellContaining(vec3 gridLo, float cellSize, int gridSize, vec3 p) {
  return clamp(ivec3(floor((p - gridLo) / cellSize)), ivec3(0), ivec3(gridSize - 1));
}

// Direction of the projection line at q, away from the CoP / axis / plane (not normalized).
CR_CPU_GPU vec3 projectionDirection(CellProjection c, vec3 q) {
  vec3 dir = c.axis;  // parallel
  if (c.kind == kProjectionPerspective) {
    dir = q - c.origin;
  } else if (c.kind == kProjectionAxial) {
    vec3 r = q - c.origin;
    dir = r - dot(r, c.axis) * c.axis;
  } else if (c.kind == kProjectionPlanar) {
    // Points on the plane go to the + side, so the two halves' lines do not overlap.
    dir = dot(q - c.origin, c.axis) >= 0.0f ? c.axis : -c.axis;
  }
  vec3 m = abs(dir);
  if (max(max(m.x, m.y), m.z) < kDegenerateDirection) {
    // At the CoP or on the axis. Every domain face of an axial cell is parallel to its axis, and
    // any direction will do at a CoP, so a domain face's outward normal is a valid direction.
    dir = faceOutwardNormal(findLSB(c.domainMask));
  }
  return dir;
}

// The end of the projection line through a face point: the point the line comes from.
CR_CPU_GPU vec3 projectionLineEnd(CellProjection c, vec3 facePoint) {
  if (c.kind == kProjectionPerspective) {
    return c.origin;
  }
  if (c.kind == kProjectionAxial) {
    return c.origin + dot(facePoint - c.origin, c.axis) * c.axis;
  }
  // Planar and parallel: the foot on the plane through origin (for parallel, the opposite face).
  return facePoint - dot(facePoint - c.origin, c.axis) * c.axis;
}

CR_CPU_GPU ProjectionLine projectionLine(CellProjection c, int face, vec2 uv) {
  ProjectionLine line;
  line.start = facePointFromUV(face, uv);
  vec3 toEnd = projectionLineEnd(c, line.start) - line.start;
  line.length = length(toEnd);
  // A zero-length line (CoP on the face) still gets a valid direction: straight into the cell.
  line.dir = line.length > 0.0f ? toEnd / line.length : -faceOutwardNormal(face);
  return line;
}

// Projects a cell-local point (clamped into the cell: callers' world-to-local rounding may leave it
// a few ulps outside, and the parameters' guarantee holds for the closed cell) onto a domain face.
CR_CPU_GPU CellPoint projectInCell(CellProjection c, vec3 localP) {
  vec3 q = clamp(localP, vec3(0.0f), vec3(1.0f));
  vec3 dir = projectionDirection(c, q);
  // Exit of the ray q + t * dir from the unit cube. With each case's parameters dir never points
  // towards a non-domain face (its component there is <= 0 exactly), so the exit is a domain face.
  // Ties (exit through an edge) go to the lower axis; both faces are then domain faces.
  float tExit = kNoExit;
  int face = findLSB(c.domainMask);
  for (int a = 0; a < 3; ++a) {
    float t = kNoExit;
    int side = 0;
    if (dir[a] > 0.0f) {
      t = (1.0f - q[a]) / dir[a];
      side = 1;
    } else if (dir[a] < 0.0f) {
      t = -q[a] / dir[a];
    }
    if (t < tExit) {
      tExit = t;
      face = 2 * a + side;
    }
  }
  CellPoint r;
  r.face = face;
  vec3 p = clamp(q + tExit * dir, vec3(0.0f), vec3(1.0f));
  p[face / 2] = float(face % 2);
  r.facePoint = p;
  r.uv = uvOnFace(face, p);
  r.dist = length(p - q);
  r.lineLength = length(projectionLineEnd(c, p) - p);
  return r;
}

// Where the projection line through a cell-local point q meets the plane of face `face` (the plane
// q[face / 2] == face % 2), as homogeneous (u * w, v * w, w), (u,v) as uvOnFace gives them: for a
// point of the cell that projects onto this face, (u,v) is projectInCell's. This is what a
// rasterizer draws with (the GPU sampler, gpu/cuberelief/gpu/gpu_sampler.h): for the perspective kind the map is
// projective (w is affine in q, zero on the plane through the CoP parallel to the face, 1 on the
// face's plane), for planar and parallel affine (w = 1), so a triangle's image is the triangle of
// its vertices' images, clipped where w <= 0 (behind the CoP). For the axial kind the axis
// coordinate is q's own (the line runs across the axis) but its homogeneous form is that times w,
// quadratic in q: straight edges map to curves (the paper's Figure 3), so a triangle must be cut
// before its pieces' vertices are mapped (sampler_axial.geom cuts it along the texel rows).
CR_CPU_GPU vec3 facePlaneImage(CellProjection c, int face, vec3 q) {
  if (c.kind == kProjectionPlanar || c.kind == kProjectionParallel) {
    return vec3(uvOnFace(face, q), 1.0f);
  }
  int a = face / 2;
  float w = (q[a] - c.origin[a]) / (float(face % 2) - c.origin[a]);
  vec3 r = q - c.origin;
  // Perspective: the point C + r / w on the plane, times w. Axial: the same from q's foot on the
  // axis, C + along (every axial cell's axis is parallel to its domain faces, so along[a] == 0).
  vec3 p = c.origin * w + r;
  if (c.kind == kProjectionAxial) {
    vec3 along = dot(r, c.axis) * c.axis;
    p = (c.origin + along) * w + (r - along);
  }
  return vec3(uvOnFace(face, p), w);
}

// The point at distance dist from the face point (face, uv) along its projection line.
CR_CPU_GPU vec3 unprojectInCell(CellProjection c, int face, vec2 uv, float dist) {
  ProjectionLine line = projectionLine(c, face, uv);
  return line.start + dist * line.dir;
}
