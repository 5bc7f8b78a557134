#include "server/http/router.hpp"

#include "common/util/log_line.hpp"

namespace paxsense::server {
namespace {

// A path's segments, as views into it (empty segments skipped: "/a//b/" is a, b).
void split_path(std::string_view p, std::vector<std::string_view>* out) {
  out->clear();
  std::size_t i = 0;
  while (i < p.size()) {
    if (p[i] == '/') {
      ++i;
      continue;
    }
    const auto j = p.find('/', i);
    out->push_back(p.substr(i, j == std::string_view::npos ? std::string_view::npos : j - i));
    if (j == std::string_view::npos) break;
    i = j;
  }
}

bool is_param(std::string_view seg) { return seg.size() > 2 && seg.front() == '{' && seg.back() == '}'; }

// Whether the path's segments xs match the pattern's ps; the parameters' values into *params
// (only on a match, and only when params is given).
bool match_segments(const std::vector<std::string_view>& ps, const std::vector<std::string_view>& xs,
                    std::map<std::string, std::string>* params) {
  if (ps.size() != xs.size()) return false;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (is_param(ps[i])) {
      if (xs[i].empty()) return false;
    } else if (ps[i] != xs[i]) {
      return false;
    }
  }
  if (params) {
    params->clear();
    for (std::size_t i = 0; i < ps.size(); ++i)
      if (is_param(ps[i])) (*params)[std::string(ps[i].substr(1, ps[i].size() - 2))] = std::string(xs[i]);
  }
  return true;
}

}  // namespace

void Router::add(std::string method, std::string pattern, Handler h, std::size_t body_limit) {
  routes_.push_back({std::move(method), std::move(pattern), std::move(h), body_limit});
  segments_.clear();  // views into the patterns, which may have moved with the vector
  for (const Route& r : routes_) {
    segments_.emplace_back();
    split_path(r.pattern, &segments_.back());
  }
}

const Route* Router::match(const std::string& method, const std::string& path, Request* req, bool* path_matched) const {
  *path_matched = false;
  thread_local std::vector<std::string_view> xs;
  split_path(path, &xs);
  for (std::size_t k = 0; k < routes_.size(); ++k) {
    const Route& r = routes_[k];
    if (!match_segments(segments_[k], xs, nullptr)) continue;
    *path_matched = true;
    if (r.method == method || (method == "HEAD" && r.method == "GET")) {
      if (req) match_segments(segments_[k], xs, &req->params);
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
      std::vector<std::string_view> xs;
      split_path(req.path, &xs);
      for (std::size_t k = 0; k < routes_.size(); ++k)
        if (match_segments(segments_[k], xs, nullptr)) allow += (allow.empty() ? "" : ", ") + routes_[k].method;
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
