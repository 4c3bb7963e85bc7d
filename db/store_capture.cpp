// Trip and touchdown captures: the loop's pre-trigger ring stored as its own run, atomically.
#include "db/sample_codec.hpp"
#include "db/store_impl.hpp"
#include "db/validate.hpp"

#include <cmath>

namespace db {

CaptureResult Store::store_capture(const CaptureInput& in) {
  static constexpr const char* kCaptureKinds[] = {"trip", "touchdown"};
  validate::one_of("kind", in.kind, kCaptureKinds);
  validate_run_header(in.kind, in.config, in.software_version, in.channels, in.sample_rate_hz);
  validate::text("cause", in.cause, 1024, /*allow_empty=*/false);
  validate::text("actor", in.actor, 128, /*allow_empty=*/false);
  validate::json_object("details", in.details);
  validate_block("capture", in.count, in.channels.size(), in.data);

  const std::size_t nch = in.channels.size();
  const double period = 1e9 / in.sample_rate_hz;
  // Chunks of at most 100 ms, like a live recording.
  const auto per_chunk = std::max<std::int64_t>(1, std::llround(in.sample_rate_hz * 0.1));
  std::vector<ChunkInput> chunks;
  std::vector<std::vector<float>> min_max;
  for (std::int64_t first = 0; first < in.count; first += per_chunk) {
    ChunkInput c;
    c.first_sample = first;
    c.count = std::min(per_chunk, in.count - first);
    c.t0_ns = codec::sample_time_ns(in.t0_ns, first, period);
    c.data.resize(static_cast<std::size_t>(c.count) * nch);
    for (std::size_t ch = 0; ch < nch; ++ch) {
      const float* src = in.data.data() + ch * static_cast<std::size_t>(in.count) +
                         static_cast<std::size_t>(first);
      std::copy(src, src + c.count, c.data.begin() + static_cast<std::ptrdiff_t>(
                                                         ch * static_cast<std::size_t>(c.count)));
    }
    min_max.push_back(codec::min_max(c.data, nch, static_cast<std::size_t>(c.count)));
    chunks.push_back(std::move(c));
  }
  const std::string config_text = json_text(in.config);
  const std::int64_t ended = codec::sample_time_ns(in.t0_ns, in.count - 1, period);

  return impl_->writer->call([&](sql::Connection& c) {
    CaptureResult r;
    r.run_id = insert_run(c, in.kind, "completed", in.t0_ns, ended, in.gain_set_id, in.model_id,
                          in.parent_run_id, config_text, in.software_version, in.channels,
                          in.sample_rate_hz, in.cause);
    // All of the capture's chunks, or (when they do not fit even after eviction) none of them and
    // its permanent min/max summary instead: the capture still plots.
    c.exec("SAVEPOINT capture_chunks");
    detail::Placement placed{true, 0};
    std::int64_t needed = 0;
    for (std::size_t i = 0; i < chunks.size() && placed.stored; ++i) {
      placed = detail::insert_chunk(c, *impl_, r.run_id, chunks[i], in.sample_rate_hz, min_max[i]);
      needed += placed.bytes;
    }
    if (placed.stored) {
      c.exec("RELEASE capture_chunks");
    } else {
      c.exec("ROLLBACK TO capture_chunks");
      c.exec("RELEASE capture_chunks");
      const std::int64_t width = std::max<std::int64_t>(
          kDecimatedBucketSamples, (in.count + summary::kSummaryMaxBuckets - 1) / summary::kSummaryMaxBuckets);
      detail::insert_summary(c, *impl_, r.run_id,
                             summary::from_block(in.data, nch, in.count, 0, in.t0_ns, period, width),
                             /*permanent=*/true);
      auto st = c.prepare("UPDATE runs SET samples = 'summary' WHERE id = ?");
      st->bind(1, r.run_id);
      st->exec();
      detail::stop_recording(c, *impl_, r.run_id, 0, needed);
    }
    EventInput e;
    e.kind = in.kind;
    e.actor = in.actor;
    e.run_id = r.run_id;
    e.t_ns = in.trigger_ns;
    e.details = in.details;
    e.details["cause"] = in.cause;
    e.details["trigger_ns"] = in.trigger_ns;
    e.details["capture_run_id"] = r.run_id;
    if (in.parent_run_id) e.details["parent_run_id"] = *in.parent_run_id;
    r.event_id = detail::insert_event(c, e);
    if (in.kind == "touchdown") {
      r.touchdown_count = detail::increment_counter(c, "touchdown_count");
    } else {
      auto st = c.prepare("SELECT value FROM machine_counters WHERE name = 'touchdown_count'");
      r.touchdown_count = st->step() ? st->column_int(0) : 0;
    }
    return r;
  });
}

}  // namespace db
