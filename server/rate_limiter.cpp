#include "server/rate_limiter.hpp"

#include <algorithm>

namespace paxsense::server {

RateLimiter::RateLimiter(double rate, double burst, std::size_t max_keys) : rate_(rate), burst_(std::max(1.0, burst)), max_keys_(max_keys) {}

double RateLimiter::take(const std::string& key) {
  if (rate_ <= 0) return 0;
  const auto now = std::chrono::steady_clock::now();
  std::lock_guard l(mu_);
  if (buckets_.size() >= max_keys_) {
    // Drop buckets that have refilled completely: they carry no state.
    for (auto it = buckets_.begin(); it != buckets_.end();) {
      const double t = it->second.tokens + rate_ * std::chrono::duration<double>(now - it->second.at).count();
      it = t >= burst_ ? buckets_.erase(it) : std::next(it);
    }
    if (buckets_.size() >= max_keys_) buckets_.clear();
  }
  auto [it, fresh] = buckets_.try_emplace(key, Bucket{burst_, now});
  Bucket& b = it->second;
  if (!fresh) {
    b.tokens = std::min(burst_, b.tokens + rate_ * std::chrono::duration<double>(now - b.at).count());
    b.at = now;
  }
  if (b.tokens >= 1.0) {
    b.tokens -= 1.0;
    return 0;
  }
  return (1.0 - b.tokens) / rate_;
}

}  // namespace paxsense::server
