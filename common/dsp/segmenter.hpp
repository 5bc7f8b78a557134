#pragma once
// Ride segmenter: splits a stream of IMU samples into rides (stop → move → stop).
//
// Passengers change only while the train is stopped, so a ride is the unit of estimation.
// The accelerometer alone decides (gyro helps when present). The stream is cut into blocks of
// block_s; a block is "active" when any of these exceeds its threshold:
//   - the standard deviation of vertical acceleration (track-induced vibration),
//   - the deviation of the block's mean horizontal acceleration from its value at rest
//     (traction and braking, ~0.1 g along the track, sign independent),
//   - the standard deviation of the pitch rate (gyro, if present).
// Hysteresis: the car is declared moving after min_move_s of consecutive active blocks and
// stopped after min_stop_s of consecutive quiet blocks that follow braking (quiet_stop_s
// without braking: on smooth track a cruise can be as calm as a stop). Both decisions are back-dated to the
// first block of the run, so ride times are not delayed by the hysteresis. A door slam or a
// person walking past is shorter or weaker than min_move_s of activity and starts nothing, and
// a burst of at most spike_tolerance_s inside a quiet run (doors opening just after the stop)
// does not end it.
// Rides shorter than min_ride_s are discarded (shunting, a jolt).
//
// Streaming: push() one sample at a time; an event is reported when a decision is made, at most
// decision_delay_s() after the time it refers to. Not thread-safe; one object per stream.

#include <deque>
#include <optional>

#include "common/io/imu_sample.hpp"

namespace paxsense::dsp {

struct SegmenterOptions {
  double block_s = 0.5;             // analysis block length
  double vib_threshold_g = 0.003;   // vertical std per block above which a block is active
  double accel_threshold_g = 0.02;  // |mean horizontal − rest| above which a block is active
  double gyro_threshold_dps = 0.15; // pitch-rate std above which a block is active
  double min_move_s = 3.0;          // activity needed to declare "moving"
  double min_stop_s = 6.0;          // quiet needed to declare "stopped"
  double min_ride_s = 10.0;         // shorter rides are dropped
  double spike_tolerance_s = 1.0;   // activity this short inside a quiet run keeps the run going
  double brake_window_s = 4.0;      // braking must end this close before a quiet run to stop after min_stop_s
  double quiet_stop_s = 300.0;      // a quiet run this long ends a ride even without braking
};

struct RideEvent {
  enum class Kind { kStart, kEnd };
  Kind kind;
  double start_s = 0.0;  // ride start (back-dated), both kinds
  double end_s = 0.0;    // ride end (back-dated), kEnd only
  bool too_short = false;  // kEnd only: the ride lasted less than min_ride_s; drop it
};

class RideSegmenter {
 public:
  explicit RideSegmenter(const SegmenterOptions& opt = {});

  // Feeds one sample; times must increase.
  std::optional<RideEvent> push(const ImuSample& s);
  // Ends the stream: a ride still open ends at the last sample's time (if long enough).
  std::optional<RideEvent> finish();

  bool moving() const { return moving_; }
  // True when time t lies in a block with traction or braking (horizontal activity), or within
  // margin_s of one. Answers for the last 120 s of blocks; older or future times give false.
  bool accelerating_near(double t, double margin_s) const;
  double ride_start_s() const { return ride_start_; }
  // Longest lag between a ride boundary and the event that reports it.
  double decision_delay_s() const;

 private:
  std::optional<RideEvent> close_block();
  RideEvent end_event(double end_s) const;

  SegmenterOptions opt_;
  // current block accumulators
  double block_t0_ = 0.0;
  long n_ = 0;
  double sz_ = 0, szz_ = 0, sx_ = 0, sy_ = 0, sg_ = 0, sgg_ = 0;
  bool gyro_ = false;
  bool started_ = false;
  double last_t_ = 0.0;
  // rest reference for the horizontal axes
  bool have_rest_ = false;
  double rest_x_ = 0, rest_y_ = 0;
  // state machine
  bool moving_ = false;
  double run_start_ = 0.0;  // first block of the current run of active (stopped) / quiet (moving) blocks
  double run_len_s_ = 0.0;
  double spike_s_ = 0.0;    // length of the current burst inside a quiet run
  double last_brake_s_ = -1e300;  // end of the last braking block
  bool have_forward_ = false;     // traction direction of the current ride known
  double fwd_x_ = 0, fwd_y_ = 0;
  double ride_start_ = 0.0;
  std::deque<std::pair<double, bool>> history_;  // (block start, traction or braking)
};

}  // namespace paxsense::dsp
