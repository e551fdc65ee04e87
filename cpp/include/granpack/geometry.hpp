// Plane geometry used by the deposition engine: the few exact formulas, in one place.
#pragma once
#include <cmath>

namespace granpack {

struct Vec2 {
  double x = 0.0, y = 0.0;
};

constexpr double kPi = 3.14159265358979323846;
constexpr double kHalfPi = 0.5 * kPi;

// Height of the centre of a disk falling straight down at abscissa x when it first touches a disk
// at (bx, by), the two centres being `reach` = r + r_B apart. Only meaningful for |x - bx| < reach.
inline double landing_height(double x, double bx, double by, double reach) {
  const double dx = std::fabs(x - bx);
  return by + std::sqrt((reach - dx) * (reach + dx));  // factored: no cancellation near grazing
}

// A centre sliding on the circle of radius `reach` about b, at slide angle a (from the upward
// vertical) on side s (+1 right, -1 left): the position, and the direction of motion (d/da).
inline Vec2 arc_point(Vec2 b, double reach, int s, double a) {
  return {b.x + s * reach * std::sin(a), b.y + reach * std::cos(a)};
}
inline Vec2 arc_velocity(int s, double a) { return {s * std::cos(a), -std::sin(a)}; }

// Angles at which the slide circle (centre b, radius reach) crosses the circle of radius
// reach_c about c: returns false if they do not cross; otherwise the centre angle alpha of c
// seen from b (same convention as arc_point) and the half-width beta, so that the centre is
// inside the circle about c exactly for |a - alpha| < beta (mod 2 pi). Circles that overlap by
// no more than `graze` only graze: acos is ill-conditioned there and rounding alone would decide.
inline bool arc_crossing(Vec2 b, double reach, int s, Vec2 c, double reach_c, double graze,
                         double& alpha, double& beta) {
  const double cx = c.x - b.x, cy = c.y - b.y;
  const double dc = std::sqrt(cx * cx + cy * cy);
  if (dc == 0.0 || reach + reach_c - dc <= graze) return false;
  const double k = (reach * reach + dc * dc - reach_c * reach_c) / (2.0 * reach * dc);
  if (k >= 1.0 || k <= -1.0) return false;
  alpha = std::atan2(s * cx, cy);
  beta = std::acos(k);
  return true;
}

}  // namespace granpack
