#pragma once
/// @file
/// MATLAB .mat (level 5) export of an identified FRF through libmatio (off the cycle).
///
/// Variables (column-major, MATLAB indexing G(i, j, k) = sensor i, input j, frequency k):
///   frequency_hz  n×1 double
///   G             4×4×n complex   plant (m/A), indirect estimate
///   S_i           4×4×n complex   U/D (see docs/ident.md for what it means in this loop)
///   coherence     4×4×n double    γ²
///   G_model       4×4×n complex   model overlay (only if given, same frequencies)
/// Load in MATLAB/Octave: `d = load('frf.mat'); semilogx(d.frequency_hz, 20*log10(abs(squeeze(d.G(1,1,:)))))`;
/// in Python: `scipy.io.loadmat('frf.mat')['G'][0, 0, :]`.

#include <string>
#include <vector>

#include "rt/ident/frf.hpp"

namespace rt::ident {

/// Writes `path`; throws std::runtime_error naming the path (and the variable) on failure, and
/// std::invalid_argument("model") if the overlay's size does not match.
void write_frf_mat(const std::string& path, const std::vector<FrfPoint>& frf, const std::vector<Matrix4cd>& model = {});

}  // namespace rt::ident
