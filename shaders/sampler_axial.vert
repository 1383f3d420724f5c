// SPDX-License-Identifier: MIT
// The GPU sampler's vertex stage for the axial cells: each point of the draw is one (domain face,
// triangle, run of rows), passed on to sampler_axial.geom, which projects the triangle (the
// paper's vertex shader likewise "leaves the input vertices untransformed").
// Composed as sampler_layout.glsl + this file.

layout(location = kSamplerPointLocation) in uvec4 aPoint;

flat out uvec4 vPoint;

void main() {
  vPoint = aPoint;
}
