#pragma once
// RideSummarizer: the one pipeline from IMU samples to PSD summaries, shared by the agent and
// the CLI:  samples → RideSegmenter → WelchAccumulator (vertical axis) → PsdSummary.
//
// Samples pass through a delay line a little longer than the segmenter's decision delay, so by
// the time a sample leaves it the segmenter has decided whether it belongs to a ride; only ride
// samples reach the Welch average. A second average takes only the cruise (no traction or
// braking nearby: the speed is steady, as the estimator's model assumes); the summary carries
// it, flagged cruise_only, when it holds enough segments. Each ride gives one final summary at its end and, while it
// lasts, an interim summary (the ride so far) every interim_every_s of ride time if enabled.
// Rides that the segmenter drops as too short, or too short for one Welch segment, give none
// (counted in rides_skipped()).
//
// Times: sample times are seconds on the source's clock (monotonic for a live sensor); to_utc_ms
// maps them to UTC for the summary. seq and ride_seq continue from the values given in options.
// Not thread-safe.

#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "common/dsp/segmenter.hpp"
#include "common/dsp/welch.hpp"
#include "common/io/imu_sample.hpp"
#include "common/summary/summary.hpp"

namespace paxsense {

struct SummarizerOptions {
  double fs_hz = 100.0;
  std::size_t nperseg = 1024;
  double band_low_hz = kBandLowHz;
  double band_high_hz = kBandHighHz;
  double interim_every_s = 0.0;  // 0: final summaries only
  // The PSD is taken over the cruise (samples more than cruise_margin_s from traction or
  // braking) when that gives at least min_cruise_segments Welch segments, else over the ride.
  double cruise_margin_s = 2.0;
  std::size_t min_cruise_segments = 3;
  dsp::SegmenterOptions segmenter;
  std::string device_id = "dev";
  std::string car_id = "car";
  double position_m = 0.0;
  std::uint64_t first_seq = 1;
  std::uint32_t first_ride_seq = 1;
  // Sample time (s) → UTC ms. Default: time_s × 1000 + epoch_ms.
  std::function<std::int64_t(double)> to_utc_ms;
  std::int64_t epoch_ms = 0;
};

// A summary plus where its ride lies on the sample clock (for reports and tests).
struct RideOutput {
  PsdSummary summary;
  double start_s = 0;
  double end_s = 0;
};

class RideSummarizer {
 public:
  using Sink = std::function<void(const RideOutput&)>;
  RideSummarizer(const SummarizerOptions& opt, Sink sink);

  void push(const ImuSample& s);
  // End of input: closes an open ride and flushes the delay line.
  void finish();

  std::uint64_t next_seq() const { return seq_; }
  std::uint32_t next_ride_seq() const { return ride_seq_; }
  std::size_t rides_skipped() const { return skipped_; }
  bool in_ride() const { return open_; }

 private:
  struct Interval {
    double start, end;  // end = +inf while open
    bool dropped = false;
  };
  void on_event(const dsp::RideEvent& e);
  void release(const ImuSample& s);
  void close_ride();
  void emit(bool final, double end_s);

  SummarizerOptions opt_;
  Sink sink_;
  dsp::RideSegmenter seg_;
  dsp::WelchAccumulator welch_;         // the whole ride
  dsp::WelchAccumulator welch_cruise_;  // only samples away from traction and braking
  std::deque<ImuSample> delay_;
  double delay_s_;
  std::deque<Interval> rides_;
  bool open_ = false;    // a ride is being accumulated from released samples
  double open_start_ = 0, last_release_ = 0, next_interim_ = 0;
  double sum_ = 0, sum2_ = 0;
  std::size_t n_ = 0;
  std::uint64_t seq_;
  std::uint32_t ride_seq_;
  std::size_t skipped_ = 0;
};

}  // namespace paxsense
