#include "common/sim/line_simulator.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "common/track/profile.hpp"
#include "common/vehicle/discrete_half_car.hpp"
#include "common/vehicle/half_car.hpp"

namespace paxsense::sim {
namespace {

constexpr double kProfileLead = 20.0;  // profile coordinate of the body centre at the start

struct Pulse {
  double t0, dur, amp;  // half-sine force pulse
};

}  // namespace

struct LineSimulator::State {
  CarClass car;
  Line line;
  SimOptions opt;
  double h;
  ImuModel imu;
  std::mt19937_64 rng;
  std::unique_ptr<vehicle::HalfCarModel> model;
  std::unique_ptr<vehicle::DiscreteHalfCar> disc;
  std::unique_ptr<track::TrackProfile> profile;
  int ride = -1;             // ride whose model/profile is loaded
  Eigen::Vector4d offset = Eigen::Vector4d::Zero();
  Eigen::Vector4d held = Eigen::Vector4d::Zero();  // wheel heights while stopped
  std::vector<Pulse> pulses;  // dwell disturbances, absolute times, sorted
  std::size_t pulse_i = 0;
  std::size_t k = 0;          // sample index
  std::size_t hint = 0;       // first ride not yet over at the last position() call
  double wx[4];

  State(const CarClass& c, const Line& l, const SimOptions& o)
      : car(c), line(l), opt(o), h(1.0 / o.fs_hz), imu(o.imu, o.fs_hz, o.seed), rng(o.seed ^ 0x9E3779B97F4A7C15ull) {}

  void load_ride(int r, const RideTruth& t, const Segment& seg) {
    auto m = std::make_unique<vehicle::HalfCarModel>(car, static_cast<double>(seg.passengers));
    auto d = std::make_unique<vehicle::DiscreteHalfCar>(*m, h / opt.substeps, opt.sensor_x_m, car.carbody_length_m / 4.0);
    if (disc) d->set_state(disc->state());
    model = std::move(m);
    disc = std::move(d);
    for (int i = 0; i < 4; ++i) wx[i] = model->wheel_x(i);
    profile = std::make_unique<track::TrackProfile>(track::TrackSpectrum::fra(seg.track_class), t.length_m + 2 * kProfileLead,
                                                    seg.segment_seed);
    for (int i = 0; i < 4; ++i) offset(i) = held(i) - profile->height(kProfileLead + wx[i]);
    ride = r;
  }
};

LineSimulator::LineSimulator(const CarClass& car, const Line& line, const SimOptions& opt) {
  if (car.model != VehicleModel::kHalfCar) throw std::invalid_argument("the simulator needs a half_car car class");
  if (!(opt.fs_hz >= 10 && opt.fs_hz <= 2000)) throw std::invalid_argument("simulator fs must be 10-2000 Hz");
  if (std::fabs(opt.sensor_x_m) > car.carbody_length_m / 2) throw std::invalid_argument("sensor position is off the carbody");
  if (line.segments.empty()) throw std::invalid_argument("line has no segments");
  if (opt.substeps < 1 || opt.substeps > 64) throw std::invalid_argument("simulator substeps must be 1-64");
  st_ = std::make_unique<State>(car, line, opt);
  double t = opt.start_time_s + line.dwell_s;
  const double a = line.accel_mps2;
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto add_dwell = [&](double t0, double dur, int change) {
    if (!opt.dwell_disturbances || dur < 6) return;
    // Doors open and close: a slam each.
    st_->pulses.push_back({t0 + 1.5, 0.06, 4000.0 * (0.7 + 0.6 * u01(st_->rng))});
    // Footfalls of people boarding and alighting, walking about.
    const double rate = 1.0 + 0.05 * std::abs(change);  // footfalls per second
    for (double tf = t0 + 3.0; tf < t0 + dur - 4.0; tf += -std::log(1.0 - u01(st_->rng)) / rate)
      st_->pulses.push_back({tf, 0.2, 300.0 * n01(st_->rng)});
    st_->pulses.push_back({t0 + dur - 3.0, 0.06, 4000.0 * (0.7 + 0.6 * u01(st_->rng))});
  };
  add_dwell(opt.start_time_s, line.dwell_s, line.segments[0].passengers);
  int prev = line.segments[0].passengers;
  for (const auto& s : line.segments) {
    RideTruth r;
    const double v = s.cruise_kmh / 3.6;
    const double da = v * v / (2 * a);
    double ta, tc, vp;
    if (2 * da >= s.length_m) {
      vp = std::sqrt(a * s.length_m);
      ta = vp / a;
      tc = 0;
    } else {
      vp = v;
      ta = v / a;
      tc = (s.length_m - 2 * da) / v;
    }
    r.start_s = t;
    r.cruise_start_s = t + ta;
    r.cruise_end_s = t + ta + tc;
    r.end_s = t + 2 * ta + tc;
    r.cruise_mps = vp;
    r.passengers = s.passengers;
    r.track_class = s.track_class;
    r.length_m = s.length_m;
    truth_.push_back(r);
    add_dwell(r.end_s, line.dwell_s, s.passengers - prev);
    prev = s.passengers;
    t = r.end_s + line.dwell_s;
  }
  duration_ = t - opt.start_time_s;
  total_ = static_cast<std::size_t>(std::floor(duration_ * opt.fs_hz));
  st_->load_ride(0, truth_[0], line.segments[0]);
}

LineSimulator::~LineSimulator() = default;

bool LineSimulator::next(ImuSample* out) {
  State& s = *st_;
  if (s.k >= total_) return false;
  const double t = s.opt.start_time_s + static_cast<double>(s.k) * s.h;

  // Which ride is this sample in (or the dwell before which ride)?
  auto position = [&](double tt, int* ride, double* dist, double* along) {
    *ride = -1;
    *dist = 0;
    *along = 0;
    // Time only moves forward: start from the ride of the previous call.
    while (s.hint > 0 && tt < truth_[s.hint - 1].end_s) --s.hint;
    for (std::size_t r = s.hint; r < truth_.size(); ++r) {
      const RideTruth& rt = truth_[r];
      if (tt < rt.start_s) {
        s.hint = r;
        *ride = static_cast<int>(r) - 1;
        *dist = *ride >= 0 ? truth_[*ride].length_m : 0;
        return false;
      }
      if (tt < rt.end_s) {
        s.hint = r;
        *ride = static_cast<int>(r);
        const double a = s.line.accel_mps2, v = rt.cruise_mps;
        const double tau = tt - rt.start_s, ta = rt.cruise_start_s - rt.start_s, te = rt.end_s - rt.start_s;
        if (tt < rt.cruise_start_s) {
          *dist = 0.5 * a * tau * tau;
          *along = a;
        } else if (tt < rt.cruise_end_s) {
          *dist = 0.5 * a * ta * ta + v * (tau - ta);
        } else {
          *dist = rt.length_m - 0.5 * a * (te - tau) * (te - tau);
          *along = -a;
        }
        return true;
      }
    }
    *ride = static_cast<int>(truth_.size()) - 1;
    *dist = truth_.back().length_m;
    return false;
  };

  int ride0;
  double d0, along0;
  const bool moving0 = position(t, &ride0, &d0, &along0);
  // Load the next ride's model and profile at the start of the dwell before it.
  const int upcoming = moving0 ? ride0 : ride0 + 1;
  if (upcoming < static_cast<int>(truth_.size()) && upcoming != s.ride) {
    s.load_ride(upcoming, truth_[upcoming], s.line.segments[upcoming]);
  }
  auto wheels = [&](bool moving, int ride, double dist) {
    Eigen::Vector4d z;
    if (!moving || ride != s.ride) return Eigen::Vector4d(s.held);
    for (int i = 0; i < 4; ++i) z(i) = s.offset(i) + s.profile->height(kProfileLead + dist + s.wx[i]);
    return z;
  };
  // Output from the current state.
  out->time_s = t;
  const double az = s.disc->sensor_acceleration();
  const double pitch = s.disc->sensor_pitch();
  const double rate = s.disc->sensor_pitch_rate();
  out->accel_g[0] = s.imu.accel(0, along0 / kStandardGravity + pitch);
  out->accel_g[1] = s.imu.accel(1, 0.0);
  out->accel_g[2] = s.imu.accel(2, 1.0 + az / kStandardGravity);
  out->gyro_dps[0] = s.imu.gyro(0, 0.0);
  out->gyro_dps[1] = s.imu.gyro(1, -rate * 180.0 / std::numbers::pi);
  out->gyro_dps[2] = s.imu.gyro(2, 0.0);
  out->has_gyro = true;
  out->has_mag = false;

  auto force = [&](double tt) {
    while (s.pulse_i < s.pulses.size() && s.pulses[s.pulse_i].t0 + s.pulses[s.pulse_i].dur < tt - 1.0) ++s.pulse_i;
    double f = 0;
    for (std::size_t i = s.pulse_i; i < s.pulses.size() && s.pulses[i].t0 <= tt; ++i) {
      const Pulse& p = s.pulses[i];
      if (tt < p.t0 + p.dur) f += p.amp * std::sin(std::numbers::pi * (tt - p.t0) / p.dur);
    }
    return f;
  };
  // Advance the dynamics to t + h in substeps (first-order hold between substeps).
  const double hs = s.h / s.opt.substeps;
  int ra = ride0;
  double da = d0;
  bool ma = moving0;
  Eigen::Vector4d za = wheels(ma, ra, da);
  for (int j = 1; j <= s.opt.substeps; ++j) {
    const double tb = t + j * hs;
    int rb;
    double db, ab_unused;
    const bool mb = position(tb, &rb, &db, &ab_unused);
    Eigen::Vector4d zb = wheels(mb, rb, db);
    if (ma && !mb) {
      // The ride ends inside this substep: hold the final heights from now on.
      for (int i = 0; i < 4; ++i) zb(i) = s.offset(i) + s.profile->height(kProfileLead + truth_[ra].length_m + s.wx[i]);
      s.held = zb;
    }
    s.disc->step(za, zb, force(tb - hs), force(tb));
    za = zb;
    ma = mb;
    ra = rb;
    da = db;
  }
  ++s.k;
  return true;
}

}  // namespace paxsense::sim
