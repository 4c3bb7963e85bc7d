// bc-server: the commissioning server. Usage: see usage() below and docs/server.md.
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "config/loader/server_config.hpp"
#include "db/errors.hpp"
#include "db/store.hpp"
#include "server/api/api_dispatcher.hpp"
#include "server/api/identification_json.hpp"
#include "server/app/model_service.hpp"
#include "server/app/report_service.hpp"
#include "server/app/rig_service.hpp"
#include "server/app/storage_events.hpp"
#include "server/app/storage_limits.hpp"
#include "server/auth/authenticator.hpp"
#include "server/auth/token_hash.hpp"
#include "server/jobs/job_pool.hpp"
#include "server/net/http_server.hpp"
#include "server/stream/stream_hub.hpp"

namespace {

void usage(std::ostream& out) {
  out << "usage: bc-server [--config DIR] [--server-config FILE] [--bind ADDR] [--port N]\n"
         "                 [--db FILE] [--web DIR] [--rig sim|ethercat:<ifname>] [--rig-clock wall|virtual]\n"
         "                 [--io-threads N]\n"
         "  --config DIR          configuration directory (machine.json, rig-sim.json, ethercat.json, server.json);\n"
         "                        default config\n"
         "  --rig sim             the digital twin on the simulated bus (default)\n"
         "  --rig ethercat:IF     the EtherCAT master on interface IF (raw socket: needs CAP_NET_RAW), slaves from\n"
         "                        DIR/ethercat.json brought to OP at start; faults and link state in GET /api/rig/state\n"
         "  --rig-clock virtual   with --rig ethercat: lockstep, each cycle waits for its frame (only against\n"
         "                        ecat-virtual-rig, whose twin steps once per frame); hardware needs wall\n"
         "  --server-config FILE  server settings file; default DIR/server.json\n"
         "Command-line values override the file.\n";
}

struct Overrides {
  std::optional<std::string> bind, db, web, rig, rig_clock, server_config;
  std::optional<unsigned short> port;
  std::optional<int> io_threads;
  std::string config_dir = "config";
  bool config_dir_given = false;
};

[[noreturn]] void bad_usage(const std::string& message) {
  std::cerr << "bc-server: " << message << "\n";
  usage(std::cerr);
  std::exit(2);
}

long parse_long(const std::string& option, const std::string& text, long min, long max) {
  try {
    std::size_t used = 0;
    const long v = std::stol(text, &used);
    if (used == text.size() && v >= min && v <= max) return v;
  } catch (const std::exception&) {
  }
  bad_usage(option + " = '" + text + "': must be an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
}

Overrides parse_args(int argc, char** argv) {
  Overrides o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      usage(std::cout);
      std::exit(0);
    }
    if (i + 1 >= argc) bad_usage("option " + arg + " needs a value");
    const std::string value = argv[++i];
    if (arg == "--bind") o.bind = value;
    else if (arg == "--port") o.port = static_cast<unsigned short>(parse_long(arg, value, 0, 65535));
    else if (arg == "--db") o.db = value;
    else if (arg == "--web") o.web = value;
    else if (arg == "--rig") o.rig = value;
    else if (arg == "--rig-clock") o.rig_clock = value;
    else if (arg == "--io-threads") o.io_threads = static_cast<int>(parse_long(arg, value, 1, 16));
    else if (arg == "--config") {
      o.config_dir = value;
      o.config_dir_given = true;
    } else if (arg == "--server-config") o.server_config = value;
    else bad_usage("unknown option " + arg);
  }
  return o;
}

/// Loads tokens from the store into the authenticator; adds config tokens (config is authoritative
/// for the names it lists); creates and prints an operator and a viewer token on first start.
void setup_tokens(const cfg::ServerConfig& config, db::Store& store, server::auth::Authenticator& auth) {
  for (const auto& t : config.tokens) {
    const auto hash = server::auth::sha256_hex(t.token);
    auto existing = store.find_token_by_hash(hash);
    if (existing && existing->name == t.name && existing->role == t.role) continue;
    if (existing) store.delete_token(existing->name);
    for (const auto& stored : store.list_tokens())
      if (stored.name == t.name) store.delete_token(stored.name);
    store.add_token(t.name, t.role, hash);
  }
  auto stored = store.list_tokens();
  if (stored.empty()) {
    for (const char* role : {"operator", "viewer"}) {
      const auto token = server::auth::generate_token();
      store.add_token(role, role, server::auth::sha256_hex(token));
      std::cout << "bc-server: created " << role << " token '" << role << "': " << token
                << "  (shown once; only its SHA-256 is stored)\n";
    }
    stored = store.list_tokens();
  }
  for (const auto& t : stored) auth.add_token({t.name, t.role, t.hash_hex});
}

}  // namespace

int main(int argc, char** argv) {
  const Overrides o = parse_args(argc, argv);
  cfg::ServerConfig config;
  std::optional<std::filesystem::path> server_config_file;  // the settings file read, if any
  try {
    const std::filesystem::path file = o.server_config ? std::filesystem::path(*o.server_config)
                                                       : std::filesystem::path(o.config_dir) / "server.json";
    if (std::filesystem::exists(file) || o.server_config) {
      config = cfg::load_server_config(file);
      server_config_file = file;
    }
    if (o.config_dir_given || !std::filesystem::exists(file)) config.config_dir = o.config_dir;
    if (o.bind) config.bind_address = *o.bind;
    if (o.port) config.port = *o.port;
    if (o.db) config.db_path = *o.db;
    if (o.web) config.web_dir = *o.web;
    if (o.rig) config.rig = *o.rig;
    if (o.rig_clock) {
      if (*o.rig_clock != "wall" && *o.rig_clock != "virtual") bad_usage("--rig-clock must be wall or virtual");
      config.rig_clock = *o.rig_clock;
    }
    if (o.io_threads) config.io_threads = *o.io_threads;
    cfg::validate_rig_selector(config.rig);
  } catch (const cfg::ServerConfigError& e) {
    std::cerr << "bc-server: config error: " << e.what() << "\n";
    return 2;
  }

  // SIGINT/SIGTERM are blocked in every thread and taken by sigwait below, so no handler runs
  // inside I/O or loop threads.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  std::signal(SIGPIPE, SIG_IGN);

  try {
    const auto db_parent = std::filesystem::path(config.db_path).parent_path();
    if (!db_parent.empty()) std::filesystem::create_directories(db_parent);
    db::Store store(config.db_path);
    for (auto id : store.recovered_run_ids())
      std::cout << "bc-server: run " << id << " was interrupted by a crash; marked aborted\n";
    const auto limits = server::app::apply_storage_limits(config.storage, store, config.db_path);
    std::cout << "bc-server: sample storage budget "
              << (limits.budget_bytes ? server::app::format_bytes(*limits.budget_bytes) : std::string("unlimited")) << " ("
              << limits.budget_source << "), free-space floor " << server::app::format_bytes(limits.free_floor_bytes) << "\n";

    server::auth::Authenticator auth(config.control_lease_s);
    setup_tokens(config, store, auth);

    server::stream::StreamHub hub({20000.0, 0.02, config.ws_send_queue_bytes, server::app::kSoftwareVersion});
    server::app::AppContext ctx;
    ctx.config = config;
    ctx.auth = &auth;
    ctx.store = &store;
    ctx.hub = &hub;
    // The configuration files this start reads, with their SHA-256 (the commissioning report's).
    if (server_config_file) server::app::record_config_file(ctx, "server", server_config_file->string());
    const std::filesystem::path config_dir(config.config_dir);
    server::app::record_config_file(ctx, "machine", (config_dir / "machine.json").string());
    if (config.rig == "sim") server::app::record_config_file(ctx, "rig", (config_dir / "rig-sim.json").string());
    else server::app::record_config_file(ctx, "rig", (config_dir / "ethercat.json").string());
    const server::jobs::JobPoolOptions job_options{
        .workers = 1, .queue_limit = 16, .keep_records = true,
        .time_limit = std::chrono::milliseconds(static_cast<std::int64_t>(config.job_time_limit_s * 1000.0)), .nice = 0};
    server::jobs::JobPool jobs(job_options, [&hub](const server::jobs::JobInfo& j) {
      nlohmann::json job = {{"id", j.id}, {"kind", j.kind}, {"status", server::jobs::to_string(j.status)}, {"progress", j.progress}};
      if (!j.detail.empty()) job["detail"] = j.detail;
      hub.broadcast({{"op", "job"}, {"job", job}});
    });
    ctx.jobs = &jobs;
    // Heavy reads: a few threads at nice 10, so the I/O threads (trips, rig commands) and the
    // telemetry pump get the CPU first on a busy machine; 503 when 32 wait.
    server::jobs::JobPool reads({.workers = config.read_threads, .queue_limit = 32, .keep_records = false, .nice = 10});
    ctx.reads = &reads;
    // The store's own storage events (evictions, pins, a recording stopped) reach the stream too.
    server::app::StorageEventRelay storage_events(store, hub);
    server::api::StreamIdentificationAnnouncer identification_announcer(hub);
    ctx.identification_announcer = &identification_announcer;

    try {
      server::app::seed_model_from_config(ctx);
    } catch (const std::exception& e) {
      std::cerr << "bc-server: " << ctx.config.config_dir << "/machine.json not loaded: " << e.what() << "\n";
    }

    std::unique_ptr<server::app::RigService> rig;
    try {
      rig = server::app::RigService::create(ctx);
      ctx.rig = rig.get();
    } catch (const std::exception& e) {
      std::cerr << "bc-server: rig '" << config.rig << "' not started: " << e.what()
                << " (rig endpoints answer 503)\n";
    }

    server::api::ApiDispatcher app(ctx);
    server::net::HttpServerOptions options;
    options.bind_address = config.bind_address;
    options.port = config.port;
    options.io_threads = config.io_threads;
    options.body_limit_bytes = config.body_limit_bytes;
    options.ws_send_queue_bytes = config.ws_send_queue_bytes;
    server::net::HttpServer http(options, app);
    http.start();
    app.set_port(http.port());
    ctx.log_event("state_change", "server", {{"server", "started"}, {"rig", config.rig}});
    std::cout << "bc-server: listening on http://" << config.bind_address << ":" << http.port()
              << " (rig " << config.rig << ", db " << config.db_path << ")" << std::endl;

    int received = 0;
    sigwait(&signals, &received);
    std::cout << "bc-server: " << (received == SIGINT ? "SIGINT" : "SIGTERM") << ", shutting down" << std::endl;
    // Order: stop taking requests, land (or trip) the rotor and close recordings, finish jobs,
    // then the store drains its write queue in its destructor.
    http.stop();
    if (rig) rig->shutdown();
    jobs.shutdown();
    reads.shutdown();
    ctx.log_event("state_change", "server", {{"server", "stopped"}});
    ctx.rig = nullptr;
    rig.reset();
    store.flush();
    std::cout << "bc-server: stopped cleanly" << std::endl;
  } catch (const db::StorageError& e) {
    std::cerr << "bc-server: database error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "bc-server: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
