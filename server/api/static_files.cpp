// The web pages: GET / and files under --web-root (no directory listing, no path escapes).
#include <filesystem>
#include <fstream>
#include <sstream>

#include "server/api/api.hpp"

namespace paxsense::server {

namespace {
std::string content_type_for(const std::string& ext) {
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".png") return "image/png";
  if (ext == ".json") return "application/json";
  if (ext == ".ico") return "image/x-icon";
  return "application/octet-stream";
}
}  // namespace

void add_static_routes(Router& r, ApiContext& ctx) {
  r.set_fallback([&ctx](Request& req) {
    namespace fs = std::filesystem;
    if (ctx.options.web_root.empty()) return error_response(404, "not_found", "no web pages configured");
    std::string rel = req.path;
    if (rel.find("..") != std::string::npos || rel.find('\0') != std::string::npos)
      return error_response(404, "not_found", "no such page");
    if (rel.empty() || rel.back() == '/') rel += "index.html";
    fs::path p = fs::path(ctx.options.web_root) / rel.substr(1);
    if (!fs::path(rel).has_extension()) p += ".html";  // "/signage" → signage.html
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) return error_response(404, "not_found", "no such page: " + req.path);
    std::ifstream f(p, std::ios::binary);
    std::ostringstream ss;
    ss << f.rdbuf();
    Response res;
    res.content_type = content_type_for(p.extension().string());
    res.body = ss.str();
    res.headers["Cache-Control"] = "no-cache";
    res.headers["X-Content-Type-Options"] = "nosniff";
    return res;
  });
}

}  // namespace paxsense::server
