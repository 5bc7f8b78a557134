#pragma once
// Token-bucket rate limits by key (a client address, a credential). Each key may make `rate`
// requests per second on average and `burst` at once. Thread-safe; memory is bounded by
// forgetting idle keys (a full bucket is the same as no entry).

#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>
#include <unordered_map>

namespace paxsense::server {

class RateLimiter {
 public:
  RateLimiter(double rate_per_s, double burst, std::size_t max_keys = 100000);
  // Takes one token for key. Returns 0 when allowed, else the seconds until a token is there.
  double take(const std::string& key);
  bool enabled() const { return rate_ > 0; }

 private:
  struct Bucket {
    double tokens;
    std::chrono::steady_clock::time_point at;
  };
  double rate_, burst_;
  std::size_t max_keys_;
  std::mutex mu_;
  std::unordered_map<std::string, Bucket> buckets_;
};

}  // namespace paxsense::server
