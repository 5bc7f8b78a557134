#include "common/dsp/segmenter.hpp"

#include <algorithm>
#include <cmath>

namespace paxsense::dsp {

RideSegmenter::RideSegmenter(const SegmenterOptions& opt) : opt_(opt) {}

double RideSegmenter::decision_delay_s() const {
  return std::max(opt_.min_move_s, opt_.min_stop_s) + 2.0 * opt_.block_s;
}

std::optional<RideEvent> RideSegmenter::push(const ImuSample& s) {
  std::optional<RideEvent> ev;
  if (!started_) {
    started_ = true;
    block_t0_ = s.time_s;
  }
  if (s.time_s - block_t0_ >= opt_.block_s) {
    ev = close_block();
    block_t0_ += opt_.block_s * std::floor((s.time_s - block_t0_) / opt_.block_s);
  }
  last_t_ = s.time_s;
  const double z = s.accel_g[2];
  sz_ += z;
  szz_ += z * z;
  sx_ += s.accel_g[0];
  sy_ += s.accel_g[1];
  if (s.has_gyro) {
    gyro_ = true;
    sg_ += s.gyro_dps[1];
    sgg_ += s.gyro_dps[1] * s.gyro_dps[1];
  }
  ++n_;
  return ev;
}

std::optional<RideEvent> RideSegmenter::close_block() {
  if (n_ == 0) return std::nullopt;
  const double n = static_cast<double>(n_);
  const double mz = sz_ / n;
  const double vz = std::max(0.0, szz_ / n - mz * mz);
  const double mx = sx_ / n, my = sy_ / n;
  double gstd = 0.0;
  if (gyro_) {
    const double mg = sg_ / n;
    gstd = std::sqrt(std::max(0.0, sgg_ / n - mg * mg));
  }
  n_ = 0;
  sz_ = szz_ = sx_ = sy_ = sg_ = sgg_ = 0.0;
  gyro_ = false;

  if (!have_rest_) {
    have_rest_ = true;
    rest_x_ = mx;
    rest_y_ = my;
  }
  const double horiz = std::hypot(mx - rest_x_, my - rest_y_);
  const bool vib = std::sqrt(vz) > opt_.vib_threshold_g;
  const bool active = vib || horiz > opt_.accel_threshold_g || gstd > opt_.gyro_threshold_dps;
  const double t0 = block_t0_;
  // Traction and braking push along the track in opposite directions; the sign depends on how
  // the device lies, so the first horizontal push of a ride (traction) defines "forward".
  const double dx = mx - rest_x_, dy = my - rest_y_;
  if (horiz > opt_.accel_threshold_g) {
    if (!have_forward_) {
      have_forward_ = true;
      fwd_x_ = dx / horiz;
      fwd_y_ = dy / horiz;
    } else if (dx * fwd_x_ + dy * fwd_y_ < -opt_.accel_threshold_g) {
      last_brake_s_ = t0 + opt_.block_s;
    }
  }
  history_.emplace_back(t0, horiz > opt_.accel_threshold_g);
  while (!history_.empty() && history_.front().first < t0 - 120.0) history_.pop_front();

  if (!moving_) {
    if (!active) {
      // Learn the rest reference only from calm blocks, slowly (tilt of the mounting, level).
      rest_x_ += 0.2 * (mx - rest_x_);
      rest_y_ += 0.2 * (my - rest_y_);
      run_len_s_ = 0.0;
      return std::nullopt;
    }
    if (run_len_s_ == 0.0) {
      run_start_ = t0;
      have_forward_ = false;  // a door slam before departure must not define "forward"
      if (horiz > opt_.accel_threshold_g) {
        have_forward_ = true;
        fwd_x_ = dx / horiz;
        fwd_y_ = dy / horiz;
      }
    }
    run_len_s_ += opt_.block_s;
    if (run_len_s_ + 1e-9 >= opt_.min_move_s) {
      moving_ = true;
      ride_start_ = run_start_;
      run_len_s_ = 0.0;
      return RideEvent{RideEvent::Kind::kStart, ride_start_, 0.0};
    }
    return std::nullopt;
  }
  if (active) {
    // Inside a quiet run, a burst of at most spike_tolerance_s (a door slam at the platform)
    // does not mean the train moves again; longer activity does.
    if (run_len_s_ > 0.0 && (spike_s_ += opt_.block_s) <= opt_.spike_tolerance_s + 1e-9) {
      run_len_s_ += opt_.block_s;
      return std::nullopt;
    }
    run_len_s_ = 0.0;
    spike_s_ = 0.0;
    return std::nullopt;
  }
  spike_s_ = 0.0;
  if (run_len_s_ == 0.0) run_start_ = t0;
  run_len_s_ += opt_.block_s;
  // A train stops by braking: a quiet run ends the ride after min_stop_s if braking (horizontal
  // activity) came just before it; otherwise only after quiet_stop_s (smooth track at cruise
  // can be as calm as a stop, but it does not last).
  const bool braked = run_start_ - last_brake_s_ <= opt_.brake_window_s;
  if (run_len_s_ + 1e-9 >= (braked ? opt_.min_stop_s : opt_.quiet_stop_s)) {
    moving_ = false;
    have_forward_ = false;
    run_len_s_ = 0.0;
    return end_event(run_start_);
  }
  return std::nullopt;
}

bool RideSegmenter::accelerating_near(double t, double margin_s) const {
  for (auto it = history_.rbegin(); it != history_.rend(); ++it) {
    const double b0 = it->first, b1 = it->first + opt_.block_s;
    if (b1 < t - margin_s) break;
    if (it->second && b0 <= t + margin_s && b1 >= t - margin_s) return true;
  }
  return false;
}

RideEvent RideSegmenter::end_event(double end_s) const {
  RideEvent e{RideEvent::Kind::kEnd, ride_start_, end_s};
  e.too_short = end_s - ride_start_ < opt_.min_ride_s;
  return e;
}

std::optional<RideEvent> RideSegmenter::finish() {
  if (!started_) return std::nullopt;
  const bool was_moving = moving_;
  auto ev = close_block();
  if (ev && ev->kind == RideEvent::Kind::kEnd) return ev;
  if (!was_moving && !moving_) return std::nullopt;
  // Still moving when the stream ends: the ride ends at the start of the quiet run, if one had
  // begun, else at the last sample. A ride that only just started is too short by construction.
  moving_ = false;
  RideEvent e = end_event(run_len_s_ > 0.0 ? run_start_ : last_t_);
  if (!was_moving) e.too_short = true;
  run_len_s_ = 0.0;
  return e;
}

}  // namespace paxsense::dsp
