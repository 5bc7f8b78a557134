#include "server/gtfs/vehicle_positions.hpp"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "common/estimate/occupancy.hpp"
#include "common/vehicle/car_class.hpp"
#include "gtfs-realtime.pb.h"

namespace paxsense::server {

namespace rt = transit_realtime;

namespace {
rt::VehiclePosition::OccupancyStatus to_rt(estimate::OccupancyStatus s) {
  return static_cast<rt::VehiclePosition::OccupancyStatus>(static_cast<int>(s));
}
rt::VehiclePosition::OccupancyStatus status_named(const std::string& name) {
  rt::VehiclePosition::OccupancyStatus s;
  return rt::VehiclePosition::OccupancyStatus_Parse(name, &s) ? s : rt::VehiclePosition::NO_DATA_AVAILABLE;
}
}  // namespace

VehiclePositionsFeed vehicle_positions(Store& store, std::int64_t now_ms, std::int64_t stale_after_ms) {
  rt::FeedMessage msg;
  auto* h = msg.mutable_header();
  h->set_gtfs_realtime_version("2.0");
  h->set_incrementality(rt::FeedHeader::FULL_DATASET);
  h->set_timestamp(static_cast<std::uint64_t>(now_ms / 1000));
  std::int64_t last = 0;
  std::map<std::string, std::pair<int, int>> capacity;  // class → (seated, standing)
  for (const TrainRow& t : store.trains()) {
    last = std::max(last, t.updated_ms);
    auto* vp = msg.add_entity();
    vp->set_id(t.train_id);
    auto* v = vp->mutable_vehicle();
    v->mutable_vehicle()->set_id(t.train_id);
    v->mutable_vehicle()->set_label(t.train_id);
    double pax = 0;
    int seated = 0, standing = 0;
    std::int64_t newest = 0;
    std::uint32_t seq = 0;
    for (const std::string& id : t.cars) {
      auto car = store.car(id);
      if (!car) continue;
      auto* cd = v->add_multi_carriage_details();
      cd->set_id(car->car_id);
      cd->set_label(car->label);
      cd->set_carriage_sequence(++seq);
      auto e = store.latest_estimate(car->car_id);
      const bool fresh = e && now_ms - e->computed_ms <= stale_after_ms;
      if (e) last = std::max(last, fresh ? e->computed_ms : e->computed_ms + stale_after_ms);
      // An estimate whose spectrum the model explains poorly (poor_fit) is not passed on to
      // riders as an occupancy: the car has no data until its estimates fit again.
      if (!fresh || e->poor_fit) {
        cd->set_occupancy_status(rt::VehiclePosition::NO_DATA_AVAILABLE);
        cd->set_occupancy_percentage(-1);
        continue;
      }
      cd->set_occupancy_status(status_named(e->occupancy_status));
      cd->set_occupancy_percentage(static_cast<std::int32_t>(std::lround(std::max(0.0, e->load_percent))));
      auto cap = capacity.find(car->car_class);
      if (cap == capacity.end()) {
        std::pair<int, int> c{0, 0};
        try {
          const CarClass cls = builtin_car_class(car->car_class);
          c = {cls.seated_capacity, cls.standing_capacity};
        } catch (const std::exception&) {
        }
        cap = capacity.emplace(car->car_class, c).first;
      }
      pax += e->passengers;
      seated += cap->second.first;
      standing += cap->second.second;
      newest = std::max(newest, e->computed_ms);
    }
    if (seated + standing > 0) {
      v->set_occupancy_status(to_rt(estimate::occupancy_status(pax, seated, standing)));
      v->set_occupancy_percentage(static_cast<std::uint32_t>(std::lround(std::max(0.0, estimate::load_percent(pax, seated, standing)))));
      v->set_timestamp(static_cast<std::uint64_t>(newest / 1000));
    } else {
      v->set_occupancy_status(rt::VehiclePosition::NO_DATA_AVAILABLE);
    }
  }
  VehiclePositionsFeed out;
  msg.SerializeToString(&out.protobuf);
  google::protobuf::util::JsonPrintOptions jo;
  jo.preserve_proto_field_names = true;
  jo.add_whitespace = true;
  (void)google::protobuf::util::MessageToJsonString(msg, &out.json, jo);
  out.last_modified_ms = std::min(last, now_ms);
  return out;
}

}  // namespace paxsense::server
