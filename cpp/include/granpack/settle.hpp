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
// that rolls, or one the collective check found unable to hold). slide (optional, -1, 0 or +1
// per q): a disk that rests on the floor (centre at height r within the touching tolerance) and
// was not lifted first slides along the floor in that direction of x until it touches a held
// disk, a released floor disk not yet re-placed, or a wall; without walls, at most kOpenSlide
// of its diameters. A disk that already touches one on that side does not move. Then it falls
// from there (onto the floor).
// pivot (optional, -1, 0 or +1 per q): a disk resting on a disk support on that side of x or
// straight below it (held where it is, touching it) and not lifted first pivots over it: it turns about that support's
// centre, in contact, up to kPivotPast past the top of it, unless a held disk lies in the way
// (then it stays); then it falls from there (rolling down the far side). A disk that slides does
// not pivot.
// progress(q) is called every few thousand disks; returning false stops early.
RefallResult refall(const DepositionParams& params, const PackingArrays& packing,
                    const int64_t* order, size_t k, const uint8_t* frictionless,
                    const std::function<bool(size_t)>& progress = {},
                    const int8_t* slide = nullptr, const int8_t* pivot = nullptr);

// A pivoting disk ends this angle (radians, about its support's centre) past the top of the
// support: far enough that the fall rolls it down the far side, small against any contact angle.
constexpr double kPivotPast = 1e-3;

// Nothing else ends a slide on an open floor: a disk moves at most this many of its diameters
// per re-placement (the next check pushes it again if it must go on), not out of sight.
constexpr double kOpenSlide = 1.0;

}  // namespace granpack
