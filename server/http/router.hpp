#pragma once
// Routes requests by method and path pattern to handlers.
//
// Patterns are literal segments and {name} parameters: "/api/v1/cars/{car_id}". A path that
// matches a pattern but not its method gives 405 with Allow; no match gives 404 (JSON error).
// Handlers are called on the server's I/O threads and must be thread-safe; an exception that
// escapes a handler becomes a 500 with a generic message (the detail goes to the log only).

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "server/http/message.hpp"

namespace paxsense::server {

using Handler = std::function<Response(Request&)>;

struct Route {
  std::string method;
  std::string pattern;
  Handler handler;
  std::size_t body_limit = 16 * 1024;  // bytes accepted in the request body
};

class Router {
 public:
  void add(std::string method, std::string pattern, Handler h, std::size_t body_limit = 16 * 1024);
  // Fallback for GET/HEAD paths no route matches (static files).
  void set_fallback(Handler h) { fallback_ = std::move(h); }

  Response dispatch(Request& req) const;
  // Largest body the route for this method and path accepts (0 when none matches).
  std::size_t body_limit(const std::string& method, const std::string& path) const;
  const std::vector<Route>& routes() const { return routes_; }

 private:
  const Route* match(const std::string& method, const std::string& path, Request* req, bool* path_matched) const;
  std::vector<Route> routes_;
  Handler fallback_;
};

}  // namespace paxsense::server
