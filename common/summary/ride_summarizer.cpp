#include "common/summary/ride_summarizer.hpp"

#include <cmath>
#include <limits>

namespace paxsense {

RideSummarizer::RideSummarizer(const SummarizerOptions& opt, Sink sink)
    : opt_(opt),
      sink_(std::move(sink)),
      seg_(opt.segmenter),
      welch_(dsp::WelchOptions{opt.fs_hz, opt.nperseg, -1}),
      welch_cruise_(dsp::WelchOptions{opt.fs_hz, opt.nperseg, -1}),
      seq_(opt.first_seq),
      ride_seq_(opt.first_ride_seq) {
  delay_s_ = seg_.decision_delay_s() + 2 * opt.segmenter.block_s;
  if (!opt_.to_utc_ms) {
    const std::int64_t epoch = opt_.epoch_ms;
    opt_.to_utc_ms = [epoch](double t) { return epoch + static_cast<std::int64_t>(std::llround(t * 1000.0)); };
  }
}

void RideSummarizer::on_event(const dsp::RideEvent& e) {
  if (e.kind == dsp::RideEvent::Kind::kStart) {
    rides_.push_back({e.start_s, std::numeric_limits<double>::infinity()});
    return;
  }
  if (rides_.empty()) return;
  rides_.back().end = e.end_s;
  rides_.back().dropped = e.too_short;
}

void RideSummarizer::push(const ImuSample& s) {
  if (auto e = seg_.push(s)) on_event(*e);
  delay_.push_back(s);
  while (!delay_.empty() && delay_.front().time_s < s.time_s - delay_s_) {
    release(delay_.front());
    delay_.pop_front();
  }
}

void RideSummarizer::finish() {
  if (auto e = seg_.finish()) on_event(*e);
  while (!delay_.empty()) {
    release(delay_.front());
    delay_.pop_front();
  }
  if (open_) close_ride();
}

void RideSummarizer::release(const ImuSample& s) {
  const double t = s.time_s;
  // Close a ride that ended before this sample.
  if (open_ && !rides_.empty() && t >= rides_.front().end) close_ride();
  while (!rides_.empty() && t >= rides_.front().end && !open_) rides_.pop_front();  // rides entirely before t
  if (rides_.empty() || t < rides_.front().start) return;
  const Interval& r = rides_.front();
  if (!open_) {
    open_ = true;
    open_start_ = r.start;
    next_interim_ = t + opt_.interim_every_s;
    welch_.reset();
    welch_cruise_.reset();
    sum_ = sum2_ = 0;
    n_ = 0;
  }
  const double a = s.accel_g[2] * kStandardGravity;
  welch_.push(a);
  if (seg_.accelerating_near(t, opt_.cruise_margin_s)) welch_cruise_.break_stream();
  else welch_cruise_.push(a);
  sum_ += a;
  sum2_ += a * a;
  ++n_;
  last_release_ = t;
  if (opt_.interim_every_s > 0 && t >= next_interim_ && std::isinf(r.end)) {
    if (welch_.segments() > 0) emit(false, t);
    next_interim_ += opt_.interim_every_s;
  }
}

void RideSummarizer::close_ride() {
  const Interval r = rides_.front();
  rides_.pop_front();
  open_ = false;
  if (r.dropped || welch_.segments() == 0) {
    ++skipped_;
    return;
  }
  emit(true, std::isinf(r.end) ? last_release_ : r.end);
  ++ride_seq_;
}

void RideSummarizer::emit(bool final, double end_s) {
  RideOutput o;
  PsdSummary& p = o.summary;
  p.device_id = opt_.device_id;
  p.car_id = opt_.car_id;
  p.seq = seq_++;
  p.ride_seq = ride_seq_;
  p.final = final;
  p.ride_start_ms = opt_.to_utc_ms(open_start_);
  p.ride_end_ms = opt_.to_utc_ms(end_s);
  p.fs_hz = opt_.fs_hz;
  p.nperseg = static_cast<std::uint32_t>(opt_.nperseg);
  const bool cruise = welch_cruise_.segments() >= opt_.min_cruise_segments;
  const dsp::WelchAccumulator& w = cruise ? welch_cruise_ : welch_;
  p.cruise_only = cruise;
  p.n_avg = static_cast<std::uint32_t>(w.segments());
  const double mean = sum_ / static_cast<double>(n_);
  p.rms_mps2 = std::sqrt(std::max(0.0, sum2_ / static_cast<double>(n_) - mean * mean));
  p.position_m = opt_.position_m;
  set_band(&p, w.psd(), opt_.band_low_hz, opt_.band_high_hz);
  o.start_s = open_start_;
  o.end_s = end_s;
  sink_(o);
}

}  // namespace paxsense
