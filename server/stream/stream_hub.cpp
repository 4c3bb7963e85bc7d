#include "server/stream/stream_hub.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

#include "server/http/json_body.hpp"
#include "server/http/problem.hpp"
#include "server/stream/frame_codec.hpp"

namespace server::stream {

using nlohmann::json;

namespace {
std::shared_ptr<const std::string> as_message(const json& j) {
  return std::make_shared<const std::string>(j.dump(-1, ' ', false, json::error_handler_t::replace));
}
}  // namespace

StreamHub::StreamHub(StreamHubOptions options) : options_(std::move(options)) {}

std::uint64_t StreamHub::on_open(std::shared_ptr<StreamClient> client, const http::Principal& who) {
  json channels = json::array();
  const auto& table = rt::telemetry::channels();
  for (std::size_t i = 0; i < table.size(); ++i)
    channels.push_back({{"id", i}, {"name", table[i].name}, {"unit", table[i].unit}});
  std::lock_guard lock(mutex_);
  const auto id = next_id_++;
  auto& state = clients_[id];
  state.client = std::move(client);
  state.who = who;
  send_text(state, {{"op", "server_info"},
                    {"version", options_.version},
                    {"sample_rate_hz", options_.sample_rate_hz},
                    {"channels", channels},
                    {"send_queue_limit_bytes", options_.send_queue_limit_bytes},
                    {"user", {{"name", who.name}, {"role", who.role}}}});
  return id;
}

void StreamHub::on_close(std::uint64_t client_id) {
  std::lock_guard lock(mutex_);
  auto it = clients_.find(client_id);
  if (it == clients_.end()) return;
  closed_totals_.frames_sent += it->second.stats.frames_sent;
  closed_totals_.frames_dropped += it->second.stats.frames_dropped;
  closed_totals_.bytes_dropped += it->second.stats.bytes_dropped;
  clients_.erase(it);
}

void StreamHub::on_message(std::uint64_t client_id, const std::string& text) {
  std::lock_guard lock(mutex_);
  auto it = clients_.find(client_id);
  if (it == clients_.end()) return;
  auto& state = it->second;
  try {
    if (!text.empty() && text[0] == '\x01')
      throw http::ApiError(400, "binary messages are not accepted; send JSON text");
    const json message = http::parse_json_limited(text, 8);
    if (!message.is_object()) throw http::ApiError(400, "message must be a JSON object");
    const auto op = http::optional_string(message, "op");
    if (!op) throw http::ApiError(400, "field 'op' is required", "op");
    if (*op == "subscribe") {
      handle_subscribe(state, message);
    } else if (*op == "unsubscribe") {
      state.subscribed = false;
      state.pending.clear();
      state.pending_samples = 0;
      send_text(state, {{"op", "unsubscribed"}});
    } else {
      throw http::ApiError(400, "unknown op '" + *op + "' (subscribe, unsubscribe)", "op");
    }
  } catch (const std::exception& e) {
    json err = {{"op", "error"}, {"detail", e.what()}};
    if (auto* api = dynamic_cast<const http::ApiError*>(&e); api && !api->field().empty())
      err["field"] = api->field();
    send_text(state, err);
  }
}

void StreamHub::handle_subscribe(ClientState& state, const json& message) {
  const auto& table = rt::telemetry::channels();
  std::vector<std::uint16_t> ids;
  auto it = message.find("channels");
  if (it == message.end()) throw http::ApiError(400, "field 'channels' is required", "channels");
  if (it->is_string() && it->get<std::string>() == "all") {
    for (std::size_t i = 0; i < table.size(); ++i) ids.push_back(static_cast<std::uint16_t>(i));
  } else if (it->is_array() && !it->empty()) {
    for (const auto& name : *it) {
      if (!name.is_string()) throw http::ApiError(400, "field 'channels' must list channel names", "channels");
      const auto wanted = name.get<std::string>();
      bool found = false;
      for (std::size_t i = 0; i < table.size() && !found; ++i) {
        if (wanted == table[i].name) {
          ids.push_back(static_cast<std::uint16_t>(i));
          found = true;
        }
      }
      if (!found) throw http::ApiError(422, "unknown channel '" + wanted + "'", "channels");
    }
  } else {
    throw http::ApiError(400, "field 'channels' must be \"all\" or a non-empty array of names", "channels");
  }
  const double rate = http::optional_number(message, "rate_hz").value_or(options_.sample_rate_hz);
  http::check_range("rate_hz", rate, 0.1, options_.sample_rate_hz);
  const auto decimation = static_cast<std::uint32_t>(std::max(1.0, std::round(options_.sample_rate_hz / rate)));
  state.channel_ids = std::move(ids);
  state.decimation = decimation;
  state.phase = 0;
  const double effective_rate = options_.sample_rate_hz / decimation;
  state.frame_samples = static_cast<std::size_t>(std::max(1.0, std::round(effective_rate * options_.frame_interval_s)));
  state.pending.clear();
  state.pending.reserve(state.frame_samples * state.channel_ids.size());
  state.pending_samples = 0;
  state.subscribed = true;
  send_text(state, {{"op", "subscribed"},
                    {"channels", state.channel_ids},
                    {"rate_hz", effective_rate},
                    {"decimation", decimation},
                    {"samples_per_frame", state.frame_samples}});
}

void StreamHub::send_text(ClientState& state, const json& message) {
  state.client->try_send(as_message(message), false);
}

void StreamHub::flush_frame(ClientState& state) {
  if (state.pending_samples == 0) return;
  const auto period_ns = static_cast<std::uint32_t>(std::llround(1e9 / options_.sample_rate_hz * state.decimation));
  auto frame = std::make_shared<const std::string>(encode_telemetry_frame(
      state.channel_ids, state.pending_first_ns, period_ns, state.sequence++, state.pending));
  const auto size = frame->size();
  if (state.client->try_send(std::move(frame), true)) {
    ++state.stats.frames_sent;
  } else {
    ++state.stats.frames_dropped;
    state.stats.bytes_dropped += size;
    ++state.unreported_frames;
    state.unreported_bytes += size;
  }
  state.pending.clear();
  state.pending_samples = 0;
  const auto now = std::chrono::steady_clock::now();
  if (state.unreported_frames > 0 && now - state.last_notice >= std::chrono::seconds(1)) {
    json notice = {{"op", "dropped"},
                   {"frames", state.unreported_frames},
                   {"bytes", state.unreported_bytes},
                   {"reason", "send queue full"}};
    if (state.client->try_send(as_message(notice), false)) {
      state.unreported_frames = 0;
      state.unreported_bytes = 0;
      state.last_notice = now;
    }
  }
}

void StreamHub::publish(const rt::telemetry::Sample* samples, std::size_t count) {
  std::lock_guard lock(mutex_);
  for (auto& [id, state] : clients_) {
    if (!state.subscribed) continue;
    for (std::size_t s = 0; s < count; ++s) {
      if (state.phase++ % state.decimation != 0) continue;
      const auto& sample = samples[s];
      if (state.pending_samples == 0)
        state.pending_first_ns = static_cast<std::uint64_t>(std::llround(sample.time_s * 1e9));
      for (auto ch : state.channel_ids)
        state.pending.push_back(static_cast<float>(rt::telemetry::channel_value(sample, ch)));
      if (++state.pending_samples >= state.frame_samples) flush_frame(state);
    }
  }
}

void StreamHub::broadcast(const json& message) {
  auto text = as_message(message);
  std::lock_guard lock(mutex_);
  for (auto& [id, state] : clients_) state.client->try_send(text, false);
}

std::size_t StreamHub::client_count() const {
  std::lock_guard lock(mutex_);
  return clients_.size();
}

StreamClientStats StreamHub::totals() const {
  std::lock_guard lock(mutex_);
  StreamClientStats t = closed_totals_;
  for (const auto& [id, state] : clients_) {
    t.frames_sent += state.stats.frames_sent;
    t.frames_dropped += state.stats.frames_dropped;
    t.bytes_dropped += state.stats.bytes_dropped;
  }
  return t;
}

}  // namespace server::stream
