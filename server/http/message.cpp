#include "server/http/message.hpp"

#include <nlohmann/json.hpp>

namespace paxsense::server {

Response json_response(int status, const nlohmann::json& body) {
  Response r;
  r.status = status;
  // Invalid UTF-8 (an id echoed from a malformed path) is replaced, never a throw and a 500.
  r.body = body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return r;
}

Response error_response(int status, std::string_view code, std::string_view message) {
  return json_response(status, {{"error", {{"code", code}, {"message", message}}}});
}

namespace {
int hexval(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}
bool decode(std::string_view in, std::string* out, bool plus_is_space) {
  out->clear();
  for (std::size_t i = 0; i < in.size(); ++i) {
    char c = in[i];
    if (c == '%') {
      if (i + 2 >= in.size()) return false;
      const int h = hexval(in[i + 1]), l = hexval(in[i + 2]);
      if (h < 0 || l < 0) return false;
      out->push_back(static_cast<char>(h * 16 + l));
      i += 2;
    } else if (c == '+' && plus_is_space) {
      out->push_back(' ');
    } else {
      out->push_back(c);
    }
  }
  return true;
}
}  // namespace

bool parse_target(const std::string& target, std::string* path, std::map<std::string, std::string>* query) {
  const auto q = target.find('?');
  if (!decode(std::string_view(target).substr(0, q), path, false)) return false;
  query->clear();
  if (q == std::string::npos) return true;
  std::string_view rest = std::string_view(target).substr(q + 1);
  while (!rest.empty()) {
    const auto amp = rest.find('&');
    std::string_view pair = rest.substr(0, amp);
    rest = amp == std::string_view::npos ? std::string_view() : rest.substr(amp + 1);
    if (pair.empty()) continue;
    const auto eq = pair.find('=');
    std::string k, v;
    if (!decode(pair.substr(0, eq), &k, true)) return false;
    if (eq != std::string_view::npos && !decode(pair.substr(eq + 1), &v, true)) return false;
    (*query)[k] = v;
  }
  return true;
}

}  // namespace paxsense::server
