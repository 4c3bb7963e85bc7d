#pragma once
/// @file
/// The commissioning report (docs/report.md): one document per machine, assembled from stored
/// records only. commissioning_report() gathers the data (the JSON answer of
/// GET /api/reports/commissioning?format=json); commissioning_report_html() renders exactly that
/// data as a self-contained, printable HTML document, so the two forms cannot disagree.
///
/// A section whose record is missing is {"missing": true, "reason": "..."}; nothing is filled in.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/app/app_context.hpp"

namespace server::app {

/// The run kinds the report has a section for, in the order of the document.
inline constexpr const char* kReportRunKinds[] = {"liftup_sim", "liftup", "identification", "rotation"};

struct ReportSelection {
  std::optional<std::int64_t> model_id;    ///< default: the current model
  std::optional<std::int64_t> gainset_id;  ///< default: the active gain set
  /// Runs that replace the latest run of their kind (at most one per kind of kReportRunKinds).
  std::vector<std::int64_t> run_ids;
};

/// The report's content. Throws NotFound (field model_id, gainset_id or runs) for an unknown id and
/// FieldError (field runs) for a run of a kind the report has no section for or two of one kind.
nlohmann::json commissioning_report(const AppContext& ctx, const ReportSelection& selection,
                                    std::int64_t generated_ns);

/// The HTML document of a report produced by commissioning_report(): inline CSS and SVG, no
/// external resources, A4 page rules. Every figure is the JSON number's own text.
std::string commissioning_report_html(const nlohmann::json& report);

/// Reads `path` and appends its size and SHA-256 to ctx.config_files under `role`; a file that
/// cannot be read is not added (returns false).
bool record_config_file(AppContext& ctx, const std::string& role, const std::string& path);

}  // namespace server::app
