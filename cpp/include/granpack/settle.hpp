// Settling (SPEC 7.2): released disks fall again from where they are, in a given order, by the
// deposition rule of SPEC 3 with every other disk fixed.
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include "granpack/deposition.hpp"

namespace granpack {

struct RefallResult {
  std::vector<double> centres;    // 2N, all disks in their original order
  std::vector<int8_t> stop;       // N
  std::vector<int64_t> supports;  // 2N, original disk ids
  bool completed = true;          // false: progress() asked to stop (the rest did not move)
};

// Re-places disks order[0..k) in that order, each falling from its current centre; the others
// stay. frictionless[q] != 0: disk order[q]'s one-contact test uses theta = 0 and C = 0 (a disk
// that rolls, or one the collective check found unable to hold). progress(q) is called every
// few thousand disks; returning false stops early.
RefallResult refall(const DepositionParams& params, const PackingArrays& packing,
                    const int64_t* order, size_t k, const uint8_t* frictionless,
                    const std::function<bool(size_t)>& progress = {});

}  // namespace granpack
