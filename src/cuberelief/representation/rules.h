// SPDX-License-Identifier: MIT
// The invariants of the representation (representation.h), checked in one place: by the .ccr
// reader on every file it loads, by the writer before it writes, and by every backend before it
// uploads or searches a Representation it was handed.
#pragma once
#include <string>

#include <cuberelief/representation/representation.h>

namespace cr {

// The first way `rep` breaks the invariants of representation.h, as a phrase ("G cell #3: cell
// index 600 >= N^3 = 512"), or "" when it is consistent: grid and texture within limits, a finite
// grid, a known surface rule; map sizes match layer_count * T^2 (plus the extra crossing layers),
// each face's crossing layers in range and its extra layers packed in face order; G and B cells
// each ascend, lie in the grid and never coincide; each G cell's base case agrees with its
// external faces, its projection kind, mask and parameters are valid and finite, and the cells'
// layers partition 0..layer_count-1; hidden crossings never exceed crossings (per cell and in
// total); the grid trials' records are consistent.
std::string findRepresentationProblem(const Representation& rep);

// Throws cr::Error(ExitCode::Failure) naming `who` and the problem when `rep` is inconsistent: for
// code that is handed a Representation (a caller's bug, since the reader and the construction
// only make consistent ones), not for files (the reader names the file: ccr_format.h).
void checkRepresentation(const Representation& rep, const std::string& who);

}  // namespace cr
