#include "server/feed/messages.hpp"

#include "common/util/time.hpp"
#include "server/api/views.hpp"

namespace paxsense::server::feed {

using nlohmann::json;

json car(ApiContext& ctx, const CarRow& c) {
  json j = car_view(ctx, c, false);
  j.erase("latest_summary");
  j.erase("calibration");
  return j;
}

json train(ApiContext& ctx, const TrainRow& t) {
  json cars = json::array();
  for (const auto& id : t.cars)
    if (auto c = ctx.store.car(id)) cars.push_back(car(ctx, *c));
  const auto line = ctx.store.line_of_train(t.train_id);
  return {{"train_id", t.train_id}, {"line_id", line ? json(*line) : json(nullptr)}, {"updated", format_iso8601_ms(t.updated_ms)}, {"cars", cars}};
}

json envelope(const std::string& type) {
  return {{"type", type}, {"version", kVersion}, {"server_time", format_iso8601_ms(utc_now_ms())}};
}

json snapshot(ApiContext& ctx, const json& selection, const std::vector<std::string>& trains, bool all) {
  json j = envelope("snapshot");
  j["selection"] = selection;
  json arr = json::array();
  for (const auto& id : trains)
    if (auto t = ctx.store.train(id)) arr.push_back(train(ctx, *t));
  j["trains"] = arr;
  if (all) {
    json loose = json::array();
    for (const auto& c : ctx.store.cars())
      if (!c.train_id && !c.retired_ms) loose.push_back(car(ctx, c));
    j["cars_without_train"] = loose;
  }
  return j;
}

json car_update(ApiContext& ctx, const CarRow& c) {
  json j = envelope("car");
  j["car"] = car(ctx, c);
  return j;
}

json train_update(ApiContext& ctx, const TrainRow& t) {
  json j = envelope("train");
  j["train"] = train(ctx, t);
  return j;
}

json train_removed(const std::string& train_id) {
  json j = envelope("train_removed");
  j["train_id"] = train_id;
  return j;
}

json heartbeat() { return envelope("heartbeat"); }

json error(const std::string& code, const std::string& message) {
  json j = envelope("error");
  j["code"] = code;
  j["message"] = message;
  return j;
}

}  // namespace paxsense::server::feed
