#include "server/app/json_matrix.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>

#include "server/app/errors.hpp"

namespace server::app {

using nlohmann::json;

json matrix_to_json(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    json row = json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(std::move(row));
  }
  return rows;
}

json complex_to_json(std::complex<double> z) { return {{"re", z.real()}, {"im", z.imag()}}; }

json complex_vector_to_json(const Eigen::VectorXcd& v) {
  json out = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(complex_to_json(v(i)));
  return out;
}

Eigen::MatrixXd matrix_from_json(const json& j, const std::string& field, int rows, int cols) {
  if (!j.is_array() || j.empty() || !j[0].is_array())
    throw FieldError(field, "", "must be a non-empty array of rows", FieldError::Kind::malformed);
  const auto n_rows = static_cast<Eigen::Index>(j.size());
  const auto n_cols = static_cast<Eigen::Index>(j[0].size());
  if ((rows >= 0 && n_rows != rows) || (cols >= 0 && n_cols != cols))
    throw FieldError(field, "", "must be " + std::to_string(rows) + "×" + std::to_string(cols) + " (got " +
                                        std::to_string(n_rows) + "×" + std::to_string(n_cols) + ")");
  Eigen::MatrixXd m(n_rows, n_cols);
  for (Eigen::Index r = 0; r < n_rows; ++r) {
    const auto& row = j[static_cast<std::size_t>(r)];
    if (!row.is_array() || static_cast<Eigen::Index>(row.size()) != n_cols)
      throw FieldError(field, "", "row " + std::to_string(r) + " has a different length", FieldError::Kind::malformed);
    for (Eigen::Index c = 0; c < n_cols; ++c) {
      const auto& v = row[static_cast<std::size_t>(c)];
      if (!v.is_number() || !std::isfinite(v.get<double>()))
        throw FieldError(field, "", "entry (" + std::to_string(r) + "," + std::to_string(c) + ") must be a finite number",
                         FieldError::Kind::malformed);
      m(r, c) = v.get<double>();
    }
  }
  return m;
}

std::vector<std::complex<double>> complex_list_from_json(const json& j, const std::string& field) {
  if (!j.is_array())
    throw FieldError(field, "", "must be an array of numbers or {\"re\",\"im\"}", FieldError::Kind::malformed);
  std::vector<std::complex<double>> out;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const auto& v = j[i];
    if (v.is_number()) {
      out.emplace_back(v.get<double>(), 0.0);
    } else if (v.is_object() && v.contains("re") && v["re"].is_number() &&
               (!v.contains("im") || v["im"].is_number())) {
      out.emplace_back(v["re"].get<double>(), v.value("im", 0.0));
    } else {
      throw FieldError(field, "", "entry " + std::to_string(i) + " must be a number or {\"re\": x, \"im\": y}",
                       FieldError::Kind::malformed);
    }
    if (!std::isfinite(out.back().real()) || !std::isfinite(out.back().imag()))
      throw FieldError(field, "", "entry " + std::to_string(i) + " must be finite");
  }
  return out;
}

Eigen::VectorXcd eigenvalues(const Eigen::MatrixXd& m) {
  Eigen::EigenSolver<Eigen::MatrixXd> solver(m, false);
  return solver.eigenvalues();
}

double spectral_radius(const Eigen::MatrixXd& m) { return eigenvalues(m).cwiseAbs().maxCoeff(); }

}  // namespace server::app
