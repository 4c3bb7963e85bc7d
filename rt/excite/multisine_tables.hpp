#pragma once
/// @file
/// Period tables of a multisine (off the cycle): x[n] = Σ_l a_l·cos(2π·k_l·n/N + φ_l), n = 0…N−1,
/// with phases chosen for a low crest factor max|x| / rms(x).
///
/// Phases: random starts (seeded, so a plan gives the same tables everywhere), each followed by the
/// clipping iteration of Van der Ouderaa, Schoukens and Renneboog (1988): clip the period at its
/// rms, take the phases of the clipped signal's lines, keep the amplitudes, repeat; the best period
/// found is kept. The default plan's 28 sparse log-spaced lines go from ≈ 3.5 (random phases) to
/// ≈ 2.6 (4 starts × 10 iterations; tests/unit/excite/test_multisine.cpp prints it: sparse lines
/// stay well above the ≈ 1.5 of dense flat spectra); the four inputs have independent
/// phases, so what a sensor or current channel sees is a sum of four such signals and the shaping
/// measures its peaks rather than predicting them. In the DFT convention of the lock-in,
/// X(k_l) = (2/N)·Σ x[n]·e^{−j2πk_l n/N} = a_l·e^{jφ_l}.

#include <complex>
#include <cstdint>
#include <span>
#include <vector>

namespace rt::excite {

/// Phases (rad) for `amplitudes` on `harmonics` (all below N/2) with a low crest factor.
std::vector<double> crest_factor_phases(const std::vector<std::uint32_t>& harmonics, const std::vector<double>& amplitudes,
                                        std::uint32_t period_samples, std::uint64_t seed, int iterations = 10,
                                        int starts = 4);

/// One period into `out` (size N).
void synthesise_period(const std::vector<std::uint32_t>& harmonics, const std::vector<double>& amplitudes,
                       const std::vector<double>& phases_rad, std::span<double> out);

/// max|x| / rms(x) of one period (0 for a zero period).
double crest_factor(std::span<const double> period);

/// (2/N)·Σ x[n]·e^{−j2πkn/N} for k = 0…N/2 of one period (the FFT, scaled as the lock-in).
std::vector<std::complex<double>> line_spectrum(std::span<const double> period);

}  // namespace rt::excite
