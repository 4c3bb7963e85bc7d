#include "server/api/samples_json_body.hpp"

#include <charconv>
#include <vector>

namespace server::api {

namespace {

void append_number(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

void append_number(std::string& out, std::int64_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

/// The arrays of the answer, in the order they are written.
enum Segment { seg_t_s, seg_bucket_count, seg_max, seg_min, seg_values, seg_end };

}  // namespace

SamplesJsonBody::SamplesJsonBody(nlohmann::json head, db::SampleSeries series, std::int64_t started_ns)
    : series_(std::move(series)), started_ns_(started_ns) {
  if (series_.decimated) head["bucket_s"] = static_cast<double>(series_.bucket_ns) * 1e-9;
  head_ = head.dump();
  head_.pop_back();  // the closing brace: the arrays follow
  if (head.size() > 0) head_ += ',';
}

bool SamplesJsonBody::next(std::string& out) {
  out.clear();
  if (done_) return false;
  if (segment_ < 0) {
    out += head_;
    segment_ = seg_t_s;
  }
  while (out.size() < kPieceBytes && !done_) done_ = !fill(out);
  return true;
}

bool SamplesJsonBody::fill(std::string& out) {
  const auto& s = series_;
  const auto next_segment = [&](int after) {
    if (after == seg_t_s) return s.decimated ? int(seg_bucket_count) : int(seg_values);
    if (after == seg_bucket_count) return int(seg_max);
    if (after == seg_max) return int(seg_min);
    return int(seg_end);
  };
  const auto open = [&](const char* key) {
    if (opened_) return;
    out += '"';
    out += key;
    out += "\":[";
    opened_ = true;
  };
  switch (segment_) {
    case seg_t_s:
    case seg_bucket_count: {
      const bool times = segment_ == seg_t_s;
      const std::size_t n = times ? s.t_ns.size() : s.bucket_count.size();
      open(times ? "t_s" : "bucket_count");
      for (; element_ < n && out.size() < kPieceBytes; ++element_) {
        if (element_) out += ',';
        if (times) append_number(out, static_cast<double>(s.t_ns[element_] - started_ns_) * 1e-9);
        else append_number(out, s.bucket_count[element_]);
      }
      if (element_ < n) return true;
      out += "],";
      segment_ = next_segment(segment_);
      element_ = 0;
      opened_ = false;
      return true;
    }
    case seg_max:
    case seg_min:
    case seg_values: {
      const auto& rows = segment_ == seg_max ? s.max : segment_ == seg_min ? s.min : s.values;
      const char* key = segment_ == seg_max ? "max" : segment_ == seg_min ? "min" : "values";
      open(key);
      while (row_ < rows.size() && out.size() < kPieceBytes) {
        const auto& row = rows[row_];
        if (!row_opened_) {
          out += row_ ? ",[" : "[";
          row_opened_ = true;
        }
        for (; element_ < row.size() && out.size() < kPieceBytes; ++element_) {
          if (element_) out += ',';
          append_number(out, static_cast<double>(row[element_]));
        }
        if (element_ < row.size()) return true;
        out += ']';
        ++row_;
        element_ = 0;
        row_opened_ = false;
      }
      if (row_ < rows.size()) return true;
      const int after = next_segment(segment_);
      out += after == seg_end ? "]}" : "],";
      segment_ = after;
      row_ = 0;
      opened_ = false;
      return after != seg_end;
    }
    default: return false;
  }
}

}  // namespace server::api
