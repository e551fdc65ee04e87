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
// no more than `graze` only graze: rounding alone would decide whether they cross.
// beta is the angle at b of the triangle with sides reach, dc (to c) and reach_c, by the
// half-angle formula tan(beta/2) = sqrt((s-reach)(s-dc) / (s (s-reach_c))): each factor is a
// plain difference of the sides, so a small disk (reach_c << reach) keeps its relative accuracy,
// where the law of cosines (acos) would lose (reach / reach_c)^2 rounding units.
inline bool arc_crossing(Vec2 b, double reach, int s, Vec2 c, double reach_c, double graze,
                         double& alpha, double& beta) {
  const double cx = c.x - b.x, cy = c.y - b.y;
  const double dc = std::sqrt(cx * cx + cy * cy);
  const double f_overlap = (reach + reach_c) - dc;  // 2 (s - dc)
  const double f_b = (reach_c - reach) + dc;        // 2 (s - reach)
  const double f_c = (reach - reach_c) + dc;        // 2 (s - reach_c)
  if (dc == 0.0 || f_overlap <= graze || f_b <= 0.0 || f_c <= 0.0) return false;
  alpha = std::atan2(s * cx, cy);
  beta = 2.0 * std::atan(std::sqrt((f_b * f_overlap) / ((reach + reach_c + dc) * f_c)));
  return true;
}

// Slide angle at which a centre on the circle of radius reach about a point `u` above it
// (u = target height below the support's centre, 0 <= u <= reach) reaches that height: the
// floor contact. atan2 of (sin, cos), with sin from the factored (reach - u)(reach + u).
inline double angle_at_depth(double u, double reach) {
  return std::atan2(std::sqrt((reach - u) * (reach + u)), u);
}
// Slide angle at which the centre has moved u sideways (0 <= u <= reach): the wall contact.
inline double angle_at_offset(double u, double reach) {
  return std::atan2(u, std::sqrt((reach - u) * (reach + u)));
}

}  // namespace granpack
