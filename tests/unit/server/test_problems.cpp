// The one mapping of what a handler throws to an RFC 9457 problem (server/api/problems.cpp), as
// docs/architecture.md and docs/server.md state it: status, field and content type per error kind.
#include <exception>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "config/loader/machine_config.hpp"
#include "db/errors.hpp"
#include "rt/design/design_error.hpp"
#include "server/api/problems.hpp"
#include "server/app/errors.hpp"
#include "server/http/problem.hpp"
#include "server/jobs/job_pool.hpp"

namespace {

using nlohmann::json;

struct Problem {
  int status;
  json body;
  std::string content_type;
};

template <class E>
Problem map(const E& error) {
  const auto r = server::api::problem_for(std::make_exception_ptr(error), "/api/x");
  return {r.status, json::parse(r.body), r.content_type};
}

void expect(const Problem& p, int status, const std::string& field) {
  EXPECT_EQ(p.status, status);
  EXPECT_EQ(p.content_type, "application/problem+json");
  EXPECT_EQ(p.body.at("status"), status);
  EXPECT_EQ(p.body.at("instance"), "/api/x");
  if (field.empty())
    EXPECT_FALSE(p.body.contains("field")) << p.body.dump();
  else
    EXPECT_EQ(p.body.value("field", ""), field) << p.body.dump();
}

}  // namespace

TEST(Problems, DomainErrorsMapToTheirStatusAndField) {
  using namespace server::app;
  const auto invalid = map(FieldError("speed_rpm", "7000", "is above the maximum speed 6000 r/min"));
  expect(invalid, 422, "speed_rpm");
  EXPECT_EQ(invalid.body["detail"], "field 'speed_rpm' = 7000 is above the maximum speed 6000 r/min");
  const auto malformed = map(FieldError("K", "", "must be a non-empty array of rows", FieldError::Kind::malformed));
  expect(malformed, 400, "K");
  EXPECT_EQ(malformed.body["detail"], "field 'K' must be a non-empty array of rows");
  expect(map(NotFound("no run 7", "identification_run_id")), 404, "identification_run_id");
  expect(map(NotFound("run 7 is a liftup run, not an identification")), 404, "");
  expect(map(Busy("identification run 3 is still running (one at a time)")), 409, "");
  expect(map(WrongState("lift-up only from landed (rig is tripped)")), 409, "");
  expect(map(Rejected("model fit failed: singular", "identification_run_id")), 422, "identification_run_id");
  expect(map(Unavailable("no rig is running")), 503, "");
  EXPECT_EQ(map(WrongState("lift-up only from landed (rig is tripped)")).body["detail"],
            "lift-up only from landed (rig is tripped)");
}

TEST(Problems, RtConfigAndStorageErrorsKeepTheirMapping) {
  expect(map(rt::design::DesignError(rt::design::DesignErrorCode::invalid_input, "m_n", "= -1: must be > 0")), 422,
         "m_n");
  expect(map(cfg::ConfigError("rotor.mass_kg", "machine.json: rotor.mass_kg: = -1: must be > 0")), 422, "rotor.mass_kg");
  expect(map(db::NotFound("no gain set 9")), 404, "");
  expect(map(db::Conflict("model 2 is in use")), 409, "");
  const auto full = map(db::StorageError("database or disk is full"));
  expect(full, 503, "");
  EXPECT_NE(full.body["detail"].get<std::string>().find("disk is full"), std::string::npos);
}

TEST(Problems, TheHttpLayersOwnErrorsFallThrough) {
  expect(map(server::http::ApiError(413, "body too large")), 413, "");
  expect(map(server::http::ApiError(400, "field 'x' must be a number", "x")), 400, "x");
  expect(map(std::invalid_argument("latency_cycles = 0: the loop has at least 1")), 422, "");
  expect(map(std::runtime_error("something unexpected")), 500, "");
  const auto parse = []() -> Problem {
    try {
      [[maybe_unused]] const json incomplete = json::parse("{\"x\":");  // throws parse_error
    } catch (...) {
      const auto r = server::api::problem_for(std::current_exception(), "/api/x");
      return {r.status, json::parse(r.body), r.content_type};
    }
    return {0, {}, ""};
  }();
  expect(parse, 400, "");
}

TEST(Problems, ACommandTheLoopDidNotTakeIs504WithTheRigStateAndAStoppedJobSaysWhy) {
  const auto not_taken = map(server::app::NotTaken("land not applied: the loop did not take the command", "levitating"));
  expect(not_taken, 504, "");
  EXPECT_EQ(not_taken.body["title"], "Gateway Timeout");
  EXPECT_EQ(not_taken.body["state"], "levitating");
  using server::jobs::JobStopped;
  const auto cancelled = map(JobStopped(JobStopped::Why::cancelled, "job 3 was cancelled by 'alice'"));
  expect(cancelled, 409, "");
  EXPECT_EQ(cancelled.body["detail"], "job 3 was cancelled by 'alice'");
  expect(map(JobStopped(JobStopped::Why::time_limit, "job 4 ran past its time limit of 60 s")), 504, "");
  // Extension members never replace the standard ones.
  const auto r = server::http::problem_response(504, "d", "", "/api/x", {{"status", 200}, {"type", "x"}, {"state", "landed"}});
  const auto body = json::parse(r.body);
  EXPECT_EQ(body["status"], 504);
  EXPECT_EQ(body["type"], "about:blank");
  EXPECT_EQ(body["state"], "landed");
}
