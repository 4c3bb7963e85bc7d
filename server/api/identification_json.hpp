#pragma once
/// @file
/// Step VI as JSON (docs/api.md has every shape): a job's progress and live FRF, stored runs, and
/// the stream messages ident_progress / ident_point / ident_done (StreamIdentificationAnnouncer).
/// The request body is read by identification_request.hpp.

#include <cstdint>

#include <nlohmann/json.hpp>

#include "server/app/identification_job.hpp"
#include "server/app/identification_service.hpp"

namespace server::stream {
class StreamHub;
}

namespace server::api {

/// GET /api/identifications/{run_id} of a job: status, phase, fraction, times, records, current point.
nlohmann::json progress_json(const app::JobProgress& progress);
/// The 202 body of POST /api/identifications.
nlohmann::json start_json(const app::IdentificationStart& start);
/// GET /api/runs/{id}/frf while the job runs: its live points (no estimate yet).
nlohmann::json live_frf_json(const app::IdentificationJob& job);
/// GET /api/runs/{id}/frf of a stored identification run. NotFound unless one.
nlohmann::json stored_frf_json(const app::AppContext& ctx, std::int64_t run_id);
/// GET /api/identifications/{run_id} of a stored run: its stored final progress.
nlohmann::json stored_progress_json(const app::AppContext& ctx, std::int64_t run_id);

/// The stream messages of a job, broadcast to every client.
class StreamIdentificationAnnouncer final : public app::IdentificationAnnouncer {
 public:
  explicit StreamIdentificationAnnouncer(stream::StreamHub& hub) : hub_(hub) {}
  void progress(const app::JobProgress& progress) override;
  void point(std::int64_t run_id, const rt::excite::PointRecord& record, std::uint32_t index) override;
  void done(std::int64_t run_id, app::JobStatus status, const std::string& detail, const nlohmann::json& metrics) override;
  nlohmann::json progress_document(const app::JobProgress& progress) const override;

 private:
  stream::StreamHub& hub_;
};

}  // namespace server::api
