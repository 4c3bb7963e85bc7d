// Frequency-response points of identification runs.
#include "db/store_impl.hpp"
#include "db/validate.hpp"

#include <cmath>
#include <set>

namespace db {
namespace {

// A real matrix: a non-empty array of equally long, non-empty arrays of finite numbers.
std::pair<std::size_t, std::size_t> matrix_shape(const std::string& field, const nlohmann::json& m,
                                                 bool unit_interval) {
  if (!m.is_array() || m.empty() || !m[0].is_array() || m[0].empty()) {
    throw InvalidArgument(field + " must be a non-empty array of non-empty number arrays");
  }
  const std::size_t cols = m[0].size();
  for (std::size_t i = 0; i < m.size(); ++i) {
    if (!m[i].is_array() || m[i].size() != cols) {
      throw InvalidArgument(field + "[" + std::to_string(i) + "] must have " +
                            std::to_string(cols) + " entries");
    }
    for (std::size_t j = 0; j < cols; ++j) {
      const auto& v = m[i][j];
      const std::string at = field + "[" + std::to_string(i) + "][" + std::to_string(j) + "]";
      if (!v.is_number() || !std::isfinite(v.get<double>())) {
        throw InvalidArgument(at + " must be a finite number, got " + v.dump());
      }
      if (unit_interval && (v.get<double>() < 0.0 || v.get<double>() > 1.0)) {
        throw InvalidArgument(at + " = " + v.dump() + " is outside [0, 1]");
      }
    }
  }
  return {m.size(), cols};
}

}  // namespace

void Store::add_frf_points(std::int64_t run_id, const std::vector<FrfPoint>& points) {
  if (points.empty()) throw InvalidArgument("points must not be empty");
  std::set<double> seen;
  std::vector<std::array<std::string, 3>> texts;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const std::string f = "points[" + std::to_string(i) + "]";
    const auto& p = points[i];
    if (!std::isfinite(p.frequency_hz) || p.frequency_hz <= 0.0) {
      throw InvalidArgument(f + ".frequency_hz " + std::to_string(p.frequency_hz) +
                            " must be finite and > 0");
    }
    if (!seen.insert(p.frequency_hz).second) {
      throw InvalidArgument(f + ".frequency_hz " + std::to_string(p.frequency_hz) +
                            " is a duplicate");
    }
    if (!p.response.is_object() || !p.response.contains("re") || !p.response.contains("im")) {
      throw InvalidArgument(f + ".response must be an object {\"re\": [[..]], \"im\": [[..]]}");
    }
    const auto re = matrix_shape(f + ".response.re", p.response["re"], false);
    const auto im = matrix_shape(f + ".response.im", p.response["im"], false);
    if (re != im) throw InvalidArgument(f + ".response.re and .im differ in shape");
    if (matrix_shape(f + ".coherence", p.coherence, true) != re) {
      throw InvalidArgument(f + ".coherence must have the shape of response");
    }
    texts.push_back({json_text(p.response), json_text(p.coherence), json_text(p.snr_db)});
  }
  impl_->writer->call([&](sql::Connection& c) {
    const RunRecord run = detail::load_run(c, run_id);
    if (run.kind != "identification") {
      throw Conflict("run " + std::to_string(run_id) + " is a " + run.kind +
                     " run; FRF points belong to identification runs");
    }
    auto st = c.prepare(
        "INSERT INTO frf_points(run_id, frequency_hz, response_json, coherence_json, "
        "snr_db_json) VALUES (?, ?, ?, ?, ?)");
    for (std::size_t i = 0; i < points.size(); ++i) {
      st->bind(1, run_id);
      st->bind(2, points[i].frequency_hz);
      st->bind(3, std::string_view(texts[i][0]));
      st->bind(4, std::string_view(texts[i][1]));
      st->bind(5, std::string_view(texts[i][2]));
      try {
        st->exec();
      } catch (const Conflict&) {
        throw Conflict("run " + std::to_string(run_id) + " already has an FRF point at " +
                       std::to_string(points[i].frequency_hz) + " Hz");
      }
      st->reset();
    }
  });
}

std::vector<FrfPoint> Store::list_frf_points(std::int64_t run_id) const {
  auto lease = impl_->reads->acquire();
  ReadSnapshot snapshot(*lease);
  if (!detail::row_exists(*lease, "runs", run_id)) {
    throw NotFound("run " + std::to_string(run_id) + " does not exist");
  }
  auto st = lease->prepare(
      "SELECT frequency_hz, response_json, coherence_json, snr_db_json FROM frf_points "
      "WHERE run_id = ? ORDER BY frequency_hz");
  st->bind(1, run_id);
  std::vector<FrfPoint> out;
  while (st->step()) {
    out.push_back({st->column_double(0), parse_json(st->column_text(1)),
                   parse_json(st->column_text(2)), parse_json(st->column_text(3))});
  }
  return out;
}

}  // namespace db
