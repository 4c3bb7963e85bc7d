#pragma once
/// @file
/// MATLAB .mat (level 5) exports through libmatio (off the cycle): an identified FRF, and the
/// samples of a run. The project's one libmatio wrapper.
///
/// FRF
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

/// Samples of a run, column per channel. Variables: `t_s` n×1 double (s since the run start),
/// `sample_rate_hz` 1×1 double, and one n×1 single per channel, named as the channel (stored as
/// float32, so the values are bit for bit what the store holds). Load with `d = load('run.mat');
/// plot(d.t_s, d.x_d_m)` or `scipy.io.loadmat('run.mat')['x_d_m'][:, 0]`.
struct SampleColumns {
  double sample_rate_hz = 0.0;
  std::vector<double> t_s;
  std::vector<std::string> names;            ///< MATLAB identifiers: letter first, then [A-Za-z0-9_], ≤ 63
  std::vector<std::vector<float>> values;    ///< [channel][sample], each the size of t_s
};
/// Throws std::invalid_argument naming a bad channel name or size, std::runtime_error naming the
/// path on a write failure.
void write_samples_mat(const std::string& path, const SampleColumns& samples);

}  // namespace rt::ident
