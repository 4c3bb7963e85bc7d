#pragma once
/// @file
/// Eigen ⇄ JSON for the API: matrices as arrays of rows, complex numbers as {"re", "im"}.

#include <complex>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace server::app {

nlohmann::json matrix_to_json(const Eigen::MatrixXd& m);
nlohmann::json complex_to_json(std::complex<double> z);
nlohmann::json complex_vector_to_json(const Eigen::VectorXcd& v);
/// Parses an array of rows; throws FieldError naming `field` (malformed: ragged, non-numeric; invalid: wrong size).
Eigen::MatrixXd matrix_from_json(const nlohmann::json& j, const std::string& field, int rows = -1, int cols = -1);
/// Parses an array of numbers or {"re","im"} objects; throws FieldError naming `field`.
std::vector<std::complex<double>> complex_list_from_json(const nlohmann::json& j, const std::string& field);
/// Eigenvalues of a square matrix.
Eigen::VectorXcd eigenvalues(const Eigen::MatrixXd& m);
double spectral_radius(const Eigen::MatrixXd& m);

}  // namespace server::app
