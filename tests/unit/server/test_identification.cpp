// Server side of step VI without a rig: the time-left estimator against known point durations,
// the request parser's field errors, and the evaluation/storage form against a plant known in
// closed form (records built so that Y_j = G·U_j exactly; the indirect estimate must return G).
#include <cmath>
#include <complex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "rt/excite/multisine_plan.hpp"
#include "rt/excite/stepped_sine.hpp"
#include "server/api/identification_request.hpp"
#include "server/app/identification_eta.hpp"
#include "server/app/identification_results.hpp"
#include "server/http/problem.hpp"

using nlohmann::json;
using server::app::IdentificationEta;
using cd = std::complex<double>;

namespace {

constexpr double kTs = 50e-6;

rt::excite::SteppedSineSchedule small_schedule() {
  rt::excite::SteppedSinePlan plan;
  plan.f_min_hz = 5.0;
  plan.f_max_hz = 700.0;
  plan.points = 6;
  return rt::excite::compile_plan(plan, kTs);
}

/// Nominal duration of point k (what the estimator assumes before it learns).
double nominal_point_s(const rt::excite::SteppedSineSchedule& s, int k) {
  const auto& p = s.points[k];
  double n = p.ramp_samples + p.settle_samples + static_cast<double>(s.blocks) * p.samples_per_block;
  if (k == s.point_count - 1) n += p.ramp_samples;
  return n * s.sample_time_s;
}

int expect_api_error(const json& body, int status, const std::string& field) {
  try {
    server::api::parse_identification_request(body, rt::model::MachineParameters{});
  } catch (const server::http::ApiError& e) {
    EXPECT_EQ(e.status(), status) << body.dump() << ": " << e.what();
    EXPECT_EQ(e.field(), field) << body.dump() << ": " << e.what();
    return e.status();
  }
  ADD_FAILURE() << body.dump() << " was accepted";
  return 0;
}

}  // namespace

TEST(IdentificationEta, PriorThenLearnsPerPointDurationsExactly) {
  const auto s = small_schedule();
  ASSERT_EQ(s.point_count, 6);
  IdentificationEta eta(s, 1.6, 5.0);
  double nominal = 0.0;
  for (int k = 0; k < s.point_count; ++k) nominal += 4 * nominal_point_s(s, k);
  EXPECT_NEAR(eta.nominal_total_s(), nominal, 1e-12);
  EXPECT_NEAR(eta.planned_rig_s(), 1.6 * nominal, 1e-9);  // the prior before anything is measured

  // True durations: the high-frequency points take far longer than nominal (coherence extensions),
  // the same on every input; the twin runs 20x faster than real time.
  auto true_s = [&](int k) { return nominal_point_s(s, k) * (k < 3 ? 1.2 : 6.0); };
  double true_total = 0.0;
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < s.point_count; ++k) true_total += true_s(k);
  double t = 0.0;
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < s.point_count; ++k) {
      t += true_s(k);
      eta.record_finished(t);
      eta.observe(t, t / 20.0);
      if (i >= 1) {  // after one whole input every remaining point has a measured twin
        EXPECT_NEAR(eta.planned_rig_s(), true_total, 1e-9 * true_total) << "input " << i << " point " << k;
        EXPECT_NEAR(eta.wall_time_left_s(), (true_total - t) / 20.0, 1e-9 * true_total);
      }
    }
  EXPECT_DOUBLE_EQ(eta.rig_time_left_s(), 0.0);
  EXPECT_DOUBLE_EQ(eta.fraction(), 1.0);
}

TEST(IdentificationEta, CoarsePollingDoesNotBlurThePointDurations) {
  const auto s = small_schedule();
  IdentificationEta eta(s, 1.6, 5.0);
  // Point k takes (1 + k)x nominal: very unlike the nominal split, so sharing a poll interval among
  // the records it saw (what a poll-based estimator has to do) would mispredict every later input.
  auto true_s = [&](int k) { return (1.0 + k) * nominal_point_s(s, k); };
  double t = 0.0, n = 0.0;
  for (int k = 0; k < 3; ++k) {
    t += true_s(k);
    n += nominal_point_s(s, k);
    eta.record_finished(t);  // three records finished between two polls: each has its own stamp
  }
  eta.observe(t + 0.004, t + 0.004);
  // measured over nominal, still pulled towards the prior 1.6 by its weight of 5 nominal seconds
  EXPECT_NEAR(eta.ratio(), (t + 1.6 * 5.0) / (n + 5.0), 1e-12);
  // Time passes within point 3: time left falls by that time (until the point's prediction is used up).
  const double left = eta.rig_time_left_s();
  eta.observe(t + 0.014, t + 0.014);
  EXPECT_NEAR(eta.rig_time_left_s(), left - 0.01, 1e-9);
  for (int k = 3; k < s.point_count; ++k) {
    t += true_s(k);
    eta.record_finished(t);
  }
  eta.observe(t + 0.2, t + 0.2);  // the poll came late: 0.2 s into the next input's first point
  double one_input = 0.0;
  for (int k = 0; k < s.point_count; ++k) one_input += true_s(k);
  EXPECT_NEAR(eta.planned_rig_s(), 4 * one_input, 1e-9) << "the rest is predicted from the exact durations";
  EXPECT_EQ(eta.records_finished(), static_cast<std::uint32_t>(s.point_count));
  // Records past the schedule are ignored.
  for (int k = 0; k < 3 * s.point_count + 5; ++k) eta.record_finished(t += 0.1);
  EXPECT_EQ(eta.records_finished(), static_cast<std::uint32_t>(4 * s.point_count));
  EXPECT_DOUBLE_EQ(eta.rig_time_left_s(), 0.0);
}

TEST(IdentificationRequest, SteppedSineDefaultsAndFieldErrors) {
  const json stepped = {{"method", "stepped_sine"}};
  const auto with = [&](json extra) {
    json body = stepped;
    body.update(extra);
    return body;
  };
  const auto r = server::api::parse_identification_request(stepped, rt::model::MachineParameters{});
  EXPECT_EQ(r.method, rt::ident::ExcitationMethod::stepped_sine);
  EXPECT_EQ(r.plan.inputs.size(), 4u);
  EXPECT_DOUBLE_EQ(r.plan.f_min_hz, 1.0);
  EXPECT_DOUBLE_EQ(r.plan.f_max_hz, 750.0);
  EXPECT_EQ(r.schedule.point_count, 36);
  EXPECT_FALSE(r.refine_mode);
  const auto z = server::api::parse_identification_request(with({{"inputs", {"z", "x_ND"}}, {"points", 3}}),
                                                           rt::model::MachineParameters{});
  ASSERT_EQ(z.plan.inputs.size(), 2u);
  EXPECT_EQ(z.plan.inputs[0], rt::excite::ExcitationInput::axial);
  EXPECT_EQ(z.plan.inputs[1], rt::excite::ExcitationInput::x_nd);
  expect_api_error(with({{"inputs", "x_D"}}), 400, "inputs");
  expect_api_error(with({{"inputs", {"x_D", "w"}}}), 422, "inputs");
  expect_api_error(with({{"inputs", {"y_D", "y_D"}}}), 422, "inputs");
  expect_api_error(with({{"f_min_hz", true}}), 400, "f_min_hz");
  expect_api_error(with({{"f_max_hz", 9500}}), 422, "f_max_hz");  // above 0.45/T_s
  expect_api_error(with({{"f_min_hz", 200}, {"f_max_hz", 100}}), 422, "f_max_hz");
  expect_api_error(with({{"points", 161}}), 422, "points");
  expect_api_error(with({{"points", 3.5}}), 400, "points");
  expect_api_error(with({{"blocks", 1}}), 422, "blocks");
  expect_api_error(with({{"min_amplitude_a", 0.5}, {"max_amplitude_a", 0.1}}), 422, "max_amplitude_a");
  expect_api_error(with({{"displacement_limit_m", 1e-3}}), 422, "displacement_limit_m");  // beyond the backup clearance
  expect_api_error(with({{"periods", 4}}), 422, "periods");   // a multisine field
  expect_api_error({{"colour", "red"}}, 400, "colour");
}

// The default method: the four radial inputs, the same band and grid, its own fields; the stepped
// sine's fields and other inputs are refused naming the field.
TEST(IdentificationRequest, MultisineIsTheDefaultWithItsOwnFields) {
  const auto r = server::api::parse_identification_request(json::object(), rt::model::MachineParameters{});
  EXPECT_EQ(r.method, rt::ident::ExcitationMethod::multisine);
  EXPECT_DOUBLE_EQ(r.multisine.f_min_hz, 1.0);
  EXPECT_DOUBLE_EQ(r.multisine.f_max_hz, 750.0);
  EXPECT_EQ(r.multisine_schedule.line_count(), 28);
  EXPECT_EQ(r.multisine_schedule.blocks, 4);
  const auto m = server::api::parse_identification_request(
      json{{"method", "multisine"}, {"f_min_hz", 10}, {"f_max_hz", 700}, {"points", 8}, {"periods", 6},
           {"orthogonal_blocks", 8}, {"period_s", 0.1}, {"inputs", {"y_ND", "x_D", "y_D", "x_ND"}},
           {"extra_frequencies_hz", {600}}, {"refine_mode", true}},
      rt::model::MachineParameters{});
  EXPECT_EQ(m.multisine_schedule.periods, 6);
  EXPECT_EQ(m.multisine_schedule.blocks, 8);
  EXPECT_EQ(m.multisine_schedule.period_samples, 2000u);
  EXPECT_TRUE(m.refine_mode);
  EXPECT_EQ(server::app::plan_json(m).value("method", ""), "multisine");
  expect_api_error({{"method", "chirp"}}, 422, "method");
  expect_api_error({{"method", 3}}, 400, "method");
  expect_api_error({{"inputs", {"x_D", "y_D"}}}, 422, "inputs");
  expect_api_error({{"inputs", {"x_D", "y_D", "x_ND", "z"}}}, 422, "inputs");
  expect_api_error({{"blocks", 3}}, 422, "blocks");             // the stepped sine's lock-in blocks
  expect_api_error({{"max_measure_s", 1}}, 422, "max_measure_s");
  expect_api_error({{"orthogonal_blocks", 5}}, 422, "orthogonal_blocks");
  expect_api_error({{"periods", 1}}, 422, "periods");
  expect_api_error({{"period_s", 0.5}}, 422, "period_s");       // lines 2 Hz apart above the 1 Hz start
  expect_api_error({{"phase_seed", -1}}, 422, "phase_seed");
}

// The multisine's time left: its nominal schedule, each block at once when its records end.
TEST(IdentificationEta, MultisineBlocksFromTheirNominalLength) {
  rt::excite::MultisinePlan plan;
  plan.f_min_hz = 20;
  plan.f_max_hz = 700;
  plan.points = 6;
  plan.period_s = 0.05;
  const auto s = rt::excite::compile_multisine_plan(plan, kTs);
  IdentificationEta eta(s);
  EXPECT_NEAR(eta.nominal_total_s(), s.nominal_duration_s(), 1e-9);
  EXPECT_NEAR(eta.rig_time_left_s(), s.nominal_duration_s(), 1e-9);
  const double lead = (s.ramp_samples + s.settle_samples) * kTs;
  const double block = lead + s.periods * s.period_samples * kTs;
  const double first_end = s.shaping_periods * (lead + s.period_samples * kTs) + block;
  eta.observe(0.5 * first_end, 0.1);
  EXPECT_NEAR(eta.rig_time_left_s(), s.nominal_duration_s() - 0.5 * first_end, 1e-9);
  // block 0 ends 10 % late: the rest predicted 10 % longer (weighted with the prior over 5 s)
  for (int l = 0; l < s.line_count(); ++l) eta.record_finished(1.1 * first_end);
  eta.observe(1.1 * first_end, 0.2);
  const double ratio = (1.1 * first_end + 5.0) / (first_end + 5.0);
  EXPECT_NEAR(eta.ratio(), ratio, 1e-12);
  EXPECT_NEAR(eta.rig_time_left_s(), (s.nominal_duration_s() - first_end) * ratio, 1e-9);
}

TEST(IdentificationResults, SnrAndLivePointResponse) {
  EXPECT_NEAR(server::app::snr_db_from_coherence(0.5), 0.0, 1e-12);
  EXPECT_NEAR(server::app::snr_db_from_coherence(0.99), 10.0 * std::log10(99.0), 1e-9);
  EXPECT_DOUBLE_EQ(server::app::snr_db_from_coherence(1.0), 99.0);
  rt::excite::PointRecord r;
  r.input = rt::excite::ExcitationInput::y_d;
  r.frequency_hz = 50.0;
  r.lock_in.mean[rt::excite::ch_i_y_d] = cd(0.0, 0.5);     // U of the excited input
  r.lock_in.mean[rt::excite::ch_y_d] = cd(1e-6, 0.0);      // Y of its own sensor
  r.lock_in.coherence[rt::excite::ch_y_d] = 0.9;
  const json p = server::app::point_json(r, 7);
  EXPECT_EQ(p["input"], "y_D");
  EXPECT_EQ(p["index"], 7);
  ASSERT_EQ(p["responses"].size(), 4u);
  const json& y = p["responses"][1];
  EXPECT_EQ(y["output"], "y_D");
  // Y/U = 1e-6 / 0.5j = −2e-6 j
  EXPECT_NEAR(y["response_m_per_a"][0].get<double>(), 0.0, 1e-18);
  EXPECT_NEAR(y["response_m_per_a"][1].get<double>(), -2e-6, 1e-18);
  EXPECT_NEAR(y["magnitude_db"].get<double>(), 20.0 * std::log10(2e-6), 1e-9);
  EXPECT_NEAR(y["phase_deg"].get<double>(), -90.0, 1e-9);
}

TEST(IdentificationResults, IndirectEstimateOfAKnownPlantStoredAndExported) {
  // A plant known in closed form per frequency; four experiments with independent U_j.
  auto plant = [](double f, int i, int j) { return cd(1e-6 * (1 + i) / (1 + 0.01 * f), -1e-7 * (j + 1) + 1e-8 * i * j); };
  std::vector<rt::excite::PointRecord> records;
  const double freqs[] = {10.0, 50.0, 200.0};
  for (int j = 0; j < 4; ++j)
    for (double f : freqs) {
      rt::excite::PointRecord r;
      r.input = static_cast<rt::excite::ExcitationInput>(j);
      r.experiment = static_cast<std::uint8_t>(j);   // as the stepped sine numbers its experiments
      r.frequency_hz = f;
      r.amplitude_a = 0.1;
      cd u[4];
      for (int k = 0; k < 4; ++k) u[k] = k == j ? cd(0.1, 0.02) : cd(0.01 * (k + 1), -0.005 * j);
      for (int k = 0; k < 4; ++k) r.lock_in.mean[rt::excite::ch_i_x_d + k] = u[k];
      for (int i = 0; i < 4; ++i) {
        cd y = 0;
        for (int k = 0; k < 4; ++k) y += plant(f, i, k) * u[k];
        r.lock_in.mean[rt::excite::ch_x_d + i] = y;
        r.lock_in.coherence[rt::excite::ch_x_d + i] = 0.98;
      }
      r.lock_in.mean[rt::excite::ch_excitation] = cd(0.1, 0.0);
      r.lock_in.blocks = 3;
      records.push_back(r);
    }
  // An incomplete frequency (an abort after two inputs): kept as live responses.
  for (int j = 0; j < 2; ++j) {
    rt::excite::PointRecord r = records[static_cast<std::size_t>(j * 3)];
    r.frequency_hz = 400.0;
    records.push_back(r);
  }
  const auto ev = server::app::evaluate_identification(records, rt::model::MachineParameters{}, 1, std::nullopt, {1e-6, 2e-6, true});
  ASSERT_EQ(ev.rows.size(), 4u);
  for (std::size_t n = 0; n < 3; ++n) {
    const auto& row = ev.rows[n];
    EXPECT_DOUBLE_EQ(row.frequency_hz, freqs[n]);
    EXPECT_EQ(row.response["matrix"], "G");
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        const cd g(row.response["re"][i][j].get<double>(), row.response["im"][i][j].get<double>());
        EXPECT_LT(std::abs(g - plant(freqs[n], i, j)), 1e-9 * std::abs(plant(freqs[n], i, j))) << i << j;
      }
    EXPECT_EQ(row.response["records"].size(), 4u);
  }
  EXPECT_EQ(ev.rows[3].response["matrix"], "live_responses");
  EXPECT_EQ(ev.rows[3].response["re"][0].size(), 2u);  // one column per finished experiment
  EXPECT_TRUE(ev.metrics["iso14839_3"].is_null());      // no active gain set given
  EXPECT_EQ(ev.metrics["iso14839_2"]["zone"], "A");     // 2 µm against 0.3·0.3 mm
  EXPECT_EQ(ev.metrics["radial_frequencies"], 3);

  const json frf = server::app::frf_json_from_rows(ev.rows);
  ASSERT_EQ(frf["frequency_hz"].size(), 3u);
  EXPECT_EQ(frf["G"][1][2][3].size(), 2u);  // [re, im]
  const std::string csv = server::app::frf_csv(ev.rows);
  std::istringstream lines(csv);
  std::string line;
  int n = 0;
  std::getline(lines, line);
  EXPECT_EQ(line.rfind("frequency_hz,output,input,G_re,G_im", 0), 0u);
  while (std::getline(lines, line)) ++n;
  EXPECT_EQ(n, 3 * 16);
  std::vector<rt::ident::FrfPoint> back;
  std::vector<rt::ident::Matrix4cd> model;
  server::app::frf_points_from_rows(ev.rows, back, model);
  ASSERT_EQ(back.size(), 3u);
  EXPECT_LT(std::abs(back[2].plant(3, 1) - plant(200.0, 3, 1)), 1e-9 * std::abs(plant(200.0, 3, 1)));
}
