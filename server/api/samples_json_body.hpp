#pragma once
/// @file
/// The body of GET /api/runs/{id}/samples written piece by piece from the range the store read: the
/// same JSON a json::dump of the whole answer would give (numbers in their shortest round-trip
/// form), without building it. A 100 000-point answer over 26 channels is ≈ 30 MB of text and, as
/// a nlohmann::json tree, several times that; here the memory is the series itself (float32, ≈ 10 MB
/// at most) plus one piece.

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "db/records.hpp"
#include "server/http/api_types.hpp"

namespace server::api {

class SamplesJsonBody final : public http::BodySource {
 public:
  /// `head`: the answer's scalar members (an object); the arrays follow from `series`: t_s (s since
  /// `started_ns`), then bucket_count, bucket_s, max, min when decimated, else values.
  SamplesJsonBody(nlohmann::json head, db::SampleSeries series, std::int64_t started_ns);
  bool next(std::string& out) override;

  static constexpr std::size_t kPieceBytes = 256 << 10;

 private:
  /// Appends array `segment_`'s elements from the current position until `out` reaches a piece.
  bool fill(std::string& out);

  std::string head_;  ///< "{...," with the scalar members
  db::SampleSeries series_;
  std::int64_t started_ns_;
  int segment_ = -1;         ///< -1: head not written yet
  std::size_t row_ = 0;      ///< channel, for the per-channel arrays
  std::size_t element_ = 0;  ///< position in the current array
  bool opened_ = false;      ///< the current array's key and "[" are written
  bool row_opened_ = false;  ///< the current channel's "[" is written
  bool done_ = false;
};

}  // namespace server::api
