// The table search's profile and interval (table_search.hpp): step 3, the exact likelihood
// profiled over speed and walked over loads from the best point until it rises past the
// interval's threshold on both sides; step 4, the estimate at the profile's vertex and the
// interval where it crosses the threshold.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <utility>

#include "common/estimate/table_search.hpp"

namespace paxsense::estimate::detail {
namespace {

// The profile walk: a profiled load every kWalkPointsPerSide-th of the profile's predicted
// half-width, at most kMaxWalkStride grid loads apart; on spectra of few averages every
// kFewWalkPointsPerSide-th, at most kFewMaxWalkStride apart.
constexpr double kWalkPointsPerSide = 3;
constexpr long kMaxWalkStride = 3;
constexpr double kFewWalkPointsPerSide = 2;
constexpr long kFewMaxWalkStride = 4;

// Vertex of the parabola through (−1, a), (0, b), (1, c): offset in [−1, 1] and value.
std::pair<double, double> parabola_min(double a, double b, double c) {
  const double den = a - 2 * b + c;
  if (!(den > 0)) return a < c ? std::pair{-1.0, std::min(a, b)} : std::pair{1.0, std::min(b, c)};
  const double x = std::clamp(0.5 * (a - c) / den, -1.0, 1.0);
  return {x, b + 0.5 * (c - a) * x + 0.5 * den * x * x};
}

}  // namespace

// 3. The exact likelihood around the best grid point, profiled over speed: at each load the walk
//    visits (every grid load, or every stride-th, below), a parabola through three speed points
//    (moved along while its minimum is at an end), from the speed the last profile ended at
//    (ridge_). Each load's fits start from the level its neighbour ended at, extrapolated along
//    the walk (the walk alternates between the interval's two ends, whose levels differ; started
//    from the other end's level instead, estimator_bench took 1.63 kernel calls per exact fit for
//    cruise spectra and 1.38 for whole rides, against 1.44 and 1.04).
const Point& TableSearch::profile(std::size_t j, double log_level) {
  auto& prof = scratch_.prof;
  if (scratch_.done[j]) return prof[j];
  fit_.start_from(log_level);
  std::size_t c = std::clamp<std::size_t>(ridge_, 1, nv_ - 2);
  double a = fit_.exact(c - 1, j), b = fit_.exact(c, j), d = fit_.exact(c + 1, j);
  for (int moves = 0; moves < 6; ++moves) {
    if (a < b && c > 1) {
      --c, d = b, b = a, a = fit_.exact(c - 1, j);
    } else if (d < b && c + 2 < nv_) {
      ++c, a = b, b = d, d = fit_.exact(c + 1, j);
    } else {
      break;
    }
  }
  const auto [x, v] = parabola_min(a, b, d);
  ridge_ = c;
  scratch_.done[j] = 1;
  return prof[j] = Point{v, static_cast<double>(c) + x, fit_.log_level()};
}

// The profiled load next to j in direction dir within [lo, hi] (at most a stride away), or j.
long TableSearch::next(long j, int dir) const {
  for (long k = 1; k <= stride_; ++k) {
    const long nj = j + dir * k;
    if (nj < lo_ || nj > hi_) break;
    if (scratch_.done[nj]) return nj;
  }
  return j;
}

// The level for the load after j in direction dir: j's, extrapolated along the walk's last step.
double TableSearch::start_at(long j, int dir) const {
  const long back = next(j, -dir);
  const auto& prof = scratch_.prof;
  const double la = prof[j].log_level;
  return back != j ? 2 * la - prof[back].log_level : la;
}

void TableSearch::walk() {
  auto& prof = scratch_.prof;
  prof.resize(nn_);  // (an entry is read only once done[] says profile() wrote it)
  scratch_.done.assign(nn_, 0);
  ridge_ = bi_;
  const std::size_t j0 = bj_ > jlo_ ? bj_ - 1 : bj_, j1 = bj_ < jhi_ ? bj_ + 1 : bj_;
  const std::size_t i0 = bi_ > 0 ? bi_ - 1 : bi_, i1 = bi_ + 1 < nv_ ? bi_ + 1 : bi_;
  inflation_ = fit_.load_variance_inflation(bi_, bj_, i0, i1, j0, j1, best_level_, s_);
  // (The information per passenger² of the car: scale² that per table load².)
  threshold_ = est_.interval_threshold(s_, inflation_.f, scale_ * scale_ * inflation_.information, to_car(t_.load(bj_)), &cal_sd_);
  // The walk's stride in load grid steps: one, or more where the profile is predicted wide, by its
  // curvature alone: the half-width at which −ℓ, rising by I·Δ²/2, reaches the 95 % level with the
  // fit's inflation F (opt_.interval_threshold · F; not the interval's own threshold, whose
  // factors for whole rides, few segments and the calibration widen the walk, not its stride).
  // Every kWalkPointsPerSide-th of that half-width a profiled load, up to kMaxWalkStride apart. On
  // estimator_bench's spectra (the default car's table, loads 1.2 passengers apart): a ride's first
  // interim summary (two Welch averages) predicts 5–12 loads (strides of 1–3 at a third of that,
  // 2 for 100 of 144; it takes a half, below), and walks about twice as far with its interval's
  // factors (whole ride 2.25, few segments 1.6); whole rides and interim spectra 40 s in (3–8
  // averages) 3–6 loads (one); cruise spectra of 3–8 averages 3–11 (one for 43 of 49), of more 1–4
  // (one).
  const double info_step = inflation_.information * n_step_ * n_step_;
  const double half_width_steps = info_step > 0 ? std::sqrt(2 * opt_.interval_threshold * inflation_.f / info_step) : 0.0;
  // Spectra of few averages: a profiled load every half of that half-width, up to
  // kFewMaxWalkStride apart (strides of 2–4 there; the profile, one wide basin, is near enough a
  // parabola over that reach that the vertex and the crossings, parabolas through points a stride
  // apart, stay put): 78.3 → 53.5 fine rows on estimator_bench's 20 s summaries; estimator_accuracy
  // 20 s in, with the coarse stride (table_search.cpp), MAE 12.44 → 12.48 and 11.58 → 11.57 on two
  // seeds, RMSE 17.15 → 17.19 and 15.04 → 15.03, coverage 94.6 → 94.7 % and 95.3 %
  // (docs/accuracy.md).
  stride_ = std::clamp<long>(static_cast<long>(half_width_steps / (few_ ? kFewWalkPointsPerSide : kWalkPointsPerSide)), 1,
                             few_ ? kFewMaxWalkStride : kMaxWalkStride);
  jm_ = bj_;
  profile(jm_, std::log(best_level_));
  // Walk down and up from the best load until the profile rises past the threshold; a lower
  // value found on the way becomes the centre, and the walk goes on from it. (The walk went on to
  // threshold + 1 before: 7 exact-phase kernel calls more per estimate for no estimate or interval
  // changed on estimator_bench's 24 rides; see TableFit::exact, table_fit.hpp, for the accuracy
  // tables.)
  lo_ = static_cast<long>(jm_), hi_ = static_cast<long>(jm_);
  for (int guard = 0; guard < static_cast<int>(nn_) * 2; ++guard) {
    const double floor = prof[jm_].nll;
    const long lo_next = std::max(lo_ - stride_, static_cast<long>(jlo_)), hi_next = std::min(hi_ + stride_, static_cast<long>(jhi_));
    for (long j : {lo_next, hi_next})
      if (j != lo_ && j != hi_)
        for (long d = -1; d <= 1; ++d)
          fit_.prefetch(clamp_i(std::lround(prof[j == lo_next ? lo_ : hi_].speed_index) + d), static_cast<std::size_t>(j));
    bool grew = false;
    if (lo_ > static_cast<long>(jlo_) && prof[lo_].nll - floor <= threshold_) {
      ridge_ = static_cast<std::size_t>(std::lround(prof[lo_].speed_index));
      const double from = start_at(lo_, -1);
      lo_ = lo_next;
      if (profile(static_cast<std::size_t>(lo_), from).nll < prof[jm_].nll) jm_ = static_cast<std::size_t>(lo_);
      grew = true;
    }
    if (hi_ < static_cast<long>(jhi_) && prof[hi_].nll - floor <= threshold_) {
      ridge_ = static_cast<std::size_t>(std::lround(prof[hi_].speed_index));
      const double from = start_at(hi_, +1);
      hi_ = hi_next;
      if (profile(static_cast<std::size_t>(hi_), from).nll < prof[jm_].nll) jm_ = static_cast<std::size_t>(hi_);
      grew = true;
    }
    if (!grew) break;
  }
}

// Where the profile crosses level_at walking from jm in direction dir: by a parabola through the
// points around the crossing (linear where that fails), or the walk's end when it never crosses.
// (With a stride, the points a stride apart; linear where the walk's last step to the bound was
// shorter.) In table loads.
double TableSearch::crossing(int dir, double level_at) const {
  const auto& prof = scratch_.prof;
  long j = static_cast<long>(jm_);
  while (true) {
    const long nj = next(j, dir);
    if (nj == j) return dir < 0 ? t_.load(static_cast<std::size_t>(lo_)) : t_.load(static_cast<std::size_t>(hi_));
    if (prof[nj].nll > level_at) break;
    j = nj;
  }
  // Crossing between j (inside) and jo (outside), h loads apart.
  const long jo = next(j, dir), h = std::labs(jo - j);
  const double yi = prof[j].nll, yo = prof[jo].nll;
  double x = (level_at - yi) / (yo - yi);  // linear, in [0, 1]
  const long jb = next(j, -dir);           // a third point further inside, when there is one
  if (jb != j && std::labs(j - jb) == h) {
    // Parabola through (−1, yb), (0, yi), (1, yo): y = yi + β x + γ x².
    const double yb = prof[jb].nll;
    const double gam = 0.5 * (yo + yb) - yi, beta = 0.5 * (yo - yb);
    if (gam > 0) {
      const double disc = beta * beta + 4 * gam * (level_at - yi);
      if (disc >= 0) {
        const double r = (-beta + std::sqrt(disc)) / (2 * gam);
        if (r >= 0 && r <= 1) x = r;
      }
    }
  }
  return t_.load(static_cast<std::size_t>(j)) + dir * x * static_cast<double>(h) * n_step_;
}

// 4. Estimate: the vertex of the parabola through the profile's three lowest grid points (a
//    stride apart); interval: where the profile crosses vertex + threshold (crossing), widened
//    to the other speed modes that fit alike; the fit's level, deviance and work at the estimate.
Estimate TableSearch::finish() {
  const auto& prof = scratch_.prof;
  Estimate e;
  double vertex = prof[jm_].nll, n_hat = t_.load(jm_), speed_index = prof[jm_].speed_index;
  const long jm_l = static_cast<long>(jm_), below = next(jm_l, -1), above = next(jm_l, +1);
  if (below != jm_l && above != jm_l && jm_l - below == above - jm_l) {
    const auto [x, v] = parabola_min(prof[below].nll, prof[jm_].nll, prof[above].nll);
    vertex = v;
    n_hat = t_.load(jm_) + x * static_cast<double>(above - jm_l) * n_step_;
    const long side = x < 0 ? below : above;
    speed_index += std::fabs(x) * (prof[side].speed_index - prof[jm_].speed_index);
  }
  const double level_at = vertex + threshold_;
  e.passengers = in_range(n_hat);
  e.passengers_low = std::min(in_range(crossing(-1, level_at)), e.passengers);
  e.passengers_high = std::max(in_range(crossing(+1, level_at)), e.passengers);
  widen_to_modes(scratch_.modes, level_at, &e);
  if (opt_.average_speed_modes) average_over_modes(scratch_.modes, vertex, inflation_.f, &e);
  e.speed_kmh = t_.speed_at(speed_index) * 3.6;
  const double at_estimate = fit_.exact(static_cast<std::size_t>(std::lround(prof[jm_].speed_index)), jm_, &e.track_level);
  e.deviance_per_bin = fit_.deviance(at_estimate, jm_, fit_.log_level()) / static_cast<double>(t_.bins());
  e.track_level /= scale_ * scale_;
  e.neg_log_likelihood = vertex;
  e.variance_inflation = inflation_.f;
  e.calibration_sd = cal_sd_;
  e.at_bound = e.passengers < 0.5 || e.passengers > kMaxPassengers - 0.5;
  e.work = fit_.work();
  e.ramps = fit_.ramps();
  return e;
}

}  // namespace paxsense::estimate::detail
