// Writes schema_v4.sqlite with the store of the last schema-version-4 release (see
// make_schema_v4_fixture.sh, which builds this against that release's db/).
#include "db/store.hpp"
#include "schema_v4_content.hpp"

#include <cstdio>
#include <filesystem>

namespace f = db_fixture;

namespace {

std::int64_t record(db::Store& store, int run, const std::string& kind, std::optional<std::int64_t> gain_set) {
  db::RunStart s;
  s.kind = kind;
  s.gain_set_id = gain_set;
  s.software_version = "fixture";
  s.started_ns = f::run_start(run);
  s.channels = f::channels();
  s.sample_rate_hz = f::kRateHz;
  s.config = {{"run", run}};
  const auto r = store.begin_run(s);
  for (std::int64_t first = 0; first < f::kSamples; first += f::kChunkSamples)
    store.append_chunk(r.id, f::chunk(run, first, f::kChunkSamples, f::run_start(run)));
  store.finish_run(r.id, "completed", {{"fixture_run", run}}, "",
                   f::run_start(run) + (f::kSamples - 1) * f::kPeriodNs);
  return r.id;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT.sqlite\n", argv[0]);
    return 2;
  }
  std::filesystem::remove(argv[1]);
  db::Store store(argv[1]);
  const auto model = store.create_model("rig", {{"rotor_mass_kg", 2.5}}, {{"rotor_mass_kg", "datasheet"}});
  db::GainSetInput g;
  g.model_id = model.id;
  g.method = "lqr";
  g.inputs = {{"q", 1}};
  g.matrices = {{"K", {{1.0, 2.0}}}};
  g.closed_loop_poles = nlohmann::json::array({{{"re", -100.0}, {"im", 0.0}}});
  g.observer_poles = nlohmann::json::array({{{"re", -500.0}, {"im", 0.0}}});
  g.stable = true;
  g.verdict = {{"spectral_radius", 0.9}};
  const auto gains = store.create_gain_set(g);
  store.activate_gain_set(gains.id, "alice");
  const auto liftup = record(store, 1, "liftup", gains.id);
  const auto ident = record(store, 2, "identification", gains.id);
  std::vector<db::FrfPoint> points;
  for (const double hz : {10.0, 100.0, 1000.0})
    points.push_back({hz, {{"re", {{hz * 1e-6}}}, {"im", {{-hz * 1e-7}}}}, {{0.99}}, {{40.0}}});
  store.add_frf_points(ident, points);
  const auto deleted = record(store, 3, "recording", std::nullopt);
  store.delete_samples(deleted, "op");
  db::CaptureInput c;
  c.kind = "touchdown";
  c.trigger_ns = f::run_start(4) + 50'000'000;
  c.cause = "clearance x_D > 0.25 mm";
  c.actor = "loop";
  c.parent_run_id = liftup;
  c.software_version = "fixture";
  c.channels = f::channels();
  c.sample_rate_hz = f::kRateHz;
  c.t0_ns = f::run_start(4);
  c.count = f::kChunkSamples;
  for (std::size_t ch = 0; ch < f::kChannels; ++ch)
    for (std::int64_t k = 0; k < c.count; ++k) c.data.push_back(f::value(4, ch, k));
  store.store_capture(c);
  store.log_event({"command", "alice", liftup, {{"action", "liftup"}}, f::kT0});
  store.add_token("ops", "operator", std::string(64, 'a'));
  std::printf("wrote %s at schema version %d\n", argv[1], store.schema_version());
  return 0;
}
