// GET /api/runs/{id}/samples written piece by piece (server/api/samples_json_body.*): the
// concatenated pieces parse as the JSON the answer documents, every number equal to the series'
// value (float32 widened to double, read back exactly), raw and min/max-decimated, across piece
// boundaries, and no piece much larger than the piece size.
#include <cmath>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "server/api/samples_json_body.hpp"

namespace {

using server::api::SamplesJsonBody;

db::SampleSeries series(bool decimated, std::size_t channels, std::size_t points) {
  db::SampleSeries s;
  s.decimated = decimated;
  s.sample_rate_hz = 20000.0;
  s.bucket_ns = decimated ? 123'456 : 0;
  for (std::size_t c = 0; c < channels; ++c) s.channels.push_back({"ch" + std::to_string(c), "m"});
  for (std::size_t k = 0; k < points; ++k) {
    s.t_ns.push_back(1'000'000'000 + static_cast<std::int64_t>(k) * 50'000);
    if (decimated) s.bucket_count.push_back(static_cast<std::int64_t>(k % 7 + 1));
  }
  auto values = [&](double scale) {
    std::vector<std::vector<float>> v(channels);
    for (std::size_t c = 0; c < channels; ++c)
      for (std::size_t k = 0; k < points; ++k)
        v[c].push_back(static_cast<float>(scale * std::sin(0.001 * static_cast<double>(k) + static_cast<double>(c)) * 1e-4));
    return v;
  };
  if (decimated) {
    s.min = values(-1.0);
    s.max = values(1.0);
  } else {
    s.values = values(1.0);
  }
  return s;
}

nlohmann::json body_of(SamplesJsonBody& body, std::size_t& pieces) {
  std::string all, piece;
  pieces = 0;
  while (body.next(piece)) {
    EXPECT_LE(piece.size(), SamplesJsonBody::kPieceBytes + 64);
    all += piece;
    ++pieces;
  }
  return nlohmann::json::parse(all);
}

void expect_rows_equal(const nlohmann::json& rows, const std::vector<std::vector<float>>& want) {
  ASSERT_EQ(rows.size(), want.size());
  for (std::size_t c = 0; c < want.size(); ++c) {
    ASSERT_EQ(rows[c].size(), want[c].size());
    for (std::size_t k = 0; k < want[c].size(); ++k) ASSERT_EQ(rows[c][k].get<double>(), static_cast<double>(want[c][k]));
  }
}

TEST(SamplesJsonBody, RawRangeParsesToTheSeriesAcrossPieces) {
  const auto s = series(false, 3, 60'000);
  SamplesJsonBody body({{"run_id", 4}, {"decimated", false}}, s, 1'000'000'000);
  std::size_t pieces = 0;
  const auto j = body_of(body, pieces);
  EXPECT_GT(pieces, 3u);
  EXPECT_EQ(j["run_id"], 4);
  ASSERT_EQ(j["t_s"].size(), s.t_ns.size());
  for (std::size_t k = 0; k < s.t_ns.size(); ++k)
    ASSERT_EQ(j["t_s"][k].get<double>(), static_cast<double>(s.t_ns[k] - 1'000'000'000) * 1e-9);
  expect_rows_equal(j["values"], s.values);
  EXPECT_FALSE(j.contains("min"));
}

TEST(SamplesJsonBody, DecimatedRangeCarriesBucketsMinAndMax) {
  const auto s = series(true, 2, 40'000);
  SamplesJsonBody body({{"run_id", 1}, {"decimated", true}}, s, 1'000'000'000);
  std::size_t pieces = 0;
  const auto j = body_of(body, pieces);
  EXPECT_DOUBLE_EQ(j["bucket_s"].get<double>(), 123'456e-9);
  ASSERT_EQ(j["bucket_count"].size(), s.bucket_count.size());
  for (std::size_t k = 0; k < s.bucket_count.size(); ++k) ASSERT_EQ(j["bucket_count"][k], s.bucket_count[k]);
  expect_rows_equal(j["min"], s.min);
  expect_rows_equal(j["max"], s.max);
  EXPECT_FALSE(j.contains("values"));
}

TEST(SamplesJsonBody, AnEmptyRangeIsValidJson) {
  SamplesJsonBody body({{"run_id", 1}}, series(false, 2, 0), 0);
  std::size_t pieces = 0;
  const auto j = body_of(body, pieces);
  EXPECT_TRUE(j["t_s"].empty());
  ASSERT_EQ(j["values"].size(), 2u);
  EXPECT_TRUE(j["values"][0].empty());
}

}  // namespace
