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

}  // namespace paxsense::estimate
