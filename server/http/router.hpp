#pragma once
// Routes requests by method and path pattern to handlers.
//
// Patterns are literal segments and {name} parameters: "/api/v1/cars/{car_id}". A path that
// matches a pattern but not its method gives 405 with Allow; no match gives 404 (JSON error).
// Handlers are called on the server's I/O threads and must be thread-safe; an exception that
// escapes a handler becomes the error mapper's response when it gives one (a full disk is the
// client's 503, not a server fault), else a 500 with a generic message (the detail goes to the
// log only).

#include <cstddef>
#include <exception>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/http/message.hpp"

namespace paxsense::server {

using Handler = std::function<Response(Request&)>;
// A response for an exception a handler let escape, or nullopt for the generic 500.
using ErrorMapper = std::function<std::optional<Response>(const Request&, const std::exception&)>;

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
  void set_error_mapper(ErrorMapper m) { error_mapper_ = std::move(m); }

  Response dispatch(Request& req) const;
  // Largest body the route for this method and path accepts (0 when none matches).
  std::size_t body_limit(const std::string& method, const std::string& path) const;
  const std::vector<Route>& routes() const { return routes_; }

 private:
  const Route* match(const std::string& method, const std::string& path, Request* req, bool* path_matched) const;
  std::vector<Route> routes_;
  std::vector<std::vector<std::string_view>> segments_;  // each route's pattern split, made by add()
  Handler fallback_;
  ErrorMapper error_mapper_;
};

}  // namespace paxsense::server
