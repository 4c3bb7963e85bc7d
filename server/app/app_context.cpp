#include "server/app/app_context.hpp"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <iostream>

#include "db/store.hpp"
#include "server/app/errors.hpp"
#include "server/app/rig_service.hpp"
#include "server/stream/stream_hub.hpp"

namespace server::app {

using nlohmann::json;

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string iso_time(std::int64_t ns) {
  const std::time_t seconds = static_cast<std::time_t>(ns / 1'000'000'000);
  const int millis = static_cast<int>((ns / 1'000'000) % 1000);
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char text[96];
  std::snprintf(text, sizeof text, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, millis);
  return text;
}

RigService& running_rig(const AppContext& ctx) {
  if (!ctx.rig) throw Unavailable("no rig is running (rig '" + ctx.config.rig + "' could not be started; see the server log)");
  return *ctx.rig;
}

void AppContext::log_event(const std::string& kind, const std::string& actor, const json& details,
                           std::optional<std::int64_t> run_id) const {
  const auto t = now_ns();
  try {
    if (store) store->log_event({kind, actor, run_id, details, t});
  } catch (const std::exception& e) {
    std::cerr << "bc-server: could not log event '" << kind << "': " << e.what() << "\n";
  }
  if (hub) hub->broadcast(event_message(kind, actor, details, run_id, t));
}

json event_message(const std::string& kind, const std::string& actor, const json& details,
                   std::optional<std::int64_t> run_id, std::int64_t t_ns) {
  json event = {{"kind", kind}, {"actor", actor}, {"details", details}, {"time", iso_time(t_ns)}};
  if (run_id) event["run_id"] = *run_id;
  return {{"op", "event"}, {"event", event}};
}

}  // namespace server::app
