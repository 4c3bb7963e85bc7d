#pragma once
// Reads the Octave reference cases (tests/support/data/octave-design-cases.json).
#include <Eigen/Core>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace test_support {

inline nlohmann::json reference_case(const std::string& name) {
  std::ifstream stream(BC_REFERENCE_CASES);
  if (!stream) throw std::runtime_error(std::string("cannot open ") + BC_REFERENCE_CASES);
  const nlohmann::json document = nlohmann::json::parse(stream);
  for (const auto& entry : document.at("cases")) {
    if (entry.at("name") == name) return entry;
  }
  throw std::runtime_error("no reference case " + name);
}

/// Row-major array of rows → matrix.
inline Eigen::MatrixXd matrix(const nlohmann::json& rows) {
  const auto r = static_cast<Eigen::Index>(rows.size());
  const auto c = static_cast<Eigen::Index>(rows.at(0).size());
  Eigen::MatrixXd m(r, c);
  for (Eigen::Index i = 0; i < r; ++i)
    for (Eigen::Index j = 0; j < c; ++j) m(i, j) = rows.at(i).at(j).get<double>();
  return m;
}

inline Eigen::VectorXd vector(const nlohmann::json& values) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i) v(i) = values.at(i).get<double>();
  return v;
}

}  // namespace test_support
