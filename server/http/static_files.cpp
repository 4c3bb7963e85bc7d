#include "server/http/static_files.hpp"

#include <fstream>
#include <sstream>

#include "server/http/problem.hpp"

namespace server::http {

std::string content_type_for(const std::string& filename) {
  const auto dot = filename.rfind('.');
  const std::string ext = dot == std::string::npos ? "" : filename.substr(dot + 1);
  if (ext == "html" || ext == "htm") return "text/html; charset=utf-8";
  if (ext == "js" || ext == "mjs") return "text/javascript; charset=utf-8";
  if (ext == "css") return "text/css; charset=utf-8";
  if (ext == "json" || ext == "map") return "application/json";
  if (ext == "svg") return "image/svg+xml";
  if (ext == "png") return "image/png";
  if (ext == "jpg" || ext == "jpeg") return "image/jpeg";
  if (ext == "ico") return "image/x-icon";
  if (ext == "woff2") return "font/woff2";
  if (ext == "woff") return "font/woff";
  if (ext == "txt" || ext == "md") return "text/plain; charset=utf-8";
  if (ext == "wasm") return "application/wasm";
  return "application/octet-stream";
}

StaticFiles::StaticFiles(std::filesystem::path root) : root_(std::move(root)) {
  std::error_code ec;
  auto canonical = std::filesystem::weakly_canonical(root_, ec);
  if (!ec) root_ = canonical;
}

std::optional<ApiResponse> StaticFiles::serve(const std::string& decoded_path) const {
  if (decoded_path.empty() || decoded_path.front() != '/') return std::nullopt;
  std::string relative = decoded_path.substr(1);
  std::stringstream segments(relative);
  std::string segment;
  while (std::getline(segments, segment, '/')) {
    if (segment == ".." || segment.find('\\') != std::string::npos)
      throw ApiError(400, "path must not leave the web root: '" + decoded_path + "'");
  }
  if (relative.empty() || relative.back() == '/') relative += "index.html";
  std::error_code ec;
  auto file = std::filesystem::weakly_canonical(root_ / relative, ec);
  if (ec) return std::nullopt;
  // Symlinks resolved by canonicalisation must still point inside the root.
  const auto root_str = root_.string() + "/";
  if (file.string().rfind(root_str, 0) != 0) return std::nullopt;
  if (std::filesystem::is_directory(file, ec)) file /= "index.html";
  if (!std::filesystem::is_regular_file(file, ec)) return std::nullopt;
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream content;
  content << in.rdbuf();
  ApiResponse r;
  r.status = 200;
  r.content_type = content_type_for(file.filename().string());
  r.body = content.str();
  r.headers.emplace_back("Cache-Control", "no-cache");
  r.headers.emplace_back("X-Content-Type-Options", "nosniff");
  return r;
}

std::string url_decode(const std::string& text, bool plus_is_space) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '%') {
      auto hex = [&](char h) -> int {
        if (h >= '0' && h <= '9') return h - '0';
        if (h >= 'a' && h <= 'f') return h - 'a' + 10;
        if (h >= 'A' && h <= 'F') return h - 'A' + 10;
        return -1;
      };
      if (i + 2 >= text.size() || hex(text[i + 1]) < 0 || hex(text[i + 2]) < 0)
        throw ApiError(400, "bad percent-escape in URL");
      const char decoded = static_cast<char>(hex(text[i + 1]) * 16 + hex(text[i + 2]));
      if (decoded == '\0') throw ApiError(400, "NUL byte in URL");
      out.push_back(decoded);
      i += 2;
    } else if (c == '+' && plus_is_space) {
      out.push_back(' ');
    } else {
      out.push_back(c);
    }
  }
  return out;
}

void split_target(const std::string& target, std::string& path,
                  std::map<std::string, std::string>& query) {
  const auto q = target.find('?');
  path = url_decode(target.substr(0, q), false);
  query.clear();
  if (q == std::string::npos) return;
  std::stringstream pairs(target.substr(q + 1));
  std::string pair;
  while (std::getline(pairs, pair, '&')) {
    if (pair.empty()) continue;
    const auto eq = pair.find('=');
    const std::string key = url_decode(pair.substr(0, eq), true);
    const std::string value = eq == std::string::npos ? "" : url_decode(pair.substr(eq + 1), true);
    query[key] = value;
  }
}

}  // namespace server::http
