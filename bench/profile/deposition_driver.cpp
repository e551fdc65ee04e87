// Profiling driver for the deposition engine (bench/profile/README in deposition-profile.md):
// the scene of issue 11 -- N disks, radii uniform in [0.02, 0.08], theta 0.4, a square box
// (width chosen so the deposit comes out about as tall as wide) -- run through the pure C++ API.
//
//   g++ -O3 -g -std=c++17 -Icpp/include bench/profile/deposition_driver.cpp cpp/src/deposition.cpp \
//       cpp/src/grid.cpp -o /tmp/deposition_driver
//   /tmp/deposition_driver 100000 [repeats] [radius ratio]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstdlib>
#include <ctime>
#include <random>
#include <vector>

#include "granpack/deposition.hpp"

int main(int argc, char** argv) {
  const size_t n = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 100000;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 1;
  // argv[3] (optional): the radius ratio, r_lo = r_hi / ratio (the scene: 4).
  const double r_hi = 0.08, r_lo = r_hi / (argc > 3 ? std::atof(argv[3]) : 4.0);
  // disk area / packing fraction 0.64 (measured at theta 0.4) = box area; square box.
  const double mean_r2 = (r_hi * r_hi * r_hi - r_lo * r_lo * r_lo) / (3.0 * (r_hi - r_lo));
  const double width = std::sqrt(static_cast<double>(n) * M_PI * mean_r2 / 0.64);
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> r(n), x(n);
  for (size_t i = 0; i < n; ++i) {
    r[i] = r_lo + (r_hi - r_lo) * u(rng);
    x[i] = r[i] + (width - 2.0 * r[i]) * u(rng);
  }
  granpack::DepositionParams p;
  p.width = width;
  p.theta = 0.4;
  // Wall time and this thread's CPU time (the machine is shared: CPU time is the steadier).
  auto cpu = [] {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
  };
  double best = 1e300, best_cpu = 1e300, height = 0.0;
  uint64_t digest = 1469598103934665603ull;  // FNV-1a of the result's bytes: builds must agree bit for bit
  for (int k = 0; k < repeats; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpu();
    const granpack::DepositionResult res = granpack::deposit(p, r.data(), x.data(), n, {});
    best_cpu = std::min(best_cpu, cpu() - c0);
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best = std::min(best, t);
    height = 0.0;
    for (size_t i = 0; i < n; ++i) height = std::max(height, res.arrays.centres[2 * i + 1] + res.arrays.radii[i]);
    digest = 1469598103934665603ull;
    auto mix = [&](const void* p, size_t bytes) {
      for (size_t b = 0; b < bytes; ++b) digest = (digest ^ static_cast<const unsigned char*>(p)[b]) * 1099511628211ull;
    };
    mix(res.arrays.centres.data(), 8 * res.arrays.centres.size());
    mix(res.arrays.stop.data(), res.arrays.stop.size());
    mix(res.arrays.supports.data(), 8 * res.arrays.supports.size());
  }
  std::printf("n %zu width %.3f height %.3f, best of %d: wall %.4f s, CPU %.4f s, digest %016llx\n", n, width,
              height, repeats, best, best_cpu, static_cast<unsigned long long>(digest));
}
