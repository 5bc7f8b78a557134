#include "common/estimate/packed_row.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

using namespace paxsense;

TEST_CASE("packed rows keep entries to 2^-11 over 2^62 below their scale's top", "[estimate]") {
  const double top = 2.35e6;  // the default car's largest 1/m_k
  const float scale = estimate::packed_scale(top);
  CHECK(std::ilogb(scale) == std::ilogb(top) + 65);  // a power of two, top/scale below 2^-64
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> exponent(std::log(top) - 61 * std::log(2.0), std::log(top));
  std::vector<std::uint16_t> v(1000);
  std::vector<double> x(v.size());
  for (std::size_t k = 0; k < v.size(); ++k) x[k] = std::exp(exponent(rng)), v[k] = estimate::pack_entry(x[k], scale);
  x[0] = top, v[0] = estimate::pack_entry(top, scale);  // the largest itself
  const estimate::PackedRow row{v.data(), scale};
  double worst = 0;
  for (std::size_t k = 0; k < v.size(); ++k) worst = std::max(worst, std::fabs(static_cast<double>(row[k]) / x[k] - 1.0));
  CHECK(worst <= std::ldexp(1.0, -11) * (1 + 1e-6));
  CHECK(worst > std::ldexp(1.0, -13));  // rounded to 10 bits, not kept whole
}

TEST_CASE("packed rows keep zero, and clamp what lies outside their range", "[estimate]") {
  const float scale = estimate::packed_scale(1.0);
  CHECK(estimate::pack_entry(0.0, scale) == 0);
  CHECK(estimate::pack_entry(-1.0, scale) == 0);
  std::uint16_t v[4] = {estimate::pack_entry(0.0, scale), estimate::pack_entry(1e-30, scale), estimate::pack_entry(1e9, scale),
                        estimate::pack_entry(1.0, scale)};
  const estimate::PackedRow row{v, scale};
  CHECK(row[0] == 0.0f);
  // Below the range: the smallest entry, 2^-126 of the scale (2^-61 here), never 0 (0 is padding).
  CHECK(row[1] > 0.0f);
  CHECK(row[1] == Approx(std::ldexp(1.0, -61)).epsilon(1e-6));
  // Above it: the format's top, 2^-64 of the scale (here 2).
  CHECK(row[2] == Approx(2.0).epsilon(1e-6));
  CHECK(row[3] == 1.0f);
  // A scale stays a normal float whatever the part's largest entry.
  CHECK(std::isnormal(estimate::packed_scale(1e300)));
  CHECK(std::isnormal(estimate::packed_scale(1e-300)));
  CHECK(std::isnormal(estimate::packed_scale(0.0)));
}

TEST_CASE("a part's scale is set by its largest entry, but at most 2^60 above its smallest", "[estimate]") {
  std::vector<float> x = {0.0f, 3e-5f, 1.0f, 2.35e6f};
  std::vector<std::uint16_t> v(x.size());
  float scale = estimate::pack_entries(x.data(), x.size(), v.data());
  CHECK(scale == estimate::packed_scale(2.35e6));
  const estimate::PackedRow row{v.data(), scale};
  CHECK(row[0] == 0.0f);
  for (std::size_t k = 1; k < x.size(); ++k) CHECK(std::fabs(row[k] / x[k] - 1.0f) <= std::ldexp(1.0f, -11) * 1.000001f);
  // An entry 2^70 above the smallest (a model's null) is kept at the bound; the rest keep their
  // precision instead of falling below the range.
  x.push_back(std::ldexp(3e-5f, 70));
  v.resize(x.size());
  scale = estimate::pack_entries(x.data(), x.size(), v.data());
  CHECK(scale == estimate::packed_scale(std::ldexp(3e-5, 60)));
  const estimate::PackedRow capped{v.data(), scale};
  for (std::size_t k = 1; k + 1 < x.size(); ++k) CHECK(std::fabs(capped[k] / x[k] - 1.0f) <= std::ldexp(1.0f, -11) * 1.000001f);
  CHECK(capped[x.size() - 1] >= std::ldexp(3e-5f, 60));
  CHECK(capped[x.size() - 1] <= std::ldexp(3e-5f, 62));
}
