#include "common/estimate/level_terms.hpp"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

using namespace paxsense;

namespace {
// −ℓ straight from its definition, in double: nll = Σ ln E + P/E, E = a/x + N0.
double reference_nll(const std::vector<float>& x, const std::vector<double>& p, std::size_t nb, double a, double n0) {
  double nll = 0;
  for (std::size_t b = 0; b < nb; ++b) {
    const double e = a / static_cast<double>(x[b]) + n0;
    nll += std::log(e) + p[b] / e;
  }
  return nll;
}
// Its first two derivatives in ln a by central differences (step s in ln a).
estimate::LevelTerms reference(const std::vector<float>& x, const std::vector<double>& p, std::size_t nb, double a, double n0) {
  const double s = 1e-4, up = reference_nll(x, p, nb, a * std::exp(s), n0), mid = reference_nll(x, p, nb, a, n0),
               down = reference_nll(x, p, nb, a * std::exp(-s), n0);
  return {mid, (up - down) / (2 * s), (up - 2 * mid + down) / (s * s)};
}

struct Row {
  std::vector<float> x, pf;
  std::vector<double> p;
  double sum_ln_m = 0;
};

// nb bins padded with zeros to ns: a model row m_k over 3 decades and a Welch-like spectrum of
// level a_true above a noise floor n0.
Row make_row(std::size_t nb, std::size_t ns, double a_true, double n0, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  Row r;
  r.x.assign(ns, 0.0f);
  r.pf.assign(ns, 0.0f);
  r.p.assign(ns, 0.0);
  for (std::size_t b = 0; b < nb; ++b) {
    const double m = 1e-6 * std::pow(10.0, 3 * U(rng));
    r.x[b] = static_cast<float>(1.0 / m);
    r.sum_ln_m += std::log(1.0 / static_cast<double>(r.x[b]));
    r.p[b] = (a_true * m + n0) * (0.5 + U(rng));
    r.pf[b] = static_cast<float>(r.p[b]);
  }
  return r;
}
}  // namespace

TEST_CASE("the float likelihood kernel agrees with the definition", "[estimate]") {
  for (const auto& [nb, ns] : {std::pair<std::size_t, std::size_t>{102, 104}, {51, 56}, {16, 16}, {5, 8}}) {
    for (const double n0 : {1e-9, 1e-6, 1e-3}) {  // signal-dominated to noise-dominated bins
      const Row r = make_row(nb, ns, 2.0, n0, nb * 7 + static_cast<std::uint64_t>(-std::log10(n0)));
      for (const double a : {0.3, 2.0, 40.0}) {
        const auto ref = reference(r.x, r.p, nb, a, n0);
        const auto f = estimate::level_terms_f(r.x.data(), r.pf.data(), nb, ns, std::log(a), n0, r.sum_ln_m);
        // Float: about 1e-6 of the sum of the terms' magnitudes (the reference's differences
        // are good to about 1e-7 of them for g and 1e-5 for h).
        double scale = 0;
        for (std::size_t b = 0; b < nb; ++b) scale += std::fabs(std::log(a / r.x[b] + n0)) + 1;
        CHECK(std::fabs(f.nll - ref.nll) < 2e-6 * scale);
        CHECK(std::fabs(f.g - ref.g) < 2e-6 * static_cast<double>(nb));
        CHECK(std::fabs(f.h - ref.h) < 2e-6 * static_cast<double>(nb) + 1e-4 * std::fabs(ref.h));
      }
    }
  }
}

TEST_CASE("the three-row float kernel gives each row's level_terms_f", "[estimate]") {
  for (const auto& [nb, ns] : {std::pair<std::size_t, std::size_t>{102, 104}, {51, 56}, {5, 8}}) {
    const double n0 = 1e-6;
    const Row rows[3] = {make_row(nb, ns, 2.0, n0, 11), make_row(nb, ns, 0.5, n0, 12), make_row(nb, ns, 9.0, n0, 13)};
    const float* x[3] = {rows[0].x.data(), rows[1].x.data(), rows[2].x.data()};
    const double log_a[3] = {std::log(1.7), std::log(0.4), std::log(12.0)};  // each row its own level
    const double sl[3] = {rows[0].sum_ln_m, rows[1].sum_ln_m, rows[2].sum_ln_m};
    // The rows must share one spectrum: use row 0's.
    estimate::LevelTerms t[3];
    estimate::level_terms_f3(x, rows[0].pf.data(), nb, ns, log_a, n0, sl, t);
    for (int r = 0; r < 3; ++r) {
      const auto one = estimate::level_terms_f(x[r], rows[0].pf.data(), nb, ns, log_a[r], n0, sl[r]);
      // Both float sums of the same terms in different orders: about 1e-6 of the magnitudes.
      double scale = 0;
      for (std::size_t b = 0; b < nb; ++b) scale += std::fabs(std::log(std::exp(log_a[r]) / x[r][b] + n0)) + 1;
      CHECK(std::fabs(t[r].nll - one.nll) < 2e-6 * scale);
      CHECK(std::fabs(t[r].g - one.g) < 2e-6 * static_cast<double>(nb) * (1 + std::fabs(one.g)));
      CHECK(std::fabs(t[r].h - one.h) < 2e-6 * static_cast<double>(nb) * (1 + std::fabs(one.h)));
    }
    // Rows swapped, results swapped: nothing leaks from one row into another.
    const float* xs[3] = {x[2], x[0], x[1]};
    const double las[3] = {log_a[2], log_a[0], log_a[1]}, sls[3] = {sl[2], sl[0], sl[1]};
    estimate::LevelTerms u[3];
    estimate::level_terms_f3(xs, rows[0].pf.data(), nb, ns, las, n0, sls, u);
    CHECK(u[0].nll == t[2].nll);
    CHECK(u[1].g == t[0].g);
    CHECK(u[2].h == t[1].h);
  }
}

TEST_CASE("likelihood kernels keep the product of many tiny factors", "[estimate]") {
  // Every bin far below the noise floor: u ≈ 1e-9 each, a product of 1e-918 over 102 bins, far
  // outside float and double; the running product's exponent keeps it.
  Row r = make_row(102, 104, 1.0, 0.0, 3);
  for (std::size_t b = 0; b < 102; ++b) r.x[b] = 1e9f;  // m = 1e-9, a m = 1e-9 against N0 = 1
  for (std::size_t b = 0; b < 102; ++b) r.p[b] = 1.0, r.pf[b] = 1.0f;
  r.sum_ln_m = 102 * std::log(1e-9);
  const double ref = reference_nll(r.x, r.p, 102, 1.0, 1.0);
  const auto f = estimate::level_terms_f(r.x.data(), r.pf.data(), 102, 104, 0.0, 1.0, r.sum_ln_m);
  CHECK(f.nll == Approx(ref).margin(1e-3));
  CHECK(std::isfinite(f.g));
}

TEST_CASE("a whole ride's model row mixes the cruise and the ramps", "[estimate]") {
  const Row r = make_row(102, 104, 1.0, 0.0, 11);
  std::vector<float> ramp(104, 0.0f), out(104, -1.0f);
  for (std::size_t b = 0; b < 102; ++b) ramp[b] = static_cast<float>(2e-5 * (1 + 0.01 * static_cast<double>(b)));
  const double c = 0.7, rs = 0.3;
  const double sl = estimate::ride_row_f(r.x.data(), ramp.data(), 104, c, rs, out.data());
  double ref = 0;
  for (std::size_t b = 0; b < 102; ++b) {
    const double m = c / static_cast<double>(r.x[b]) + rs * static_cast<double>(ramp[b]);
    CHECK(out[b] == Approx(1.0 / m).epsilon(1e-6));
    ref += std::log(m);
  }
  CHECK(sl == Approx(ref).margin(1e-5));
  CHECK(out[102] == 0.0f);  // padding stays padding
  CHECK(out[103] == 0.0f);
  // The row alone (without Σ ln m): the same entries.
  std::vector<float> values(104, -1.0f);
  estimate::ride_row_values_f(r.x.data(), ramp.data(), 104, c, rs, values.data());
  for (std::size_t b = 0; b < 104; ++b) CHECK(values[b] == out[b]);
}

TEST_CASE("the whole-ride float kernel equals its row made first", "[estimate]") {
  // The last two: no padding at all, and padding over more than one block of eight.
  for (const auto& [nb, ns] : {std::pair<std::size_t, std::size_t>{102, 104}, {51, 56}, {5, 8}, {16, 16}, {5, 24}}) {
    for (const double n0 : {1e-9, 1e-6, 1e-3}) {
      const Row r = make_row(nb, ns, 2.0, n0, 21 + nb);
      std::vector<float> ramp(ns, 0.0f), row(ns, 0.0f);
      for (std::size_t b = 0; b < nb; ++b) ramp[b] = static_cast<float>(3e-5 * (1 + 0.02 * static_cast<double>(b)));
      for (const double c : {1.0, 0.6, 0.0}) {  // cruise only, mixed, ramps only
        const double rs = 1 - c;
        const double sl = estimate::ride_row_f(r.x.data(), ramp.data(), ns, c, rs, row.data());
        for (const double a : {0.3, 2.0, 40.0}) {
          const auto made = estimate::level_terms_f(row.data(), r.pf.data(), nb, ns, std::log(a), n0, sl);
          const auto fused = estimate::level_terms_ride_f(r.x.data(), ramp.data(), c, rs, r.pf.data(), nb, ns, std::log(a), n0, r.sum_ln_m);
          double scale = 0;
          for (std::size_t b = 0; b < nb; ++b) scale += std::fabs(std::log(a / row[b] + n0)) + 1;
          CHECK(std::fabs(fused.nll - made.nll) < 4e-6 * scale);
          CHECK(std::fabs(fused.g - made.g) < 2e-6 * static_cast<double>(nb) * (1 + std::fabs(made.g)));
          CHECK(std::fabs(fused.h - made.h) < 2e-6 * static_cast<double>(nb) * (1 + std::fabs(made.h)));
        }
      }
    }
  }
}

TEST_CASE("the three-row whole-ride kernel gives each row's level_terms_ride_f", "[estimate]") {
  const std::size_t nb = 51, ns = 56;
  const double n0 = 1e-6, c = 0.4, rs = 0.6;
  const Row rows[3] = {make_row(nb, ns, 2.0, n0, 31), make_row(nb, ns, 0.5, n0, 32), make_row(nb, ns, 9.0, n0, 33)};
  std::vector<float> ramps[3];
  for (int r = 0; r < 3; ++r) {
    ramps[r].assign(ns, 0.0f);
    for (std::size_t b = 0; b < nb; ++b) ramps[r][b] = static_cast<float>(1e-5 * (1 + r + 0.03 * static_cast<double>(b)));
  }
  const float* x[3] = {rows[0].x.data(), rows[1].x.data(), rows[2].x.data()};
  const float* ramp[3] = {ramps[0].data(), ramps[1].data(), ramps[2].data()};
  const double log_a[3] = {std::log(1.7), std::log(0.4), std::log(12.0)};
  estimate::LevelTerms t[3];
  const double sl[3] = {rows[0].sum_ln_m, rows[1].sum_ln_m, rows[2].sum_ln_m};
  estimate::level_terms_ride_f3(x, ramp, c, rs, rows[0].pf.data(), nb, ns, log_a, n0, sl, t);
  for (int r = 0; r < 3; ++r) {
    const auto one = estimate::level_terms_ride_f(x[r], ramp[r], c, rs, rows[0].pf.data(), nb, ns, log_a[r], n0, sl[r]);
    CHECK(t[r].nll == Approx(one.nll).epsilon(1e-5));
    CHECK(std::fabs(t[r].g - one.g) < 2e-6 * static_cast<double>(nb) * (1 + std::fabs(one.g)));
    CHECK(std::fabs(t[r].h - one.h) < 2e-6 * static_cast<double>(nb) * (1 + std::fabs(one.h)));
  }
}

TEST_CASE("the kernels on packed rows give the float kernels' terms on the rows decoded", "[estimate]") {
  for (const auto& [nb, ns] : {std::pair<std::size_t, std::size_t>{102, 104}, {16, 16}, {5, 24}}) {
    const double n0 = 1e-6, c = 0.6, rs = 0.4;
    const Row r = make_row(nb, ns, 2.0, n0, 41 + nb);
    std::vector<float> ramp(ns, 0.0f);
    for (std::size_t b = 0; b < nb; ++b) ramp[b] = static_cast<float>(3e-5 * (1 + 0.02 * static_cast<double>(b)));
    // Packed as the speed table packs its fine rows, and decoded again.
    auto pack = [&](const std::vector<float>& v, std::vector<std::uint16_t>* out, std::vector<float>* decoded) {
      out->resize(v.size());
      const estimate::PackedRow row{out->data(), estimate::pack_entries(v.data(), v.size(), out->data())};
      decoded->resize(v.size());
      for (std::size_t b = 0; b < v.size(); ++b) (*decoded)[b] = row[b];
      return row;
    };
    std::vector<std::uint16_t> xp, rp;
    std::vector<float> xd, rd;
    const estimate::PackedRow x = pack(r.x, &xp, &xd), rr = pack(ramp, &rp, &rd);
    for (std::size_t b = nb; b < ns; ++b) CHECK(xd[b] == 0.0f);  // padding stays padding
    double sl = 0;
    for (std::size_t b = 0; b < nb; ++b) sl -= std::log(static_cast<double>(xd[b]));
    auto same = [](const estimate::LevelTerms& a, const estimate::LevelTerms& b) {
      CHECK(a.nll == Approx(b.nll).epsilon(1e-12));
      CHECK(a.g == Approx(b.g).epsilon(1e-9).margin(1e-9));
      CHECK(a.h == Approx(b.h).epsilon(1e-9).margin(1e-9));
    };
    for (const double a : {0.3, 2.0, 40.0}) {
      same(estimate::level_terms_f(x, r.pf.data(), nb, ns, std::log(a), n0, sl), estimate::level_terms_f(xd.data(), r.pf.data(), nb, ns, std::log(a), n0, sl));
      same(estimate::level_terms_ride_f(x, rr, c, rs, r.pf.data(), nb, ns, std::log(a), n0, sl),
           estimate::level_terms_ride_f(xd.data(), rd.data(), c, rs, r.pf.data(), nb, ns, std::log(a), n0, sl));
    }
    std::vector<float> made_p(ns, -1.0f), made_f(ns, -1.0f);
    CHECK(estimate::ride_row_f(x, rr, ns, c, rs, made_p.data()) == Approx(estimate::ride_row_f(xd.data(), rd.data(), ns, c, rs, made_f.data())).epsilon(1e-12));
    for (std::size_t b = 0; b < ns; ++b) CHECK(made_p[b] == made_f[b]);
    std::vector<float> values_p(ns, -1.0f);
    estimate::ride_row_values_f(x, rr, ns, c, rs, values_p.data());
    for (std::size_t b = 0; b < ns; ++b) CHECK(values_p[b] == made_p[b]);
  }
}
