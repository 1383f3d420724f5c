// SPDX-License-Identifier: MIT
// The skip search's constants (relief_skip.glsl), written once for C++
// (src/cuberelief/search/skip_grid.h compiles this file) and the shaders: the sub-cell codes of the
// skip tables and the refinement's tolerances and bounds.

// Sub-cell codes (skip_grid.h): 0 where the stored surface may pass; else bit 7 is the inside
// test's constant answer there and bits 0..6 hold 1 + the reach of the empty box around it.
const uint kSubcellInside = 128u;
const uint kSubcellReachMask = 127u;

// Refinement tolerance along the ray, in texels of the cell's maps: the search's hit is within this
// of the crossing it brackets. The linear search's final interval (8 bisections of a 1/16-cell step
// at T = 64), so that where no gap guides the refinement (a wall of the inside test, the two-sided
// rule's ghosts) the skip search bisects to the same points, and where one does, the hit is as
// precise; it is 1/28 of the reconstruction's own error here (the gate's primary p99 of 0.05% of
// the diagonal is 0.44 texels at N = 8, T = 64).
const float kReliefRefineTexels = 1.0f / 64.0f;
// How far past the secant's estimate a probe goes, in refinement tolerances: two probes on either
// side bracket a good estimate within 0.9 tolerances.
const float kReliefProbeOffset = 0.45f;
// Refinement steps at most: bisection alone takes 8 to bring a 1/16-cell step to 1/64 texel
// at T = 64; regula falsi needs 2 to 4.
const int kReliefMaxRefinements = 16;
// A sample this close to the crossing it brackets (in texels, by Newton's step on its gap) settles
// the bracket at Newton's point: the step's own error is of the order of its square over the gap's
// curvature (texels), and a change of the inside test away from the gap's zero (a wall, the
// status) is missed by at most this.
const float kReliefNewtonTexels = 4.0f * kReliefRefineTexels;
