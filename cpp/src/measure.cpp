#include "granpack/measure.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace granpack {

RayHits first_hits(const double* across, const double* along, const double* radii, size_t n,
                   double sign, double lo, double h, int64_t n_rays) {
  if (n_rays < 1 || !(h > 0.0)) throw std::invalid_argument("first_hits: no rays");
  RayHits out;
  out.hit.assign(static_cast<size_t>(n_rays), -1);
  out.reach.assign(static_cast<size_t>(n_rays), -std::numeric_limits<double>::infinity());
  const double last = static_cast<double>(n_rays - 1);
  // A disk meets rays k_lo .. k_hi: the same arithmetic as the rays' positions, so a ray on the
  // rim is in or out alike.
  auto span = [&](size_t d, int64_t& k_lo, int64_t& k_hi) {
    k_lo = static_cast<int64_t>(std::clamp(std::ceil((across[d] - radii[d] - lo) / h - 0.5), 0.0, last + 1.0));
    k_hi = static_cast<int64_t>(std::clamp(std::floor((across[d] + radii[d] - lo) / h - 0.5), -1.0, last));
  };
  auto reach_at = [&](size_t d, int64_t k) {
    const double off = (lo + (static_cast<double>(k) + 0.5) * h) - across[d];
    return sign * along[d] + std::sqrt(std::max(radii[d] * radii[d] - off * off, 0.0));
  };
  // A lower bound on each ray's first hit: the reach of the disks whose middle ray it is. Most
  // disks lie deep below it on every ray they meet, and are passed over with one comparison.
  std::vector<double>& bound = out.reach;
  for (size_t d = 0; d < n; ++d) {
    int64_t k_lo, k_hi;
    span(d, k_lo, k_hi);
    if (k_lo > k_hi) continue;
    const int64_t k = (k_lo + k_hi) / 2;
    bound[static_cast<size_t>(k)] = std::max(bound[static_cast<size_t>(k)], reach_at(d, k));
  }
  std::vector<double> lower(bound);
  std::fill(bound.begin(), bound.end(), -std::numeric_limits<double>::infinity());
  for (size_t d = 0; d < n; ++d) {
    int64_t k_lo, k_hi;
    span(d, k_lo, k_hi);
    const double top = sign * along[d] + std::sqrt(radii[d] * radii[d]);  // no reach of d exceeds it
    for (int64_t k = k_lo; k <= k_hi; ++k) {
      const auto q = static_cast<size_t>(k);
      if (top < lower[q]) continue;
      const double reach = reach_at(d, k);
      // disks come in index order: >= keeps the highest index among equal reaches
      if (reach >= out.reach[q]) {
        out.reach[q] = reach;
        out.hit[q] = static_cast<int64_t>(d);
      }
    }
  }
  return out;
}

std::vector<uint8_t> rattlers(size_t n, const int64_t* i, const int64_t* j, size_t m) {
  // Contacts per disk (boundaries included), and each disk's disk neighbours (CSR).
  std::vector<int64_t> count(n, 0);
  std::vector<size_t> start(n + 1, 0);
  auto disk = [n](int64_t v) {
    if (v >= static_cast<int64_t>(n)) throw std::invalid_argument("rattlers: a contact names a disk past n");
    return v >= 0;
  };
  for (size_t k = 0; k < m; ++k) {
    if (!disk(i[k])) throw std::invalid_argument("rattlers: contact i must be a disk");
    ++count[static_cast<size_t>(i[k])];
    if (disk(j[k])) {
      ++start[static_cast<size_t>(i[k]) + 1];
      ++count[static_cast<size_t>(j[k])];
      ++start[static_cast<size_t>(j[k]) + 1];
    }
  }
  for (size_t v = 0; v < n; ++v) start[v + 1] += start[v];
  std::vector<int64_t> nb(start[n]);
  std::vector<size_t> fill(start.begin(), start.end() - 1);
  for (size_t k = 0; k < m; ++k) {
    if (j[k] < 0) continue;
    nb[fill[static_cast<size_t>(i[k])]++] = j[k];
    nb[fill[static_cast<size_t>(j[k])]++] = i[k];
  }
  // Peel: a disk with fewer than two contacts goes, and its neighbours lose one each.
  std::vector<uint8_t> gone(n, 0);
  std::vector<size_t> stack;
  for (size_t v = 0; v < n; ++v)
    if (count[v] < 2) {
      gone[v] = 1;
      stack.push_back(v);
    }
  while (!stack.empty()) {
    const size_t v = stack.back();
    stack.pop_back();
    for (size_t k = start[v]; k < start[v + 1]; ++k) {
      const auto w = static_cast<size_t>(nb[k]);
      if (!gone[w] && --count[w] < 2) {
        gone[w] = 1;
        stack.push_back(w);
      }
    }
  }
  return gone;
}

}  // namespace granpack
