#include "accuracy/gaussian_spectrum.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <mutex>
#include <vector>

#include "accuracy/bounds.hpp"
#include "common/dsp/fftw_planner.hpp"
#include "common/dsp/welch.hpp"
#include "common/io/imu_sample.hpp"

namespace paxsense::bench {

PsdSummary gaussian_spectrum(const estimate::Estimator& truth, PsdSummary s, double n, double v, std::mt19937_64& rng) {
  if (!s.cruise_only) return s;
  double a = 0;
  truth.neg_log_likelihood(s, n, v, &a);
  std::vector<double> f, p;
  const auto bank = fine_model_psd(truth, s, n, v, a, &f, &p);
  const double nd = truth.options().noise_ug_per_rthz * 1e-6 * kStandardGravity, fs = s.fs_hz;
  const std::size_t N = s.nperseg, length = (s.n_avg + 1) * (N / 2);
  std::size_t m = 1;
  while (m < 4 * length) m <<= 1;
  std::vector<std::complex<double>> X(m / 2 + 1, 0.0);
  std::vector<double> x(m);
  std::normal_distribution<double> z(0.0, 1.0);
  const double step = f[1] - f[0];
  for (std::size_t i = 1; i < m / 2; ++i) {
    const double fi = static_cast<double>(i) * fs / static_cast<double>(m);
    double P = nd * nd;
    if (fi >= f.front() && fi <= f.back()) {
      const double u = (fi - f.front()) / step;
      const std::size_t j = std::min(static_cast<std::size_t>(u), f.size() - 2);
      P = p[j] + (u - static_cast<double>(j)) * (p[j + 1] - p[j]);
    }
    // x = Σ X e^{2πi t i/m} + conj.: each coefficient carries P·fs/m of variance.
    const double sd = std::sqrt(P * fs / (4.0 * static_cast<double>(m)));
    X[i] = {sd * z(rng), sd * z(rng)};
  }
  {
    std::lock_guard lock(dsp::fftw_planner_mutex());
    fftw_plan plan = fftw_plan_dft_c2r_1d(static_cast<int>(m), reinterpret_cast<fftw_complex*>(X.data()), x.data(), FFTW_ESTIMATE);
    fftw_execute(plan);
    fftw_destroy_plan(plan);
  }
  dsp::WelchAccumulator w(dsp::WelchOptions{fs, N, -1});
  w.push(x.data(), length);
  const auto psd = w.psd();
  for (std::size_t k = bank->bin_lo(); k <= bank->bin_hi(); ++k) s.psd[k - s.first_bin] = psd[k];
  s.n_avg = static_cast<std::uint32_t>(w.segments());
  return s;
}

}  // namespace paxsense::bench
