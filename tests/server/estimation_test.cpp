#include "server/estimation.hpp"

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <unistd.h>
#include <vector>

#include "common/estimate/calibration.hpp"
#include "common/summary/codec.hpp"
#include "support/simulated_ride.hpp"
#include "support/stderr_to_file.hpp"

using namespace paxsense;
using namespace paxsense::server;

namespace {
// car-1 of the default class, as the store holds it for the service.
CarRow metro_car() {
  CarRow car;
  car.car_id = "car-1";
  car.car_class = "metro-zhou2009";
  return car;
}
// The hint tests' ride: 1500 m at 65 km/h with 120 passengers, an interim summary every 20 s.
std::vector<PsdSummary> hint_test_ride() {
  return testing::simulated_ride_summaries(builtin_car_class("metro-zhou2009"), {1500, 4, 71, 65, 120}, 0.0, 72, 20);
}
}  // namespace

TEST_CASE("the estimation service's estimators carry its options, a calibrated car's too", "[estimation]") {
  // paxsense-server --service-accel sets the ramps of whole-ride spectra for the fleet.
  Store store(":memory:");
  Metrics metrics;
  estimate::EstimatorOptions options;
  options.ramp_accel_mps2 = 0.8;
  EstimationService service(store, metrics, options);
  CHECK(service.options().ramp_accel_mps2 == 0.8);
  CarRow plain;
  plain.car_id = "car-1";
  plain.car_class = "metro-zhou2009";
  CHECK(service.estimator_for(plain)->options().ramp_accel_mps2 == 0.8);
  estimate::Calibration cal;
  cal.car_class = "metro-zhou2009";
  cal.carbody_mass_offset_kg = 400;
  cal.bending_stiffness_scale = 1.01;
  cal.noise_ug_per_rthz = 180;
  CarRow calibrated = plain;
  calibrated.car_id = "car-2";
  calibrated.calibration = estimate::calibration_to_json(cal).dump();
  const auto e = service.estimator_for(calibrated);
  CHECK(e->options().ramp_accel_mps2 == 0.8);
  CHECK(e->options().noise_ug_per_rthz == 180);  // the calibration's own
  // The default service: the estimator's default.
  EstimationService defaults(store, metrics);
  CHECK(defaults.estimator_for(plain)->options().ramp_accel_mps2 == estimate::EstimatorOptions{}.ramp_accel_mps2);
}

TEST_CASE("an estimate the model explains poorly is flagged, counted, logged once and stored with its deviance", "[estimation]") {
  Store store(":memory:");
  store.create_car("car-1", "Car 1", "metro-zhou2009");
  auto [dev, token] = store.create_device("car-1");
  Metrics metrics;
  EstimationService service(store, metrics);
  const CarRow car = metro_car();
  // Three rides of a sensor above the bogie: the first as it is, the other two with the summary
  // saying the sensor is at the centre (an agent configured with the wrong position).
  const CarClass cls = builtin_car_class("metro-zhou2009");
  std::vector<PsdSummary> batch;
  for (int i = 0; i < 3; ++i) {
    PsdSummary s = testing::simulated_ride_summary(cls, {1800, 4, static_cast<std::uint64_t>(40 + i), 60, 120}, 8.75, static_cast<std::uint64_t>(50 + i));
    s.car_id = "car-1";
    s.device_id = dev.device_id;
    s.seq = static_cast<std::uint64_t>(i + 1);
    s.ride_seq = static_cast<std::uint32_t>(i + 1);
    if (i > 0) s.position_m = 0.0;
    batch.push_back(s);
  }
  const std::string log = (std::filesystem::temp_directory_path() / ("paxsense-poor-fit-" + std::to_string(::getpid()) + ".log")).string();
  std::vector<EstimateRow> rows;
  {
    testing::StderrToFile capture(log);
    rows = service.estimate_batch(batch, car, {}, std::nullopt);
  }
  REQUIRE(rows.size() == 3);
  CHECK_FALSE(rows[0].poor_fit);
  REQUIRE(rows[0].deviance_per_bin);
  CHECK(*rows[0].deviance_per_bin < 2);
  for (int i = 1; i < 3; ++i) {
    CHECK(rows[i].poor_fit);
    REQUIRE(rows[i].deviance_per_bin);
    CHECK(*rows[i].deviance_per_bin > 5);
  }
  std::ifstream f(log);
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::filesystem::remove(log);
  INFO(text);
  // One line for the car, not one per estimate: the second poor fit within the hour is counted
  // in the next line.
  std::size_t lines = 0;
  for (std::size_t at = text.find("fits the model poorly"); at != std::string::npos; at = text.find("fits the model poorly", at + 1)) ++lines;
  CHECK(lines == 1);
  CHECK(text.find("car car-1 seq 2") != std::string::npos);
  CHECK(metrics.render({}).find("paxsense_estimates_poor_fit_total 2\n") != std::string::npos);
  // Stored and read back; an estimate stored without a deviance reads back as none.
  std::vector<std::vector<std::uint8_t>> wire;
  for (const auto& s : batch) wire.push_back(encode_summary(s));
  store.insert_summaries(dev.device_id, batch, wire, 1);
  store.insert_estimates(rows);
  const auto back = store.estimates("car-1", 0, std::numeric_limits<std::int64_t>::max(), 10);
  REQUIRE(back.size() == 3);
  for (const auto& b : back) {
    const auto& r = rows[b.seq - 1];
    CHECK(b.poor_fit == r.poor_fit);
    REQUIRE(b.deviance_per_bin);
    CHECK(*b.deviance_per_bin == Approx(*r.deviance_per_bin));
  }
  EstimateRow old = rows[0];
  old.seq = 9;
  old.deviance_per_bin.reset();
  old.poor_fit = false;
  store.insert_estimate(old);
  REQUIRE(store.estimate("car-1", 9));
  CHECK_FALSE(store.estimate("car-1", 9)->deviance_per_bin);
}

TEST_CASE("an interim summary superseded within its upload gets no estimate of its own", "[estimation]") {
  // An agent's backlog after a spell offline: ride 7's interim summaries (20 s and 40 s) and its
  // final one, then ride 8's first interim. Estimated: ride 7's final and ride 8's interim, the
  // latest of each ride; ride 7's interims are counted as superseded.
  Store store(":memory:");
  Metrics metrics;
  EstimationService service(store, metrics);
  const CarRow car = metro_car();
  const CarClass cls = builtin_car_class("metro-zhou2009");
  auto ride = testing::simulated_ride_summaries(cls, {1500, 4, 61, 70, 90}, 0.0, 62, 20);
  REQUIRE(ride.size() >= 3);
  REQUIRE(ride.back().final);
  std::vector<PsdSummary> batch;
  std::uint64_t seq = 1;
  for (int i : {0, 1}) {
    REQUIRE_FALSE(ride[static_cast<std::size_t>(i)].final);
    batch.push_back(ride[static_cast<std::size_t>(i)]);
  }
  batch.push_back(ride.back());
  auto next = testing::simulated_ride_summaries(cls, {1500, 4, 63, 70, 40}, 0.0, 64, 20);
  REQUIRE_FALSE(next.front().final);
  batch.push_back(next.front());
  for (std::size_t i = 0; i < batch.size(); ++i) {
    batch[i].car_id = "car-1";
    batch[i].seq = seq++;
    batch[i].ride_seq = i < 3 ? 7 : 8;
  }
  const auto rows = service.estimate_batch(batch, car, {}, std::nullopt);
  REQUIRE(rows.size() == 2);
  CHECK(rows[0].seq == 3);
  CHECK(rows[0].final);
  CHECK(rows[1].seq == 4);
  CHECK_FALSE(rows[1].final);
  const std::string text = metrics.render({});
  CHECK(text.find("paxsense_estimates_superseded_total 2\n") != std::string::npos);
  CHECK(text.find("paxsense_estimates_total{outcome=\"ok\"} 2\n") != std::string::npos);
  // An interim in an upload of its own is estimated. One whose later summary is a duplicate
  // (skip: stored, and estimated, before) is superseded by it all the same.
  const auto alone = service.estimate_batch({batch[0]}, car, {}, std::nullopt);
  REQUIRE(alone.size() == 1);
  CHECK(alone[0].seq == 1);
  CHECK(service.estimate_batch({batch[0], batch[1]}, car, {2}, std::nullopt).empty());
  CHECK(metrics.render({}).find("paxsense_estimates_superseded_total 3\n") != std::string::npos);
  // An agent restarted during ride 7: its next ride is numbered 7 too but starts later. The
  // interim of the ride cut short is all there is of that ride: it is estimated.
  PsdSummary restarted = batch[3];
  restarted.ride_seq = 7;
  restarted.ride_start_ms = batch[0].ride_start_ms + 600000;
  restarted.ride_end_ms = restarted.ride_start_ms + (batch[3].ride_end_ms - batch[3].ride_start_ms);
  const auto cut = service.estimate_batch({batch[0], restarted}, car, {}, std::nullopt);
  REQUIRE(cut.size() == 2);
  CHECK(cut[0].seq == 1);
  CHECK(cut[1].seq == 4);
  CHECK(metrics.render({}).find("paxsense_estimates_superseded_total 3\n") != std::string::npos);
}

TEST_CASE("a ride's later summaries are searched from the speed of its earlier estimate", "[estimation][hint]") {
  // Uploaded one at a time, as an agent online sends them: each summary's previous estimate is
  // the ride's one before it. The 20 s interim summary (two averages) gives its load only, which
  // the 40 s one's first scan starts from; the 40 s one gives its speed, and so on to the final
  // summary, whose estimate is the one without a hint.
  Store store(":memory:");
  Metrics metrics;
  EstimationService service(store, metrics);
  const CarRow car = metro_car();
  auto ride = hint_test_ride();
  REQUIRE(ride.size() >= 4);
  REQUIRE(ride.back().final);
  REQUIRE(ride[0].n_avg < estimate::kHintMinAverages);
  std::optional<EstimateRow> previous;
  int expect_hinted = 0, expect_load_hinted = 0;
  for (std::size_t i = 0; i < ride.size(); ++i) {
    ride[i].car_id = "car-1";
    ride[i].seq = i + 1;
    ride[i].ride_seq = 5;
    if (previous && previous->n_avg >= estimate::kHintMinAverages && !previous->poor_fit) ++expect_hinted;
    if (previous && previous->n_avg < estimate::kHintMinAverages && !previous->poor_fit) ++expect_load_hinted;
    const auto rows = service.estimate_batch({ride[i]}, car, {}, previous);
    REQUIRE(rows.size() == 1);
    previous = rows[0];
  }
  CHECK(expect_hinted == static_cast<int>(ride.size()) - 2);
  CHECK(expect_load_hinted == 1);
  CHECK(metrics.render({}).find("paxsense_estimates_hinted_total " + std::to_string(expect_hinted) + "\n") != std::string::npos);
  CHECK(metrics.render({}).find("paxsense_estimates_load_hinted_total 1\n") != std::string::npos);
  const auto alone = service.estimate_batch({ride.back()}, car, {}, std::nullopt);
  REQUIRE(alone.size() == 1);
  CHECK(alone[0].passengers == Approx(previous->passengers).margin(1e-6));
  CHECK(alone[0].speed_kmh == Approx(previous->speed_kmh).margin(1e-6));
  // Another ride's estimate (the next ride, or the same number after an agent restart) gives none.
  PsdSummary next = ride.back();
  next.seq = 100;
  next.ride_seq = 6;
  service.estimate_batch({next}, car, {}, previous);
  PsdSummary restarted = ride.back();
  restarted.seq = 101;
  restarted.ride_start_ms += 600000;
  restarted.ride_end_ms += 600000;
  service.estimate_batch({restarted}, car, {}, previous);
  CHECK(metrics.render({}).find("paxsense_estimates_hinted_total " + std::to_string(expect_hinted) + "\n") != std::string::npos);
}

TEST_CASE("the previous ride's final estimate is the next ride's prior, whichever device numbered it", "[estimation][prior]") {
  Store store(":memory:");
  Metrics metrics;
  EstimationService service(store, metrics);
  const CarRow car = metro_car();
  // A short ride (a whole-ride spectrum of few averages), so that a prior far from its load moves
  // its estimate measurably.
  PsdSummary s = testing::simulated_ride_summary(builtin_car_class("metro-zhou2009"), {420, 4, 33, 60, 40}, 0.0, 91);
  s.car_id = "car-1";
  s.device_id = "dev-2";
  s.seq = 40;
  s.ride_seq = 6;
  auto passengers = [&](const std::optional<EstimateRow>& prev) {
    const auto rows = service.estimate_batch({s}, car, {}, prev);
    REQUIRE(rows.size() == 1);
    return rows[0].passengers;
  };
  const double alone = passengers(std::nullopt);
  // The previous ride's final estimate, a minute before this ride started, far above its load.
  EstimateRow prev;
  prev.car_id = "car-1";
  prev.device_id = "dev-2";
  prev.seq = 39;
  prev.ride_seq = 5;
  prev.final = true;
  prev.ride_start_ms = s.ride_start_ms - 120000;
  prev.ride_end_ms = s.ride_start_ms - 60000;
  prev.passengers = 250;
  prev.poor_fit = true;  // (no search hint from it either way)
  const double with_prior = passengers(prev);
  INFO("alone " << alone << ", with the prior " << with_prior);
  CHECK(with_prior > alone + 0.01);
  // The same number from the car's other device (a replaced one): another ride, the same prior.
  EstimateRow other_device = prev;
  other_device.device_id = "dev-1";
  other_device.ride_seq = s.ride_seq;
  CHECK(passengers(other_device) == Approx(with_prior).margin(1e-9));
  // The same number after an agent's restart (another start): another ride too.
  EstimateRow restarted = prev;
  restarted.ride_seq = s.ride_seq;
  CHECK(passengers(restarted) == Approx(with_prior).margin(1e-9));
  // No prior from this ride's own estimate, from an interim estimate, or across a long gap.
  EstimateRow same_ride = prev;
  same_ride.ride_seq = s.ride_seq;
  same_ride.ride_start_ms = s.ride_start_ms;
  CHECK(passengers(same_ride) == Approx(alone).margin(1e-9));
  EstimateRow interim = prev;
  interim.final = false;
  CHECK(passengers(interim) == Approx(alone).margin(1e-9));
  EstimateRow long_ago = prev;
  long_ago.ride_end_ms = s.ride_start_ms - 31 * 60 * 1000;
  CHECK(passengers(long_ago) == Approx(alone).margin(1e-9));
}

TEST_CASE("the previous ride's load places the next ride's first scan", "[estimation][hint]") {
  // A ride's first interim summary (two averages) has no estimate of its own ride before it; the
  // car's previous ride's final estimate, when it is the prior, gives it its load as a hint.
  Store store(":memory:");
  Metrics metrics;
  EstimationService service(store, metrics);
  const CarRow car = metro_car();
  auto ride = hint_test_ride();
  REQUIRE(ride.size() >= 2);
  PsdSummary first = ride[0];
  REQUIRE(!first.final);
  REQUIRE(first.n_avg < estimate::kHintMinAverages);
  first.car_id = "car-1";
  first.seq = 1;
  first.ride_seq = 6;
  EstimateRow prev;
  prev.car_id = "car-1";
  prev.device_id = first.device_id;
  prev.seq = 0;
  prev.ride_seq = 5;
  prev.final = true;
  prev.ride_start_ms = first.ride_start_ms - 120000;
  prev.ride_end_ms = first.ride_start_ms - 60000;
  prev.passengers = 100;
  prev.speed_kmh = 40;
  prev.n_avg = 40;
  auto load_hinted = [&] {
    const std::string text = metrics.render({});
    const std::string name = "\npaxsense_estimates_load_hinted_total ";
    const auto at = text.find(name);
    REQUIRE(at != std::string::npos);
    return std::stoi(text.substr(at + name.size()));
  };
  auto estimate = [&](const std::optional<EstimateRow>& p) {
    const auto rows = service.estimate_batch({first}, car, {}, p);
    REQUIRE(rows.size() == 1);
    return rows[0];
  };
  const EstimateRow alone = estimate(std::nullopt);
  CHECK(load_hinted() == 0);
  const EstimateRow hinted = estimate(prev);
  CHECK(load_hinted() == 1);
  // (The prior pulls it towards 100 too; the hint only places the first scan.)
  INFO("alone " << alone.passengers << " [" << alone.passengers_low << ", " << alone.passengers_high << "], hinted " << hinted.passengers);
  CHECK(hinted.passengers > alone.passengers_low);
  CHECK(hinted.passengers < alone.passengers_high);
  // The other ride's speed is not passed: the search is not a speed-hinted one.
  CHECK(metrics.render({}).find("paxsense_estimates_hinted_total 0\n") != std::string::npos);
  // No load hint from a poor fit, an interim estimate of the other ride, or one over 30 min old.
  EstimateRow poor = prev;
  poor.poor_fit = true;
  estimate(poor);
  EstimateRow interim = prev;
  interim.final = false;
  estimate(interim);
  EstimateRow long_ago = prev;
  long_ago.ride_end_ms = first.ride_start_ms - 31 * 60 * 1000;
  estimate(long_ago);
  CHECK(load_hinted() == 1);
  // Turned off (paxsense-server --no-previous-ride-hint): the prior alone.
  service.set_previous_ride_hints(false);
  estimate(prev);
  CHECK(load_hinted() == 1);
}
