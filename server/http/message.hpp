#pragma once
// Transport-neutral HTTP request and response as the handlers see them. Boost.Beast stays in
// http_server.cpp; handlers and tests use only these plain structs.

#include <map>
#include <string>
#include <string_view>

#include <nlohmann/json_fwd.hpp>

namespace paxsense::server {

struct Request {
  std::string method;        // "GET", "POST", …
  std::string target;        // as received, with query
  std::string path;          // decoded path without query
  std::map<std::string, std::string> query;    // decoded query parameters
  std::map<std::string, std::string> headers;  // lowercase names
  std::string body;
  std::string remote_address;
  std::map<std::string, std::string> params;   // path parameters, filled by the router
  std::string route;          // route pattern that matched, for metrics and logs
  // Who made the request: the API key id or device id its credential authenticated as (set by
  // authentication, which sees the request as const), for the access log; empty when none did.
  mutable std::string principal;

  std::string header(const std::string& lower_name) const {
    auto it = headers.find(lower_name);
    return it == headers.end() ? std::string() : it->second;
  }
};

struct Response {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::map<std::string, std::string> headers;
};

Response json_response(int status, const nlohmann::json& body);
// {"error":{"code":code,"message":message}} with the given status.
Response error_response(int status, std::string_view code, std::string_view message);

// Splits a target into a decoded path and query map. False when percent-encoding is malformed.
bool parse_target(const std::string& target, std::string* path, std::map<std::string, std::string>* query);

}  // namespace paxsense::server
