#include "common/dsp/welch.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "common/dsp/fftw_planner.hpp"
#include "common/dsp/window.hpp"

namespace paxsense::dsp {

struct WelchAccumulator::Fft {
  double* in = nullptr;
  fftw_complex* out = nullptr;
  fftw_plan plan = nullptr;
  explicit Fft(std::size_t n) {
    std::lock_guard lock(fftw_planner_mutex());
    in = fftw_alloc_real(n);
    out = fftw_alloc_complex(n / 2 + 1);
    if (!in || !out) throw std::bad_alloc();
    plan = fftw_plan_dft_r2c_1d(static_cast<int>(n), in, out, FFTW_MEASURE);
    if (!plan) throw std::runtime_error("FFTW could not plan a transform of size " + std::to_string(n));
  }
  ~Fft() {
    std::lock_guard lock(fftw_planner_mutex());
    if (plan) fftw_destroy_plan(plan);
    fftw_free(in);
    fftw_free(out);
  }
};

WelchAccumulator::WelchAccumulator(const WelchOptions& opt) : fs_(opt.fs_hz), nperseg_(opt.nperseg) {
  if (!(opt.fs_hz > 0.0)) throw std::invalid_argument("welch: fs must be > 0");
  if (opt.nperseg < 2) throw std::invalid_argument("welch: nperseg must be >= 2");
  long nov = opt.noverlap < 0 ? static_cast<long>(opt.nperseg / 2) : opt.noverlap;
  if (nov >= static_cast<long>(opt.nperseg)) throw std::invalid_argument("welch: noverlap must be < nperseg");
  step_ = nperseg_ - static_cast<std::size_t>(nov);
  window_ = hann_periodic(nperseg_);
  double wss = 0.0;
  for (double w : window_) wss += w * w;
  const std::size_t nb = bins();
  scale_.assign(nb, 1.0 / (fs_ * wss));
  const std::size_t last_doubled = (nperseg_ % 2 == 0) ? nb - 2 : nb - 1;
  for (std::size_t k = 1; k <= last_doubled; ++k) scale_[k] *= 2.0;
  sum_.assign(nb, 0.0);
  pending_.reserve(2 * nperseg_);
  fft_ = std::make_unique<Fft>(nperseg_);
}

WelchAccumulator::~WelchAccumulator() = default;

void WelchAccumulator::process_segment(const double* seg) {
  double mean = 0.0;
  for (std::size_t i = 0; i < nperseg_; ++i) mean += seg[i];
  mean /= static_cast<double>(nperseg_);
  double* in = fft_->in;
  const double* w = window_.data();
  for (std::size_t i = 0; i < nperseg_; ++i) in[i] = (seg[i] - mean) * w[i];
  fftw_execute(fft_->plan);
  const fftw_complex* out = fft_->out;
  const std::size_t nb = bins();
  for (std::size_t k = 0; k < nb; ++k) sum_[k] += (out[k][0] * out[k][0] + out[k][1] * out[k][1]) * scale_[k];
  ++segments_;
}

void WelchAccumulator::push(const double* x, std::size_t n) {
  while (n > 0) {
    // Fill pending_ up to one segment, process, then drop `step_` samples.
    std::size_t need = nperseg_ - pending_.size();
    std::size_t take = std::min(need, n);
    pending_.insert(pending_.end(), x, x + take);
    x += take;
    n -= take;
    if (pending_.size() == nperseg_) {
      process_segment(pending_.data());
      pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(step_));
    }
    // Fast path: while whole segments are available directly in the caller's buffer after the
    // pending samples are gone, process them in place without copying.
    if (pending_.empty()) {
      while (n >= nperseg_) {
        process_segment(x);
        x += step_;
        n -= step_;
      }
    }
  }
}

std::vector<double> WelchAccumulator::psd() const {
  std::vector<double> out(bins(), 0.0);
  if (segments_ == 0) return out;
  const double inv = 1.0 / static_cast<double>(segments_);
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = sum_[k] * inv;
  return out;
}

std::vector<double> WelchAccumulator::frequencies() const {
  std::vector<double> f(bins());
  for (std::size_t k = 0; k < f.size(); ++k) f[k] = static_cast<double>(k) * fs_ / static_cast<double>(nperseg_);
  return f;
}

void WelchAccumulator::reset() {
  std::fill(sum_.begin(), sum_.end(), 0.0);
  pending_.clear();
  segments_ = 0;
}

}  // namespace paxsense::dsp
