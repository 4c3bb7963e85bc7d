#pragma once
/// @file
/// e^{A} for fixed-size matrices without heap allocation (usable inside the cycle when the
/// gyroscopic matrix must be refreshed): scaling and squaring with a truncated Taylor series.
/// A is scaled by 2^-s so that ‖A/2^s‖_∞ ≤ 0.5; 18 Taylor terms then leave a truncation error
/// below 0.5^19/19! ≈ 2e-23 relative, far under double rounding; the result is squared s times.

#include <Eigen/Core>
#include <cmath>

namespace rt::twin {

template <int N>
Eigen::Matrix<double, N, N> matrix_exponential(const Eigen::Matrix<double, N, N>& a) {
  using Mat = Eigen::Matrix<double, N, N>;
  const double norm = a.cwiseAbs().rowwise().sum().maxCoeff();
  int squarings = 0;
  if (norm > 0.5) squarings = static_cast<int>(std::ceil(std::log2(norm / 0.5)));
  const Mat scaled = a * std::ldexp(1.0, -squarings);
  Mat result = Mat::Identity();
  Mat term = Mat::Identity();
  for (int k = 1; k <= 18; ++k) {
    term = (term * scaled) / static_cast<double>(k);
    result += term;
  }
  for (int i = 0; i < squarings; ++i) result = (result * result).eval();
  return result;
}

}  // namespace rt::twin
