#pragma once
// The expected Welch PSD of the half-car model over the estimator band, before the track level
// and the sensor noise floor are applied:
//   m_k(n, V) = Σ_j K(f_k − f_j) |Σ_w H_w(f_j; n) e^{−iω_j τ_w(V)}|² S_shape(f_j; V)
// (ModelBank holds H_w and the Hann kernel K; S_shape is the FRA spectral shape at speed V).
// A spectrum of a whole ride (not only its cruise) mixes speeds; over_ride() models it as the
// time average over a traction ramp at a constant acceleration up to the cruise speed, the
// cruise, and the braking ramp — or, for an interim summary of a ride still under way
// (PsdSummary::final false), the traction ramp and the cruise so far (ride_ramps).
//
// Holds scratch buffers: one WelchModel per thread. The bank must outlive it.

#include <algorithm>
#include <complex>
#include <cstddef>
#include <vector>

#include "common/estimate/model_bank.hpp"

namespace paxsense::estimate {

// The speed profile over_ride() assumes for ride_s seconds of a ride at cruise speed v with
// `ramps` ramps at ramp_accel (2: a whole ride, traction and braking; 1: an interim summary, the
// traction ramp and the cruise so far): the peak speed reached (v, or less when the time is too
// short: triangular with two ramps, still accelerating with one), and the time shares of the
// cruise and of the ramps together. Each ramp at constant acceleration spends equal time at each
// speed up to the peak, so one ramp or two average the same speeds (ramp_mean).
struct RideProfile {
  double peak_mps, cruise_share, ramp_share;
};
// (Inline: the table search asks for it at every speed it scans.)
inline RideProfile ride_profile(double v, double ride_s, double ramp_accel, int ramps = 2) {
  const double r = ramps == 1 ? 1.0 : 2.0;
  double ta = v / ramp_accel, tc = ride_s - r * ta;
  double peak = v;
  if (tc < 0) {  // the peak speed follows from the duration
    ta = ride_s / r;
    tc = 0;
    peak = std::min(v, ramp_accel * ta);
  }
  return {peak, tc / ride_s, r * ta / ride_s};
}
// The ramps a summary's whole-ride spectrum holds: 2 for a final summary, 1 for an interim one.
inline int ride_ramps(bool final_summary) { return final_summary ? 2 : 1; }

class WelchModel {
 public:
  explicit WelchModel(const ModelBank& bank);
  // m_k for n passengers at speed v (m/s), one value per band bin (bank.bin_lo() … bin_hi()).
  const std::vector<double>& at(double n, double v);
  // The same averaged over a ride of ride_s seconds: ramps at ramp_accel (m/s²) up to v, the
  // cruise, the braking ramp (triangular when the ride is too short to reach v); with ramps 1,
  // an interim summary's: the traction ramp and the cruise (ride_profile).
  const std::vector<double>& over_ride(double n, double v, double ride_s, double ramp_accel, int ramps = 2);
  // The ramp part of over_ride() at cruise v: the mean m_k over kRampPoints speeds spread evenly
  // over 0…v (midpoints; a ramp at constant acceleration spends equal time at each speed).
  // Each speed's m_k carries its wheel-delay comb; with 6 points (before 2026-12-18) the mean kept
  // comb remnants that moved with v, so −ℓ of a whole-ride spectrum jumped by ~60 between table
  // speeds 8 apart (the table's ramp rows) and fitted 29 worse at the test ride's true speed.
  const std::vector<double>& ramp_mean(double n, double v);
  std::size_t bins() const { return m_.size(); }
  // The model PSD on the bank's fine grid (bank.fine_f(j)) from the last at(), before the Hann
  // kernel: |Σ_w H_w e^{−iωτ_w}|² S_shape (for the Welch bins' covariance of this spectrum).
  const std::vector<double>& fine() const { return fine_; }
  const ModelBank& bank() const { return bank_; }

  static constexpr int kRampPoints = 24;

 private:
  const std::complex<double>* responses_at(double n);
  const ModelBank& bank_;
  std::vector<double> fine_, m_, acc_, ramp_;
  std::vector<std::complex<double>> hn_;
  double hn_n_;
};

}  // namespace paxsense::estimate
