#include "granpack/contacts.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "granpack/deposition.hpp"
#include "granpack/grid.hpp"
#include "granpack/limits.hpp"

namespace granpack {

ContactList find_contacts(const double* c, const double* r, size_t n, double width, bool walls,
                          double rel_tol, bool periodic) {
  if (!(rel_tol >= 0.0 && rel_tol <= 1.0))
    throw std::invalid_argument("rel_tol must be in [0, 1], got " + fmt_double(rel_tol));
  if (periodic && walls) throw std::invalid_argument("periodic: a periodic box has no walls");
  if (walls || periodic) check_length(Param{"width"}, width);
  ContactList out;
  if (n == 0) return out;
  // The caller is not trusted: a NaN or huge coordinate would send the grid out of range.
  // The scene scale (ties, touching): a periodic box's is the engine's, three widths.
  double r_big = 0.0, x_lo = c[0], x_hi = c[0],
         scale = walls ? width : periodic ? kPeriodicExtent * width : 0.0;
  for (size_t k = 0; k < n; ++k) {
    const auto i = static_cast<long long>(k);
    check_length(Param{"radii", i}, r[k]);
    check_coordinate(Param{"centers", i, "[0]"}, c[2 * k]);
    check_coordinate(Param{"centers", i, "[1]"}, c[2 * k + 1]);
    r_big = std::max(r_big, r[k]);
    x_lo = std::min(x_lo, c[2 * k]);
    x_hi = std::max(x_hi, c[2 * k]);
    scale = std::max(scale, scene_extent(0.0, c[2 * k], c[2 * k + 1], r[k]));
    if (periodic && !(c[2 * k] >= 0.0 && c[2 * k] < width))
      throw std::invalid_argument(Param{"centers", i, "[0]"}.str() + " = " + fmt_double(c[2 * k]) +
                                  " is outside the period [0, width) = [0, " + fmt_double(width) + ")");
    if (periodic && !(4.0 * r[k] < width))
      throw std::invalid_argument(Param{"radii", i}.str() + " = " + fmt_double(r[k]) +
                                  " is not below a quarter of the period " + fmt_double(width) +
                                  " (a pair would touch through two images)");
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
  // A packing has about 1.5 contacts per disk (2-2.5 with a crystal's): reserved, not regrown.
  for (auto* v : {&out.nx, &out.ny, &out.gap}) v->reserve(2 * n);
  out.i.reserve(2 * n);
  out.j.reserve(2 * n);
  auto add = [&](int64_t i, int64_t j, double nx, double ny, double gap) {
    out.i.push_back(i);
    out.j.push_back(j);
    out.nx.push_back(nx);
    out.ny.push_back(ny);
    out.gap.push_back(gap);
  };
  // Per disk a: the later disks b that touch it, found through the index (periodic: the query
  // box is looked up again one period over where it crosses a seam; width > 4 r_big, so the
  // boxes never overlap and a pair touches through one image at most), then sorted by b. Only
  // the touching few are sorted, not every candidate.
  struct Hit {
    int32_t b;
    double nx, ny, gap;
    bool operator<(const Hit& o) const { return b < o.b; }
  };
  std::vector<Hit> hits;
  for (size_t a = 0; a < n; ++a) {
    const double xa = c[2 * a], ya = c[2 * a + 1], ra = r[a];
    const double g_floor = ya - ra, tol_wall = touch_tolerance(ra, scale, rel_tol);
    if (g_floor <= tol_wall) add(a, kFloor, 0.0, -1.0, g_floor);
    if (walls) {
      const double g_left = xa - ra, g_right = width - xa - ra;
      if (g_left <= tol_wall) add(a, kLeftWall, -1.0, 0.0, g_left);
      if (g_right <= tol_wall) add(a, kRightWall, 1.0, 0.0, g_right);
    }
    hits.clear();
    const double reach = ra + touch_tolerance(ra + r_big, scale, rel_tol);
    for (int shift = -1; shift <= 1; ++shift) {
      const double span = reach + r_big;  // a neighbour's centre lies within this of a's
      if (shift != 0 && !(periodic && (shift > 0 ? xa + span >= width : xa - span < 0.0))) continue;
      const double xq = xa - shift * width;  // where b's images shift widths over are near a
      auto meet = [&](int32_t b, double xb_real, double yb) {
        if (static_cast<size_t>(b) <= a) return;
        const double xb = shift == 0 ? xb_real : xb_real + shift * width;
        const double dx = xb - xa, dy = yb - ya;
        const double d = std::sqrt(dx * dx + dy * dy), sum = ra + r[b];
        if (d == 0.0)  // no normal exists, and no packing holds two disks at one point
          throw std::invalid_argument("disks " + std::to_string(a) + " and " + std::to_string(b) +
                                      " have identical centres (" + std::to_string(xa) + ", " +
                                      std::to_string(ya) + "): a packing cannot hold two disks "
                                      "at one point");
        if (d - sum <= touch_tolerance(sum, scale, rel_tol)) hits.push_back({b, dx / d, dy / d, d - sum});
      };
      if (use_grid) {
        grid.visit_items(xq - reach, xq + reach, ya - reach, ya + reach,
                         [&](const GridItem& it) { meet(it.id, it.x, it.y); });
      } else {
        const double far = reach + r_big;  // as the grid's box grown by its levels' radius bound
        const auto lo = std::lower_bound(xs.begin(), xs.end(), xq - far) - xs.begin();
        const auto hi = std::upper_bound(xs.begin(), xs.end(), xq + far) - xs.begin();
        for (auto k = lo; k < hi; ++k)
          if (std::fabs(c[2 * by_x[k] + 1] - ya) <= far) meet(by_x[k], c[2 * by_x[k]], c[2 * by_x[k] + 1]);
      }
    }
    std::sort(hits.begin(), hits.end());
    for (const Hit& h : hits) add(a, h.b, h.nx, h.ny, h.gap);
  }
  return out;
}

}  // namespace granpack
