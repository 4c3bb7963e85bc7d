// CSV export, streamed chunk by chunk so a long run never becomes one huge string.
#include "db/sample_codec.hpp"
#include "db/store_impl.hpp"
#include "db/validate.hpp"

#include <algorithm>
#include <charconv>
#include <ostream>

namespace db {
namespace {

void append_number(std::string& s, auto value) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), value);
  s.append(buf, r.ptr);
}

}  // namespace

std::int64_t Store::export_csv(std::int64_t run_id, std::ostream& out,
                               const std::vector<std::string>& channels) const {
  auto lease = impl_->reads->acquire();
  ReadSnapshot snapshot(*lease);
  const RunRecord run = detail::load_run(*lease, run_id);
  std::vector<std::size_t> chans;
  if (channels.empty()) {
    for (std::size_t i = 0; i < run.channels.size(); ++i) chans.push_back(i);
  } else {
    for (const auto& n : channels) {
      auto it = std::find_if(run.channels.begin(), run.channels.end(),
                             [&](const ChannelSpec& c) { return c.name == n; });
      if (it == run.channels.end()) {
        throw InvalidArgument("channel " + validate::quote(n) + " is not a channel of run " +
                              std::to_string(run_id));
      }
      chans.push_back(static_cast<std::size_t>(it - run.channels.begin()));
    }
  }
  std::string text = "sample,t_ns";
  for (std::size_t c : chans) {
    text += ',';
    text += run.channels[c].name;
    if (!run.channels[c].unit.empty()) text += " [" + run.channels[c].unit + "]";
  }
  text += '\n';
  out.write(text.data(), static_cast<std::streamsize>(text.size()));

  const std::size_t nch = run.channels.size();
  const double period = run.sample_rate_hz > 0 ? 1e9 / run.sample_rate_hz : 0.0;
  std::int64_t rows = 0;
  std::vector<float> data;
  auto st = lease->prepare(
      "SELECT first_sample, sample_count, t0_ns, data FROM sample_chunks WHERE run_id = ? "
      "ORDER BY first_sample");
  st->bind(1, run_id);
  while (st->step()) {
    const std::int64_t first = st->column_int(0);
    const std::int64_t count = st->column_int(1);
    const std::int64_t t0 = st->column_int(2);
    const auto blob = st->column_blob(3);
    if (blob.size() != static_cast<std::size_t>(count) * nch * sizeof(float)) {
      throw StorageError("chunk at sample " + std::to_string(first) + " of run " +
                         std::to_string(run_id) + " has a BLOB of the wrong size");
    }
    data.resize(blob.size() / sizeof(float));
    codec::decode(blob, data);
    text.clear();
    for (std::int64_t k = 0; k < count; ++k) {
      append_number(text, first + k);
      text += ',';
      append_number(text, codec::sample_time_ns(t0, k, period));
      for (std::size_t c : chans) {
        text += ',';
        append_number(text, data[c * static_cast<std::size_t>(count) + static_cast<std::size_t>(k)]);
      }
      text += '\n';
    }
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    if (!out) throw StorageError("CSV export of run " + std::to_string(run_id) + ": write failed");
    rows += count;
  }
  out.flush();
  return rows;
}

}  // namespace db
