#pragma once
// Streaming Welch power-spectral-density estimator.
//
// Push samples in chunks of any size; read the running average at any time. The result equals
// scipy.signal.welch(x, fs, window='hann', nperseg=N, noverlap=N//2 (or as configured),
// detrend='constant', scaling='density') for the samples pushed so far: segments start at
// 0, step, 2·step, … and trailing samples that do not fill a segment wait for more input.
//
// Units: if the input is in u, the PSD is in u²/Hz, one-sided (DC and, for even N, Nyquist bins
// are not doubled), frequencies k·fs/N for k = 0..N/2.
//
// Plan/execute: the object owns one FFTW real-to-complex plan and its buffers, made once in the
// constructor. FFTW planning is serialised process-wide, so objects may be built on any thread;
// one object must not be used from two threads at once.
//
// Errors: the constructor throws std::invalid_argument for fs <= 0, nperseg < 2 or
// noverlap >= nperseg.

#include <cstddef>
#include <memory>
#include <vector>

namespace paxsense::dsp {

struct WelchOptions {
  double fs_hz = 100.0;       // sample rate
  std::size_t nperseg = 1024; // segment length
  long noverlap = -1;         // samples shared by consecutive segments; -1 means nperseg / 2
};

class WelchAccumulator {
 public:
  explicit WelchAccumulator(const WelchOptions& opt);
  ~WelchAccumulator();
  WelchAccumulator(const WelchAccumulator&) = delete;
  WelchAccumulator& operator=(const WelchAccumulator&) = delete;

  // Appends n samples; every segment completed by them is transformed and added.
  void push(const double* x, std::size_t n);
  void push(double x) { push(&x, 1); }

  // Running average PSD (size nperseg/2 + 1). All zeros before the first segment.
  std::vector<double> psd() const;
  // Frequencies of the bins in Hz.
  std::vector<double> frequencies() const;
  // Number of segments averaged so far.
  std::size_t segments() const { return segments_; }
  std::size_t bins() const { return nperseg_ / 2 + 1; }
  std::size_t nperseg() const { return nperseg_; }
  std::size_t step() const { return step_; }
  double fs_hz() const { return fs_; }

  // Forgets all input and averages; keeps the plan.
  void reset();
  // Marks a gap in the input: samples not yet in a complete segment are dropped, so no segment
  // spans the gap. Averages so far are kept.
  void break_stream() { pending_.clear(); }

 private:
  void process_segment(const double* seg);

  double fs_;
  std::size_t nperseg_;
  std::size_t step_;
  std::vector<double> window_;
  std::vector<double> scale_;  // per-bin density scaling including the one-sided factor
  std::vector<double> sum_;    // sum over segments of scaled |X|²
  std::vector<double> pending_;  // samples not yet consumed by a segment start
  std::size_t segments_ = 0;
  struct Fft;
  std::unique_ptr<Fft> fft_;
};

}  // namespace paxsense::dsp
