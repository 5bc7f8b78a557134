#pragma once
// The speed table's fine rows in 16 bits an entry instead of a float's 32, so that a search reads
// half the bytes per grid point (the rows come mostly from L3 or memory: docs/performance.md).
//
// Format: a non-negative float x as the 16 bits of x/scale above the float's bit 13 — 6 bits of
// exponent and 10 of mantissa, no sign —, rounded to nearest: a relative error of at most 2^-11
// (4.9e-4). Decoding is exact and cheap, integer shift and one multiply: bits(h << 13)·scale.
// One scale (a power of two) for a part of the rows — the speed table packs each load's rows at
// their own —, set from the part's largest entry: 0 stays 0 (the rows' padding), and every entry
// from about largest/2^61 up to the largest is kept to that relative error; smaller ones become
// that smallest. (The default car's 1/m_k span 7.4e10 ≈ 2^36 over its whole table, its ramp rows
// 2.5e8.)

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace paxsense::estimate {

// A packed row: entries v[0, n) decode to unpack(v[k])·scale.
struct PackedRow {
  const std::uint16_t* v;
  float scale;
  float operator[](std::size_t k) const { return std::bit_cast<float>(static_cast<std::uint32_t>(v[k]) << 13) * scale; }
};

// The scale for entries up to max_value (> 0, finite): a power of two with max_value/scale
// < 2^-64, so that rounding cannot carry past the format's top exponent. (max_value is taken
// within [2^-60, 2^63): the scale stays a normal float; the packer clamps entries to 2^63.)
inline float packed_scale(double max_value) {
  int e = 0;
  std::frexp(std::clamp(max_value, 0x1p-60, 0x1.fffffp62), &e);  // max_value < 2^e, e ≤ 63
  return std::ldexp(1.0f, e + 64);
}

// x ≥ 0 packed at `scale` (packed_scale of the part's largest entry).
inline std::uint16_t pack_entry(double x, float scale) {
  if (!(x > 0)) return 0;
  const double r = std::min(x / static_cast<double>(scale), 0x1p-64);
  if (r < 0x1p-126) return std::uint16_t{1} << 10;  // the smallest: exponent field 1, mantissa 0
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(static_cast<float>(r));
  const std::uint32_t h = (bits + (std::uint32_t{1} << 12)) >> 13;
  return static_cast<std::uint16_t>(h > 0xffffu ? 0xffffu : h);
}

// The entries x[0, n) (≥ 0) packed into out[0, n) at the scale their largest sets, but at most
// 2^60 times their smallest positive one: an entry beyond that is kept at that bound instead of
// pushing every other entry out of the format's range. (In the speed table's rows of 1/m_k the
// largest entries are a model's nulls, where a·m_k is far below the noise floor anyway; its ramp
// rows, blurred by the ramps, span about 2.5e8 for the default car, far inside the range.)
// Returns the scale.
inline float pack_entries(const float* x, std::size_t n, std::uint16_t* out) {
  double top = 0, low = HUGE_VAL;
  for (std::size_t k = 0; k < n; ++k)
    if (x[k] > 0) top = std::max(top, static_cast<double>(x[k])), low = std::min(low, static_cast<double>(x[k]));
  if (top > 0) top = std::min(top, std::ldexp(low, 60));
  const float scale = packed_scale(top > 0 ? top : 1.0);
  for (std::size_t k = 0; k < n; ++k) out[k] = pack_entry(x[k], scale);
  return scale;
}

}  // namespace paxsense::estimate
