#include "granpack/contacts.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "granpack/deposition.hpp"
#include "granpack/grid.hpp"
#include "granpack/limits.hpp"

namespace granpack {

ContactList find_contacts(const double* c, const double* r, size_t n, double width, bool walls,
                          double rel_tol) {
  if (!(rel_tol >= 0.0 && rel_tol <= 1.0))
    throw std::invalid_argument("rel_tol must be in [0, 1], got " + fmt_double(rel_tol));
  if (walls) check_length(Param{"width"}, width);
  ContactList out;
  if (n == 0) return out;
  // The caller is not trusted: a NaN or huge coordinate would send the grid out of range.
  double r_big = 0.0, x_lo = c[0], x_hi = c[0], scale = walls ? width : 0.0;
  for (size_t k = 0; k < n; ++k) {
    const auto i = static_cast<long long>(k);
    check_length(Param{"radii", i}, r[k]);
    check_coordinate(Param{"centers", i, "[0]"}, c[2 * k]);
    check_coordinate(Param{"centers", i, "[1]"}, c[2 * k + 1]);
    r_big = std::max(r_big, r[k]);
    x_lo = std::min(x_lo, c[2 * k]);
    x_hi = std::max(x_hi, c[2 * k]);
    scale = std::max(scale, scene_extent(0.0, c[2 * k], c[2 * k + 1], r[k]));
  }
  for (size_t k = 0; k < n; ++k) check_resolution(Param{"radii", static_cast<long long>(k)}, r[k], scale);
  DiskGrid grid(r_big, x_lo, x_hi, r, n);
  for (size_t k = 0; k < n; ++k) grid.insert(static_cast<int32_t>(k), c[2 * k], c[2 * k + 1], r[k]);
  auto add = [&](int64_t i, int64_t j, double nx, double ny, double gap) {
    out.i.push_back(i);
    out.j.push_back(j);
    out.nx.push_back(nx);
    out.ny.push_back(ny);
    out.gap.push_back(gap);
  };
  std::vector<int32_t> near;
  for (size_t a = 0; a < n; ++a) {
    const double xa = c[2 * a], ya = c[2 * a + 1], ra = r[a];
    const double g_floor = ya - ra, tol_wall = touch_tolerance(ra, scale, rel_tol);
    if (g_floor <= tol_wall) add(a, kFloor, 0.0, -1.0, g_floor);
    if (walls) {
      const double g_left = xa - ra, g_right = width - xa - ra;
      if (g_left <= tol_wall) add(a, kLeftWall, -1.0, 0.0, g_left);
      if (g_right <= tol_wall) add(a, kRightWall, 1.0, 0.0, g_right);
    }
    near.clear();
    const double reach = ra + touch_tolerance(ra + r_big, scale, rel_tol);
    grid.visit_box(xa - reach, xa + reach, ya - reach, ya + reach, [&](int32_t b) {
      if (static_cast<size_t>(b) > a) near.push_back(b);
    });
    std::sort(near.begin(), near.end());
    for (int32_t b : near) {
      const double dx = c[2 * b] - xa, dy = c[2 * b + 1] - ya;
      const double d = std::sqrt(dx * dx + dy * dy), sum = ra + r[b];
      if (d - sum <= touch_tolerance(sum, scale, rel_tol) && d > 0.0) add(a, b, dx / d, dy / d, d - sum);
    }
  }
  return out;
}

}  // namespace granpack
