// Measurements that loop over disks or contacts: the first disk each of a row of parallel rays
// meets (surface profile, surcharge and side loads) and the rattlers of a contact network.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace granpack {

struct RayHits {
  std::vector<int64_t> hit;  // per ray: the disk met first (the highest index on a tie), or -1
  std::vector<double> reach;  // per ray: sign * along + the disk's half chord there, or -inf
};

// n_rays rays at lo + (k + 0.5) h, k = 0 .. n_rays - 1, across the disks' `across` coordinate,
// coming from +infinity along sign * `along` (sign +1 or -1). A disk meets the rays whose
// position lies within its radius of its centre; its reach at one is sign * along + the half
// chord sqrt(max(r^2 - off^2, 0)). Inputs are the caller's checked packing.
RayHits first_hits(const double* across, const double* along, const double* radii, size_t n,
                   double sign, double lo, double h, int64_t n_rays);

// Disks without a load path: removed while they have fewer than two contacts with what remains.
// Contacts (i[k], j[k]) with j[k] < 0 a boundary (floor or wall), which always remains.
// Returns one flag per disk (1: a rattler). The result does not depend on the removal order.
std::vector<uint8_t> rattlers(size_t n, const int64_t* i, const int64_t* j, size_t m);

}  // namespace granpack
