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
  // The grid, unless the disks are scattered over far more cells than a packing fills (then a
  // sweep over x-sorted centres: slower on a pile, but memory stays proportional to the disks).
  DiskGrid grid(r_big, x_lo, x_hi, r, n);
  bool use_grid = true;
  try {
    grid.insert_all(c, r, n);
  } catch (const std::length_error&) {
    grid.clear();
    use_grid = false;
  }
  std::vector<int32_t> by_x;
  std::vector<double> xs;
  if (!use_grid) {
    by_x.resize(n);
    for (size_t k = 0; k < n; ++k) by_x[k] = static_cast<int32_t>(k);
    std::stable_sort(by_x.begin(), by_x.end(), [&](int32_t p, int32_t q) { return c[2 * p] < c[2 * q]; });
    xs.resize(n);
    for (size_t k = 0; k < n; ++k) xs[k] = c[2 * by_x[k]];
  }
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
    if (use_grid) {
      grid.visit_box(xa - reach, xa + reach, ya - reach, ya + reach, [&](int32_t b) {
        if (static_cast<size_t>(b) > a) near.push_back(b);
      });
    } else {
      const double far = reach + r_big;  // as the grid's box grown by its levels' radius bound
      const auto lo = std::lower_bound(xs.begin(), xs.end(), xa - far) - xs.begin();
      const auto hi = std::upper_bound(xs.begin(), xs.end(), xa + far) - xs.begin();
      for (auto k = lo; k < hi; ++k)
        if (static_cast<size_t>(by_x[k]) > a && std::fabs(c[2 * by_x[k] + 1] - ya) <= far)
          near.push_back(by_x[k]);
    }
    std::sort(near.begin(), near.end());
    for (int32_t b : near) {
      const double dx = c[2 * b] - xa, dy = c[2 * b + 1] - ya;
      const double d = std::sqrt(dx * dx + dy * dy), sum = ra + r[b];
      if (d == 0.0)  // no normal exists, and no packing holds two disks at one point
        throw std::invalid_argument("disks " + std::to_string(a) + " and " + std::to_string(b) +
                                    " have identical centres (" + std::to_string(xa) + ", " +
                                    std::to_string(ya) + "): a packing cannot hold two disks at "
                                    "one point");
      if (d - sum <= touch_tolerance(sum, scale, rel_tol)) add(a, b, dx / d, dy / d, d - sum);
    }
  }
  return out;
}

}  // namespace granpack
