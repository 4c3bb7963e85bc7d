#include <atomic>
#include <filesystem>
#include <fstream>
#include <mutex>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "rt/loop/liftup.hpp"
#include "server/app/liftup_requirements.hpp"
#include "server/auth/authenticator.hpp"
#include "server/auth/token_hash.hpp"
#include "server/http/json_body.hpp"
#include "server/http/problem.hpp"
#include "server/http/router.hpp"
#include "server/http/websocket_handshake.hpp"
#include "server/http/static_files.hpp"
#include "server/jobs/job_pool.hpp"
#include "server/stream/frame_codec.hpp"
#include "server/stream/stream_hub.hpp"

namespace {

using nlohmann::json;
using namespace server;

// ---- problem + router ------------------------------------------------------------------------
TEST(Router, MatchesPathParamsAnd404And405) {
  http::Router router;
  router.add({"GET", "/api/runs/{id}", http::Access::public_, http::Execution::io_thread,
              [](http::ApiRequest& r) { return http::ApiResponse::json(200, r.path_params.at("id")); }, {}});
  http::ApiRequest r;
  r.method = "GET";
  r.path = "/api/runs/42";
  const auto& route = router.match(r);
  EXPECT_EQ(route.pattern, "/api/runs/{id}");
  EXPECT_EQ(r.path_params.at("id"), "42");
  r.path = "/api/runs/42/x";
  try {
    router.match(r);
    FAIL();
  } catch (const http::ApiError& e) {
    EXPECT_EQ(e.status(), 404);
  }
  r.path = "/api/runs/1";
  r.method = "DELETE";
  try {
    router.match(r);
    FAIL();
  } catch (const http::ApiError& e) {
    EXPECT_EQ(e.status(), 405);
  }
}

TEST(Problem, ExceptionsBecomeProblemJsonWithField) {
  http::Route route{"POST", "/api/x", http::Access::public_, http::Execution::io_thread,
                    [](http::ApiRequest&) -> http::ApiResponse { throw http::ApiError(422, "field 'm_n' must be > 0 (got -1)", "m_n"); }, {}};
  http::ApiRequest r;
  r.path = "/api/x";
  const auto res = http::run_route(route, r, [](http::ApiRequest&, http::Access) {});
  EXPECT_EQ(res.status, 422);
  EXPECT_EQ(res.content_type, "application/problem+json");
  const auto body = json::parse(res.body);
  EXPECT_EQ(body["status"], 422);
  EXPECT_EQ(body["title"], "Unprocessable Content");
  EXPECT_EQ(body["field"], "m_n");
  EXPECT_EQ(body["instance"], "/api/x");
  EXPECT_NE(body["detail"].get<std::string>().find("-1"), std::string::npos);
}

// ---- JSON bodies -----------------------------------------------------------------------------
TEST(JsonBody, DepthLimitContentTypeAndTypes) {
  std::string deep(40, '[');
  deep += std::string(40, ']');
  EXPECT_THROW(http::parse_json_limited(deep, 32), http::ApiError);
  EXPECT_NO_THROW(http::parse_json_limited("[[[1]]]", 32));
  http::ApiRequest r;
  r.body = "{\"a\":1}";
  r.headers["content-type"] = "text/plain";
  try {
    http::parse_json_object_body(r);
    FAIL();
  } catch (const http::ApiError& e) {
    EXPECT_EQ(e.status(), 415);
  }
  r.headers["content-type"] = "application/json; charset=utf-8";
  EXPECT_EQ(http::parse_json_object_body(r)["a"], 1);
  r.body = "[1]";
  EXPECT_THROW(http::parse_json_object_body(r), http::ApiError);
  r.body = "{\"a\":";
  try {
    http::parse_json_object_body(r);
    FAIL();
  } catch (const http::ApiError& e) {
    EXPECT_EQ(e.status(), 400);
  }
  const json obj = {{"n", "x"}, {"k", 5}};
  try {
    http::optional_number(obj, "n");
    FAIL();
  } catch (const http::ApiError& e) {
    EXPECT_EQ(e.status(), 400);
    EXPECT_EQ(e.field(), "n");
  }
  try {
    http::check_range("k", 5, 0, 1);
    FAIL();
  } catch (const http::ApiError& e) {
    EXPECT_EQ(e.status(), 422);
    EXPECT_EQ(e.field(), "k");
  }
  EXPECT_THROW(http::reject_unknown_fields(obj, {"n"}), http::ApiError);
  EXPECT_THROW(http::parse_query_int("page_size", "12x", 1, 10), http::ApiError);
  EXPECT_EQ(http::parse_query_int("page_size", "7", 1, 10), 7);
}

// ---- auth -----------------------------------------------------------------------------------
TEST(JsonBody, UnknownQueryParametersOversizedEchoAndIdOverflow) {
  http::ApiRequest r;
  r.query = {{"kind", "trip"}, {"knd", "x"}};
  try {
    http::reject_unknown_query(r, {"kind", "status"});
    FAIL();
  } catch (const http::ApiError& e) {
    EXPECT_EQ(e.status(), 400);
    EXPECT_EQ(e.field(), "knd");
  }
  r.query = {{"kind", "trip"}};
  EXPECT_NO_THROW(http::reject_unknown_query(r, {"kind", "status"}));
  // A 900 KB value echoed in a detail comes back bounded.
  const std::string big(900000, 'x');
  const auto res = http::problem_response(422, "field 'profile' must be step or ramp (got '" + big + "')", "profile", "/api/x");
  EXPECT_LT(res.body.size(), 2000u);
  EXPECT_EQ(json::parse(res.body)["field"], "profile");
  EXPECT_NE(json::parse(res.body)["detail"].get<std::string>().find("bytes)"), std::string::npos);
  // 2^64 - 1 is an integer to JSON but no valid id.
  const json body = json::parse(R"({"gainset_id": 18446744073709551615, "ok": 3})");
  try {
    http::optional_id(body, "gainset_id");
    FAIL();
  } catch (const http::ApiError& e) {
    EXPECT_EQ(e.status(), 422);
    EXPECT_EQ(e.field(), "gainset_id");
  }
  EXPECT_EQ(http::optional_id(body, "ok"), 3);
}

// metrics.requirements: every metric row judged with the same limits as compute_liftup_metrics,
// the drive limit taken from the machine parameters, and the rows agree with the failures list.
TEST(LiftupRequirements, RowsMatchComputeLiftupMetricsAndNameTheirSource) {
  rt::model::MachineParameters machine;
  machine.drive_current_limit_a = 6.0;  // not the rt default (10 A): the row must follow the model
  const auto req = server::app::liftup_requirements_for(machine, 7);
  EXPECT_DOUBLE_EQ(req.limits.max_peak_current_a, 6.0);
  // Synthetic traces: y rises from -300 µm to 0 with a 20 µm overshoot on D; currents peak at
  // 7 A on D (above 6 A · 1.01) and 5 A on ND; steady 2 A.
  rt::loop::LiftupTraces tr;
  const int n = 16000;  // 0.8 s at 20 kHz
  for (int k = 0; k < n; ++k) {
    const double t = k * 5e-5;
    tr.time_s.push_back(t);
    const double y = t < 0.05 ? -300e-6 + 320e-6 * t / 0.05 : (t < 0.1 ? 20e-6 * (0.1 - t) / 0.05 : 0.0);
    tr.position_m[0].push_back(0.0);
    tr.position_m[1].push_back(y);
    tr.position_m[2].push_back(0.0);
    tr.position_m[3].push_back(std::min(y, 0.0));
    const double i_d = t < 0.05 ? 7.0 : 2.0, i_nd = t < 0.05 ? 5.0 : 2.0;
    tr.current_dq_a[0][0].push_back(0.0);
    tr.current_dq_a[0][1].push_back(i_d);
    tr.current_dq_a[1][0].push_back(0.0);
    tr.current_dq_a[1][1].push_back(i_nd);
    for (int e = 0; e < 2; ++e)
      for (int q = 0; q < 2; ++q) tr.current_ref_dq_a[e][q].push_back(0.0);
    tr.state.push_back(0);
  }
  rt::loop::LiftupResult result;
  result.reached_levitation = true;
  rt::loop::compute_liftup_metrics(tr, {}, req.limits, result);
  const json rows = server::app::requirements_json(req, result);
  const auto& peak = rows["peak_current_a"];
  EXPECT_DOUBLE_EQ(peak["limit"].get<double>(), 6.0 * 1.01);
  EXPECT_NE(peak["source"].get<std::string>().find("config/machine.json drive_current_limit_a"), std::string::npos);
  EXPECT_NE(peak["source"].get<std::string>().find("model 7"), std::string::npos);
  EXPECT_FALSE(peak["ends"][0]["pass"].get<bool>());
  EXPECT_TRUE(peak["ends"][1]["pass"].get<bool>());
  EXPECT_FALSE(peak["pass"].get<bool>());
  EXPECT_DOUBLE_EQ(peak["ends"][0]["value"].get<double>(), 7.0);
  EXPECT_TRUE(rows["overshoot_m"]["pass"].get<bool>());  // 20 µm < 100 µm
  EXPECT_NEAR(rows["overshoot_m"]["ends"][0]["value"].get<double>(), 20e-6, 1e-9);
  EXPECT_DOUBLE_EQ(rows["overshoot_m"]["limit"].get<double>(), rt::loop::LiftupRequirements{}.max_overshoot_m);
  EXPECT_TRUE(rows["levitation"]["pass"].get<bool>());
  EXPECT_TRUE(rows["no_trip"]["pass"].get<bool>());
  // Each failed row is in compute_liftup_metrics' failures, and nothing else failed.
  std::size_t failed_rows = 0;
  for (const char* metric : {"overshoot_m", "settling_time_s", "peak_current_a", "steady_rms_current_a", "final_error_m"}) {
    for (int e = 0; e < 2; ++e) {
      if (rows[metric]["ends"][e]["pass"].get<bool>()) continue;
      ++failed_rows;
      const std::string prefix = std::string(e == 0 ? "D " : "ND ") + metric;
      bool listed = false;
      for (const auto& f : result.failures) listed = listed || f.rfind(prefix, 0) == 0;
      EXPECT_TRUE(listed) << prefix;
    }
  }
  EXPECT_EQ(failed_rows, result.failures.size());
  EXPECT_FALSE(result.pass);
}

TEST(Auth, Sha256KnownAnswer) {
  // FIPS 180-2 example "abc".
  EXPECT_EQ(auth::sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  const auto t1 = auth::generate_token(), t2 = auth::generate_token();
  EXPECT_EQ(t1.size(), 64u);
  EXPECT_NE(t1, t2);
}

TEST(Auth, RolesAndSingleOperatorLease) {
  auto now = std::chrono::steady_clock::time_point{};
  auth::Authenticator a(60.0, [&now] { return now; });
  a.add_token({"alice", "operator", auth::sha256_hex("alice-token-000000")});
  a.add_token({"bob", "operator", auth::sha256_hex("bob-token-00000000")});
  a.add_token({"vera", "viewer", auth::sha256_hex("vera-token-0000000")});
  auto expect_status = [&](const std::string& header, http::Access access, int status) {
    http::ApiRequest r;
    if (!header.empty()) r.headers["authorization"] = header;
    try {
      a.authorize(r, access);
      EXPECT_EQ(status, 200) << header;
    } catch (const http::ApiError& e) {
      EXPECT_EQ(e.status(), status) << header << ": " << e.what();
    }
  };
  expect_status("", http::Access::viewer, 401);
  expect_status("Bearer nope", http::Access::viewer, 401);
  expect_status("Basic abc", http::Access::viewer, 401);
  expect_status("Bearer vera-token-0000000", http::Access::viewer, 200);
  expect_status("Bearer vera-token-0000000", http::Access::operator_role, 403);
  expect_status("Bearer alice-token-000000", http::Access::operator_control, 409);  // not taken
  a.take_control("alice");
  expect_status("Bearer alice-token-000000", http::Access::operator_control, 200);
  expect_status("Bearer bob-token-00000000", http::Access::operator_control, 409);
  EXPECT_THROW(a.take_control("bob"), http::ApiError);
  EXPECT_THROW(a.release_control("bob"), http::ApiError);
  now += std::chrono::seconds(61);  // lease expires without renewal
  EXPECT_FALSE(a.control_status().holder.has_value());
  EXPECT_NO_THROW(a.take_control("bob"));
  EXPECT_EQ(*a.control_status().holder, "bob");
  a.release_control("bob");
  EXPECT_FALSE(a.control_status().holder.has_value());
  EXPECT_THROW(a.add_token({"x", "admin", auth::sha256_hex("x")}), std::invalid_argument);
}

// ---- frame codec and hub ----------------------------------------------------------------------
TEST(FrameCodec, LayoutIsLittleEndianAndRoundTrips) {
  const std::vector<std::uint16_t> ids = {1, 2, 5};
  const std::vector<float> data = {1.f, 2.f, 3.f, 4.f, 5.f, 6.f};
  const auto frame = stream::encode_telemetry_frame(ids, 123456789ull, 50000, 7, data);
  ASSERT_EQ(frame.size(), 24u + 8u + 24u);
  EXPECT_EQ(static_cast<unsigned char>(frame[0]), 0x01);
  EXPECT_EQ(static_cast<unsigned char>(frame[2]), 3);  // N low byte
  EXPECT_EQ(static_cast<unsigned char>(frame[4]), 2);  // M low byte
  EXPECT_EQ(static_cast<unsigned char>(frame[8]), 123456789ull & 0xff);
  const auto d = stream::decode_telemetry_frame(frame);
  EXPECT_EQ(d.channel_ids, ids);
  EXPECT_EQ(d.samples, 2u);
  EXPECT_EQ(d.first_sample_time_ns, 123456789ull);
  EXPECT_EQ(d.period_ns, 50000u);
  EXPECT_EQ(d.sequence, 7u);
  EXPECT_EQ(d.data, data);
}

/// A client that queues into a byte-bounded buffer and never drains unless told (a stalled socket).
class BoundedClient : public stream::StreamClient {
 public:
  explicit BoundedClient(std::size_t limit) : limit_(limit) {}
  bool try_send(std::shared_ptr<const std::string> m, bool binary) override {
    std::lock_guard lock(mutex_);
    if (binary && queued_ + m->size() > limit_) return false;
    queued_ += m->size();
    (binary ? frames : texts).push_back(*m);
    return true;
  }
  std::size_t queued_bytes() const override { return queued_; }
  void drain() {
    std::lock_guard lock(mutex_);
    queued_ = 0;
  }
  std::vector<std::string> frames, texts;

 private:
  std::size_t limit_;
  std::size_t queued_ = 0;
  std::mutex mutex_;
};

std::vector<rt::telemetry::Sample> make_samples(std::size_t n) {
  std::vector<rt::telemetry::Sample> s(n);
  for (std::size_t i = 0; i < n; ++i) {
    s[i].time_s = static_cast<double>(i) * 50e-6;
    s[i].cycle = i;
    s[i].position_m[0] = static_cast<double>(i) * 1e-6;
  }
  return s;
}

TEST(StreamHub, FullRateDecimatedAndSlowClientDropsWithNotice) {
  stream::StreamHub hub({20000.0, 0.02, 1 << 20, "test"});
  auto fast = std::make_shared<BoundedClient>(64u << 20);
  auto dash = std::make_shared<BoundedClient>(64u << 20);
  auto slow = std::make_shared<BoundedClient>(8000);
  const auto id_fast = hub.on_open(fast, {"a", "viewer"});
  const auto id_dash = hub.on_open(dash, {"b", "viewer"});
  const auto id_slow = hub.on_open(slow, {"c", "viewer"});
  ASSERT_EQ(json::parse(fast->texts.at(0))["op"], "server_info");
  // position channel index from the channel table
  const auto& table = rt::telemetry::channels();
  std::string x_name;
  std::size_t x_index = 0;
  for (std::size_t i = 0; i < table.size(); ++i)
    if (table[i].offset == offsetof(rt::telemetry::Sample, position_m)) {
      x_name = table[i].name;
      x_index = i;
    }
  ASSERT_FALSE(x_name.empty());
  hub.on_message(id_fast, json({{"op", "subscribe"}, {"channels", {x_name}}, {"rate_hz", 20000}}).dump());
  hub.on_message(id_dash, json({{"op", "subscribe"}, {"channels", {x_name}}, {"rate_hz", 1000}}).dump());
  hub.on_message(id_slow, json({{"op", "subscribe"}, {"channels", "all"}, {"rate_hz", 20000}}).dump());
  EXPECT_EQ(json::parse(dash->texts.back())["decimation"], 20);
  hub.on_message(id_dash, "{\"op\":\"bogus\"}");
  EXPECT_EQ(json::parse(dash->texts.back())["op"], "error");
  hub.on_message(id_dash, "{not json");
  EXPECT_EQ(json::parse(dash->texts.back())["op"], "error");

  const auto samples = make_samples(20000);  // 1 s of loop time
  hub.publish(samples.data(), samples.size());
  // Full rate: every sample arrives, in order, no gaps.
  std::size_t total = 0;
  std::uint32_t expected_seq = 0;
  for (const auto& f : fast->frames) {
    const auto d = stream::decode_telemetry_frame(f);
    EXPECT_EQ(d.sequence, expected_seq++);
    EXPECT_EQ(d.channel_ids.at(0), x_index);
    for (std::uint32_t k = 0; k < d.samples; ++k)
      EXPECT_FLOAT_EQ(d.data[k], static_cast<float>((total + k) * 1e-6));
    total += d.samples;
  }
  EXPECT_EQ(total, 20000u);
  // Dashboard: every 20th sample.
  std::size_t dash_total = 0;
  for (const auto& f : dash->frames) {
    const auto d = stream::decode_telemetry_frame(f);
    EXPECT_EQ(d.period_ns, 1000000u);
    dash_total += d.samples;
  }
  EXPECT_EQ(dash_total, 1000u);
  // Slow client: frames beyond its 8000-byte bound dropped and reported.
  const auto totals = hub.totals();
  EXPECT_GT(totals.frames_dropped, 0u);
  bool told = false;
  for (const auto& t : slow->texts) told = told || json::parse(t)["op"] == "dropped";
  EXPECT_TRUE(told);
  EXPECT_LE(slow->queued_bytes(), 8000u + 65536u);
  hub.on_close(id_slow);
  EXPECT_EQ(hub.client_count(), 2u);
}

// ---- static files ----------------------------------------------------------------------------
TEST(StaticFiles, ServesWithTypesAndRefusesTraversal) {
  const auto root = std::filesystem::temp_directory_path() / "bc_server_static_test";
  std::filesystem::create_directories(root / "js");
  std::ofstream(root / "index.html") << "<html></html>";
  std::ofstream(root / "js" / "app.js") << "export {};";
  std::ofstream(root.parent_path() / "bc_server_secret.txt") << "secret";
  http::StaticFiles files(root);
  auto index = files.serve("/");
  ASSERT_TRUE(index);
  EXPECT_EQ(index->content_type, "text/html; charset=utf-8");
  auto js = files.serve("/js/app.js");
  ASSERT_TRUE(js);
  EXPECT_EQ(js->content_type, "text/javascript; charset=utf-8");
  EXPECT_THROW(files.serve("/../bc_server_secret.txt"), http::ApiError);
  EXPECT_FALSE(files.serve("/missing.html"));
  std::string path;
  std::map<std::string, std::string> query;
  http::split_target("/api/runs?kind=liftup&x=a%20b", path, query);
  EXPECT_EQ(path, "/api/runs");
  EXPECT_EQ(query["x"], "a b");
  EXPECT_THROW(http::url_decode("%zz", false), http::ApiError);
  EXPECT_THROW(http::url_decode("a%00b", false), http::ApiError);
  std::filesystem::remove_all(root);
}

// ---- WebSocket handshake ------------------------------------------------------------------
TEST(WebsocketHandshake, MalformedHandshakesAreProblemsNamingTheHeader) {
  http::ApiRequest up;
  up.method = "GET";
  up.path = "/api/stream";
  up.headers = {{"host", "127.0.0.1:8080"}, {"sec-websocket-version", "13"},
                {"sec-websocket-key", "dGhlIHNhbXBsZSBub25jZQ=="}};  // RFC 6455's example key
  EXPECT_FALSE(http::websocket_handshake_problem(up, 11));
  auto problem_of = [&](const http::ApiRequest& r, unsigned version = 11) {
    const auto p = http::websocket_handshake_problem(r, version);
    EXPECT_TRUE(p);
    return p ? *p : http::ApiResponse{};
  };
  EXPECT_EQ(problem_of(up, 10).status, 400);
  auto no_key = up;
  no_key.headers.erase("sec-websocket-key");
  auto p = problem_of(no_key);
  EXPECT_EQ(p.status, 400);
  EXPECT_EQ(p.content_type, "application/problem+json");
  EXPECT_EQ(nlohmann::json::parse(p.body)["field"], "Sec-WebSocket-Key");
  auto v8 = up;
  v8.headers["sec-websocket-version"] = "8";
  p = problem_of(v8);
  EXPECT_EQ(p.status, 426);
  ASSERT_EQ(p.headers.size(), 1u);
  EXPECT_EQ(p.headers[0].first, "Sec-WebSocket-Version");
  EXPECT_EQ(p.headers[0].second, "13");
  for (const char* key : {"AAAA", "dGhlIHNhbXBsZSBub25jZQ=", "dGhlIHNhbXBsZSBub25jZR==", "dGhlIHNhbXBsZSBub25j*Q=="}) {
    auto bad = up;
    bad.headers["sec-websocket-key"] = key;
    EXPECT_EQ(problem_of(bad).status, 400) << key;
  }
  auto long_key = up;
  long_key.headers["sec-websocket-key"] = std::string(300, 'A');
  p = problem_of(long_key);
  EXPECT_EQ(p.status, 400);
  EXPECT_LT(p.body.size(), 600u);  // the key is not echoed
}

// ---- job pool ---------------------------------------------------------------------------------
TEST(JobPool, RunsOffThreadBoundedQueueAndRecordsFailures) {
  jobs::JobPool pool({.workers = 1, .queue_limit = 2});
  std::mutex m;
  std::condition_variable cv;
  bool release = false;
  auto blocker = [&] {
    std::unique_lock lock(m);
    cv.wait(lock, [&] { return release; });
  };
  ASSERT_TRUE(pool.submit("a", "t", blocker));
  // Wait until the first job runs so the queue holds only what we add next.
  for (int i = 0; i < 1000 && pool.list().back().status != jobs::JobState::running; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_TRUE(pool.submit("b", "t", [] {}));
  const auto failing = pool.submit("c", "t", [] { throw std::runtime_error("boom"); });
  ASSERT_TRUE(failing);
  EXPECT_FALSE(pool.submit("d", "t", [] {}));  // queue of 2 is full
  {
    std::lock_guard lock(m);
    release = true;
  }
  cv.notify_all();
  pool.shutdown();
  const auto c = pool.get(*failing);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->status, jobs::JobState::failed);
  EXPECT_EQ(c->detail, "boom");
}

TEST(JobPool, CancelsQueuedAndRunningJobsAndStopsOneAtItsTimeLimit) {
  jobs::JobPool pool({.workers = 1, .queue_limit = 4, .time_limit = std::chrono::milliseconds(300)});
  std::atomic<bool> started{false};
  // A job that checks for a stop between steps, as the step IV simulation does every 1000 cycles.
  auto steps = [&started] {
    started = true;
    for (int k = 0; k < 200'000; ++k) {
      jobs::JobPool::check_stop();
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
  };
  const auto running = pool.submit("running", "op", steps);
  const auto queued = pool.submit("queued", "op", [] { jobs::JobPool::check_stop(); });
  ASSERT_TRUE(running && queued);
  while (!started) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const auto q = pool.cancel(*queued, "alice");
  ASSERT_TRUE(q);
  EXPECT_EQ(q->status, jobs::JobState::cancelled);
  const auto r = pool.cancel(*running, "alice");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, jobs::JobState::cancelling);
  EXPECT_FALSE(pool.cancel(999, "alice"));
  const auto limited = pool.submit("limited", "op", steps);  // 20 s of steps, limit 0.3 s
  ASSERT_TRUE(limited);
  pool.shutdown();
  EXPECT_EQ(pool.get(*running)->status, jobs::JobState::cancelled);
  EXPECT_NE(pool.get(*running)->detail.find("cancelled by 'alice'"), std::string::npos) << pool.get(*running)->detail;
  EXPECT_EQ(pool.get(*queued)->status, jobs::JobState::cancelled);
  EXPECT_EQ(pool.get(*limited)->status, jobs::JobState::failed);
  EXPECT_NE(pool.get(*limited)->detail.find("time limit of 0.3"), std::string::npos) << pool.get(*limited)->detail;
  EXPECT_FALSE(jobs::JobPool::stop_requested());  // outside a job
  EXPECT_NO_THROW(jobs::JobPool::check_stop());
}

}  // namespace
