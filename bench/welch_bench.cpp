// Welch PSD throughput on one core, and the ratio against scipy.signal.welch on the same
// 10-million-sample array when scipy can be loaded (scripts/with-scipy.sh). Prints figures;
// asserts nothing. Usage: welch_bench [SOURCE_DIR]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "common/dsp/welch.hpp"

int main(int argc, char** argv) {
  const std::string src = argc > 1 ? argv[1] : ".";
  const std::size_t n = 10'000'000;
  std::vector<double> x(n);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0, 1);
  for (auto& v : x) v = g(rng);
  std::printf("Welch PSD benchmark: %zu samples, Hann, 50%% overlap, one core\n", n);
  std::map<std::size_t, double> ours;
  for (std::size_t nperseg : {1024u, 2048u}) {
    double best = 1e9;
    for (int rep = 0; rep < 5; ++rep) {
      paxsense::dsp::WelchAccumulator w({100.0, nperseg, -1});
      const auto t0 = std::chrono::steady_clock::now();
      // Chunks of 4096, as a streaming source delivers them.
      for (std::size_t i = 0; i < n; i += 4096) w.push(x.data() + i, std::min<std::size_t>(4096, n - i));
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      best = std::min(best, s);
      if (w.segments() == 0) return 1;
    }
    ours[nperseg] = best;
    std::printf("paxsense  nperseg %4zu: %8.3f ms  %8.1f M samples/s\n", nperseg, best * 1e3, n / best / 1e6);
  }
  const std::string file = "/tmp/paxsense-welch-bench.f64";
  {
    std::ofstream f(file, std::ios::binary);
    f.write(reinterpret_cast<const char*>(x.data()), static_cast<std::streamsize>(n * sizeof(double)));
  }
  const std::string cmd = src + "/scripts/with-scipy.sh /usr/bin/python3 " + src + "/bench/welch_scipy.py " + file + " 1024 2048 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  int got = 0;
  if (p) {
    std::size_t np;
    double secs;
    while (std::fscanf(p, "%zu %lf", &np, &secs) == 2) {
      std::printf("scipy     nperseg %4zu: %8.3f ms  %8.1f M samples/s   paxsense/scipy speed ratio %.2fx\n", np, secs * 1e3, n / secs / 1e6,
                  secs / ours[np]);
      ++got;
    }
    pclose(p);
  }
  if (!got) std::printf("scipy not available: no ratio (run scripts/with-scipy.sh to unpack it)\n");
  std::remove(file.c_str());
  return 0;
}
