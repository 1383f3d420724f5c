// SPDX-License-Identifier: MIT
// The codes of the stored maps (paper section 3.4: 16-bit distances), written once for C++
// (src/cuberelief/representation/representation.h compiles this file) and for every shader that
// reads or writes the maps. A distance d on a texel line of length L (projection.glsl) is stored
// as round(d / L * kDistanceMaxCode); the top code says the line has no surface at that crossing
// rank.
const uint kDistanceEmpty = 65535u;
const uint kDistanceMaxCode = 65534u;
