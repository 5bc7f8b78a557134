#pragma once
// Internal to the likelihood kernels (level_terms_scan.cpp): 32-byte vectors of T (8 floats;
// GCC/Clang vector extensions: AVX registers in the x86-64-v3 and -v4 clones, pairs of SSE or
// NEON registers otherwise) and the per-bin work of level_terms.hpp for one group of lanes. In an
// anonymous namespace on purpose: a translation unit that includes it is built with its own
// floating-point flags and keeps its own copy.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "common/estimate/packed_row.hpp"

namespace paxsense::estimate {
namespace {

template <class T>
struct Vec;
template <>
struct Vec<float> {
  typedef float V __attribute__((vector_size(32)));
  typedef std::uint32_t U __attribute__((vector_size(32)));
  static constexpr int kMantBits = 23, kBias = 127;
  static constexpr float kTiny = 1e-30f;  // pr in [1, 2) times kTiny stays a normal float
};

template <class T>
struct Lanes {
  using V = typename Vec<T>::V;
  using U = typename Vec<T>::U;
  using Bits = std::remove_reference_t<decltype(U{}[0])>;
  static constexpr std::size_t kWidth = 32 / sizeof(T);

  // Sums of w, u, u·w and u²(2w − 1), and the running product of u with its binary exponents.
  V sw{}, su{}, suw{}, sh{}, pr = V{} + T(1);
  U ex{};

  // kWidth entries of a row from entry c0: a float row's, or a packed row's decoded
  // (packed_row.hpp: the 16 bits widened with zeros — one vpmovzxwd on AVX2 —, shifted into a
  // float's exponent and mantissa, times the scale). (Vectors go by pointer and reference, not
  // by value: a 32-byte vector passed by value has a different ABI with and without AVX.)
  [[gnu::always_inline]] static void load(const float* x, std::size_t c0, V* v) { std::memcpy(v, x + c0, sizeof *v); }
  [[gnu::always_inline]] static void load(const PackedRow& x, std::size_t c0, V* v) {
    static_assert(sizeof(U) == 32 && std::endian::native == std::endian::little);
    typedef std::uint16_t H __attribute__((vector_size(16)));
    typedef std::uint16_t H2 __attribute__((vector_size(32)));
    H h, zero{};
    std::memcpy(&h, x.v + c0, sizeof h);
    const H2 wide = __builtin_shufflevector(h, zero, 0, 8, 1, 8, 2, 8, 3, 8, 4, 8, 5, 8, 6, 8, 7, 8);
    *v = reinterpret_cast<V>(reinterpret_cast<U>(wide) << 13) * x.scale;
  }

  // pr ← pr·f, brought back to [1, 2) by its binary exponent, which goes to ex (raw: the bias,
  // kBias per call and lane, is taken off by the caller). f ≥ kTiny, pr·f below T's maximum.
  [[gnu::always_inline]] void mul(const V& f) {
    const U bits = reinterpret_cast<U>(pr * f);
    ex += bits >> Vec<T>::kMantBits;
    constexpr Bits mant = (Bits{1} << Vec<T>::kMantBits) - 1, one = Bits{Vec<T>::kBias} << Vec<T>::kMantBits;
    pr = reinterpret_cast<V>((bits & mant) | one);
  }

  // The bins [c0, c0 + kWidth) of row x (float or packed) and p at level a above the noise
  // floor n0.
  template <class Row>
  [[gnu::always_inline]] void add_bins(const Row& x, const T* p, std::size_t c0, T a_s, T n0_s) {
    const V a = V{} + a_s, n0 = V{} + n0_s;
    V pb, xb;
    std::memcpy(&pb, p + c0, sizeof pb);
    load(x, c0, &xb);
    const V q = T(1) / (a + n0 * xb);
    const V u = a * q, w = pb * xb * q;
    add(u, w, u > Vec<T>::kTiny ? u : V{} + Vec<T>::kTiny);
  }

  // A whole ride's bins, its model row made on the fly: m = c/x + r·ramp (x: 1/m_c of the
  // cruise row, 0 in the padding; ramp: the ramp-averaged m), with one division per bin by
  // writing E = a m + n0 as D/x, D = a c + (a r·ramp + n0) x: q = 1/E = x/D, u = a m q =
  // a (c + r·ramp·x)/D, w = p x/D; and the running product over D (kept ≥ kTiny) instead of
  // E/a (Σ ln E = Σ ln D + Σ ln m_c, the cruise row's Σ ln m_c known). Padding lanes add u = 1,
  // w = 0 and a factor 1, as in add_bins; Padded false: a block of bins only, which then needs
  // no selects.
  template <bool Padded, class Row>
  [[gnu::always_inline]] void add_ride_bins(const Row& x, const Row& ramp, const T* p, std::size_t c0, T c_s, T r_s, T a_s, T n0_s) {
    const V n0 = V{} + n0_s, ac = V{} + a_s * c_s, ar = V{} + a_s * r_s;
    V pb, xb, rb;
    std::memcpy(&pb, p + c0, sizeof pb);
    load(x, c0, &xb);
    load(ramp, c0, &rb);
    V d = ac + (ar * rb + n0) * xb;
    d = d > Vec<T>::kTiny ? d : V{} + Vec<T>::kTiny;
    const V id = T(1) / d;
    const V u = (ac + ar * rb * xb) * id, w = pb * xb * id;
    if constexpr (Padded) {
      const auto valid = xb > T(0);
      add(valid ? u : V{} + T(1), valid ? w : V{}, valid ? d : V{} + T(1));
    } else {
      add(u, w, d);
    }
  }
  // The block at c0 of a row of nb bins through add_ride_bins, with selects if it holds padding.
  template <class Row>
  [[gnu::always_inline]] void add_ride_block(const Row& x, const Row& ramp, const T* p, std::size_t c0, std::size_t nb, T c_s, T r_s, T a_s, T n0_s) {
    if (c0 + kWidth <= nb)
      add_ride_bins<false>(x, ramp, p, c0, c_s, r_s, a_s, n0_s);
    else
      add_ride_bins<true>(x, ramp, p, c0, c_s, r_s, a_s, n0_s);
  }

  // One block's u and w into the sums, and its factor into the running product.
  [[gnu::always_inline]] void add(const V& u, const V& w, const V& factor) {
    sw += w;
    su += u;
    suw += u * w;
    sh += u * u * (T(2) * w - T(1));
    mul(factor);
  }
};

// Over ns bins: Σ w, g = Σ u(1 − w), h = g + Σ u²(2w − 1), and Σ ln u as prod · 2^exp2 (prod
// in [1, 4^kWidth)).
template <class T>
struct LevelSums {
  double w, g, h;
  T prod;
  std::int64_t exp2;
};
// The lanes' sums combined into one LevelSums over ns bins.
template <class T>
[[gnu::always_inline]] inline LevelSums<T> combine(const typename Lanes<T>::V& sw, const typename Lanes<T>::V& sg, const typename Lanes<T>::V& sh,
                                                   const typename Lanes<T>::V& pr, const typename Lanes<T>::U& ex, std::size_t ns) {
  LevelSums<T> s{0, 0, 0, T(1), -Vec<T>::kBias * static_cast<std::int64_t>(ns)};  // the bias, once per bin
  T w = 0, g = 0, h = 0;
  for (std::size_t l = 0; l < Lanes<T>::kWidth; ++l) {
    w += sw[l], g += sg[l], h += sh[l];
    s.prod *= pr[l];
    s.exp2 += static_cast<std::int64_t>(ex[l]);
  }
  s.w = static_cast<double>(w), s.g = static_cast<double>(g), s.h = static_cast<double>(h) + s.g;
  return s;
}

// One row: two groups of lanes taking alternate blocks of bins (so that each sum's chain of
// additions is half as long), combined; block(lanes, c0) adds the bins [c0, c0 + kWidth).
template <class T, class Block>
[[gnu::always_inline]] inline LevelSums<T> two_groups(std::size_t ns, Block&& block) {
  constexpr std::size_t W = Lanes<T>::kWidth;
  Lanes<T> A, B;
  std::size_t c0 = 0;
  for (; c0 + 2 * W <= ns; c0 += 2 * W) {
    block(A, c0);
    block(B, c0 + W);
  }
  if (c0 < ns) block(A, c0);
  return combine<T>(A.sw + B.sw, (A.su - A.suw) + (B.su - B.suw), A.sh + B.sh, A.pr * B.pr, A.ex + B.ex, ns);
}

// R rows side by side, one group of lanes each, so that the rows' chains of additions run
// together; block(lanes, r, c0) adds row r's bins [c0, c0 + kWidth).
template <class T, int R, class Block>
[[gnu::always_inline]] inline void rows_together(std::size_t ns, LevelSums<T>* out, Block&& block) {
  Lanes<T> L[R];
  for (std::size_t c0 = 0; c0 < ns; c0 += Lanes<T>::kWidth)
    for (int r = 0; r < R; ++r) block(L[r], r, c0);
  for (int r = 0; r < R; ++r) out[r] = combine<T>(L[r].sw, L[r].su - L[r].suw, L[r].sh, L[r].pr, L[r].ex, ns);
}

// The model row x (float or packed) against p at level a.
template <class T, class Row>
[[gnu::always_inline]] inline LevelSums<T> level_sums(const Row& x, const T* p, std::size_t ns, T a, T n0) {
  return two_groups<T>(ns, [&](Lanes<T>& l, std::size_t c0) __attribute__((always_inline)) { l.add_bins(x, p, c0, a, n0); });
}

// The same over a whole ride's rows (Lanes::add_ride_bins); prod · 2^exp2 is then Π D.
template <class T, class Row>
[[gnu::always_inline]] inline LevelSums<T> level_sums_ride(const Row& x, const Row& ramp, const T* p, std::size_t nb, std::size_t ns, T c, T r, T a,
                                                           T n0) {
  return two_groups<T>(ns, [&](Lanes<T>& l, std::size_t c0)
                               __attribute__((always_inline)) { l.add_ride_block(x, ramp, p, c0, nb, c, r, a, n0); });
}

// R rows x[r] against the same p (read once for all), row r at its own level a[r].
template <class T, int R>
[[gnu::always_inline]] inline void level_sums_rows(const float* const* x, const T* p, std::size_t ns, const T* a, T n0, LevelSums<T>* out) {
  rows_together<T, R>(ns, out, [&](Lanes<T>& l, int r, std::size_t c0) __attribute__((always_inline)) { l.add_bins(x[r], p, c0, a[r], n0); });
}

// The same for R whole-ride rows (x[r], ramp[r]) of one ride profile (shares c, rr).
template <class T, int R>
[[gnu::always_inline]] inline void level_sums_ride_rows(const float* const* x, const float* const* ramp, const T* p, std::size_t nb, std::size_t ns, T c,
                                                        T rr, const T* a, T n0, LevelSums<T>* out) {
  rows_together<T, R>(ns, out, [&](Lanes<T>& l, int r, std::size_t c0) __attribute__((always_inline)) {
    l.add_ride_block(x[r], ramp[r], p, c0, nb, c, rr, a[r], n0);
  });
}

}  // namespace
}  // namespace paxsense::estimate
