#include "server/http/router.hpp"

#include "common/util/log_line.hpp"

namespace paxsense::server {
namespace {

std::vector<std::string> split_path(const std::string& p) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < p.size()) {
    if (p[i] == '/') {
      ++i;
      continue;
    }
    const auto j = p.find('/', i);
    out.push_back(p.substr(i, j == std::string::npos ? std::string::npos : j - i));
    if (j == std::string::npos) break;
    i = j;
  }
  return out;
}

bool match_pattern(const std::string& pattern, const std::string& path, std::map<std::string, std::string>* params) {
  const auto ps = split_path(pattern), xs = split_path(path);
  if (ps.size() != xs.size()) return false;
  std::map<std::string, std::string> got;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (ps[i].size() > 2 && ps[i].front() == '{' && ps[i].back() == '}') {
      if (xs[i].empty()) return false;
      got[ps[i].substr(1, ps[i].size() - 2)] = xs[i];
    } else if (ps[i] != xs[i]) {
      return false;
    }
  }
  if (params) *params = std::move(got);
  return true;
}

}  // namespace

void Router::add(std::string method, std::string pattern, Handler h, std::size_t body_limit) {
  routes_.push_back({std::move(method), std::move(pattern), std::move(h), body_limit});
}

const Route* Router::match(const std::string& method, const std::string& path, Request* req, bool* path_matched) const {
  *path_matched = false;
  for (const auto& r : routes_) {
    std::map<std::string, std::string> params;
    if (!match_pattern(r.pattern, path, &params)) continue;
    *path_matched = true;
    if (r.method == method || (method == "HEAD" && r.method == "GET")) {
      if (req) req->params = std::move(params);
      return &r;
    }
  }
  return nullptr;
}

std::size_t Router::body_limit(const std::string& method, const std::string& path) const {
  bool pm = false;
  const Route* r = match(method, path, nullptr, &pm);
  return r ? r->body_limit : 0;
}

Response Router::dispatch(Request& req) const {
  bool path_matched = false;
  const Route* r = match(req.method, req.path, &req, &path_matched);
  try {
    if (r) {
      req.route = r->pattern;
      return r->handler(req);
    }
    if (path_matched) {
      std::string allow;
      for (const auto& x : routes_)
        if (match_pattern(x.pattern, req.path, nullptr)) allow += (allow.empty() ? "" : ", ") + x.method;
      req.route = "(method-not-allowed)";
      Response res = error_response(405, "method_not_allowed", "method " + req.method + " not allowed on " + req.path);
      res.headers["Allow"] = allow;
      return res;
    }
    if (fallback_ && (req.method == "GET" || req.method == "HEAD") && req.path.rfind("/api/", 0) != 0) {
      req.route = "(static)";
      return fallback_(req);
    }
    req.route = "(not-found)";
    return error_response(404, "not_found", "no such resource: " + req.path);
  } catch (const std::exception& e) {
    if (error_mapper_)
      if (auto mapped = error_mapper_(req, e)) return *mapped;
    LogLine() << "error: handler for " << req.method << " " << req.path << " failed: " << e.what();
    return error_response(500, "internal", "internal server error");
  }
}

}  // namespace paxsense::server
