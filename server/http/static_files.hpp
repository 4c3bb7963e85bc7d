#pragma once
/// @file
/// Serves the browser UI from a web root directory: content types by extension, "/" → index.html,
/// and no way out of the root (".." segments, NUL bytes and symlinks leaving the root are refused).

#include <filesystem>
#include <optional>
#include <string>

#include "server/http/api_types.hpp"

namespace server::http {

/// Content type for a file name by its extension ("application/octet-stream" when unknown).
std::string content_type_for(const std::string& filename);

class StaticFiles {
 public:
  explicit StaticFiles(std::filesystem::path root);
  /// The file response for a decoded request path, or std::nullopt when the path is not a file
  /// inside the root. Throws ApiError 400 for traversal attempts.
  std::optional<ApiResponse> serve(const std::string& decoded_path) const;
  const std::filesystem::path& root() const { return root_; }

 private:
  std::filesystem::path root_;
};

/// Percent-decoding of a URL component ('+' → ' ' only when `plus_is_space`). Throws ApiError 400
/// on a bad escape or an embedded NUL.
std::string url_decode(const std::string& text, bool plus_is_space);

/// Splits "path?query" into the decoded path and decoded query parameters.
void split_target(const std::string& target, std::string& path,
                  std::map<std::string, std::string>& query);

}  // namespace server::http
