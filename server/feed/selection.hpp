#pragma once
// What a feed client watches: some trains, a line's trains, or the whole fleet. Parsed from the
// upgrade request's query (?train=T1,T2 | ?line=L[&next=N] | ?all=1) or from a subscribe
// message ({"type":"subscribe","trains":[…]} | {"line":…,"next":N} | {"all":true}).
// A line is resolved to its trains (in the line's order) when the client subscribes.

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/store/store.hpp"

namespace paxsense::server {

struct Selection {
  bool all = false;
  std::vector<std::string> trains;
  nlohmann::json describe;  // echoed in the snapshot
};

struct SelectionError {
  int status = 400;  // 400 bad request, 404 unknown train or line
  std::string code, message;
};

// On success fills *out and returns true; otherwise *err. An empty query/message selects
// nothing: *none is set (the client must send a subscribe message).
bool selection_from_query(Store& store, const std::map<std::string, std::string>& query, Selection* out, SelectionError* err, bool* none);
bool selection_from_message(Store& store, const nlohmann::json& msg, Selection* out, SelectionError* err);

}  // namespace paxsense::server
