// What double precision lets the engine promise (README, "Numerical limits"), and the one rule
// for "touching" that deposition and contact detection share.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace granpack {

// Lengths (radii, width, |coordinates|) within [kLengthMin, kLengthMax]: their squares, sums of
// a billion squares and the tolerances below all stay normal doubles.
constexpr double kLengthMin = 1e-100;
constexpr double kLengthMax = 1e100;
// Every radius at least kResolution times the scene scale (below), i.e. a scene at most 2e8
// radii across: stored coordinates then carry rounding of at most 2^-52 / kResolution = 4.4e-8
// of the smallest radius, and touch_tolerance stays below 3e-6 of it.
constexpr double kResolution = 5e-9;

constexpr double kEps = 2.220446049250313e-16;  // 2^-52
// Touching: a gap of at most kTouchRel (r_a + r_b) plus kTouchUlps rounding units of the scene
// scale (a boundary counts as radius 0). The second term is what the stored coordinates can
// resolve; it matters only within a few decades of kResolution.
constexpr double kTouchRel = 1e-9;
constexpr double kTouchUlps = 64.0;

// Scene scale of a set of disks: the largest |x| + r and y + r, and the width if there are walls.
// Every coordinate the engine stores or computes is within a few times this.
inline double scene_extent(double walls_width, double x, double y, double r) {
  return std::max({walls_width, std::fabs(x) + r, std::fabs(y) + r});
}

inline double touch_tolerance(double r_sum, double scale, double rel = kTouchRel) {
  return rel * r_sum + kTouchUlps * kEps * scale;
}

// Deposition: events closer than this (for a disk of radius r in a scene of the given scale)
// happen "at the same point". A quarter of the relative part, an eighth of the rounding part:
// a disk's scale while it is placed is at most 4x the finished packing's scale, so a support
// met within this tie stays within touch_tolerance, with 32 rounding units to spare.
inline double tie_tolerance(double r, double scale) {
  return 0.25 * kTouchRel * r + 0.125 * kTouchUlps * kEps * scale;
}

// The shortest %g that reads back as v (0.1, not 0.10000000000000001; only on error paths).
inline std::string fmt_double(double v) {
  char buf[40];
  for (int digits = 1; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

// The checks every entry point runs on its inputs: std::invalid_argument naming the parameter
// (name, or name[i] for an array element; the message is only built on failure).
struct Param {
  const char* name;
  long long index = -1;
  const char* suffix = "";
  std::string str() const {
    return index < 0 ? std::string(name) : std::string(name) + "[" + std::to_string(index) + "]" + suffix;
  }
};
inline void check_length(const Param& p, double v) {
  if (!(v >= kLengthMin && v <= kLengthMax))
    throw std::invalid_argument(p.str() + " = " + fmt_double(v) +
                                " is outside [1e-100, 1e100], the lengths granpack accepts "
                                "(their squares must stay normal doubles)");
}
inline void check_coordinate(const Param& p, double v) {
  if (!(std::fabs(v) <= kLengthMax))
    throw std::invalid_argument(p.str() + " = " + fmt_double(v) +
                                " must be finite with magnitude at most 1e100");
}
inline void check_resolution(const Param& p, double r, double scale) {
  if (!(r >= kResolution * scale))
    throw std::invalid_argument(
        p.str() + " = " + fmt_double(r) + " is below " + fmt_double(kResolution) +
        " of the scene scale " + fmt_double(scale) +
        " (the largest |x| + r, y + r or width): double precision cannot resolve its contacts "
        "there; use larger disks, a smaller scene, or coordinates nearer 0");
}

}  // namespace granpack
