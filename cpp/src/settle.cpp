#include "granpack/settle.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace granpack {

RefallResult refall(const DepositionParams& params, const PackingArrays& packing,
                    const int64_t* order, size_t k, const uint8_t* frictionless,
                    const std::function<bool(size_t)>& progress) {
  const size_t n = packing.size();
  if (packing.centres.size() != 2 * n || packing.stop.size() != n || packing.supports.size() != 2 * n)
    throw std::invalid_argument("packing arrays have inconsistent lengths");
  std::vector<uint8_t> released(n, 0);
  for (size_t q = 0; q < k; ++q) {
    const int64_t id = order[q];
    if (id < 0 || static_cast<size_t>(id) >= n || released[id])
      throw std::invalid_argument("order must hold distinct disk ids in [0, n), got " +
                                  std::to_string(id));
    released[id] = 1;
  }
  RefallResult out;
  out.centres = packing.centres;
  out.stop = packing.stop;
  out.supports = packing.supports;
  if (k == 0) return out;
  double r_big = 0.0, x_lo = 0.0, x_hi = params.width;
  for (size_t i = 0; i < n; ++i) {
    r_big = std::max(r_big, packing.radii[i]);
    x_lo = std::min(x_lo, packing.centres[2 * i] - packing.radii[i]);
    x_hi = std::max(x_hi, packing.centres[2 * i] + packing.radii[i]);
  }
  Deposition dep(params, r_big, x_lo, x_hi, packing.radii.data(), n);
  // Our own index of the disks the engine holds (by original id, at their current centres):
  // a released disk whose centre a disk re-placed before it now covers is first lifted
  // straight up to the lowest height where it overlaps nothing, and falls from there.
  DiskGrid held(r_big, x_lo, x_hi, packing.radii.data(), n);
  std::vector<double>& c = out.centres;
  const std::vector<double>& r = packing.radii;
  auto lift = [&](int64_t id) {
    double y = c[2 * id + 1];
    const double x = c[2 * id], tol = 1e-12 * (r_big + std::fabs(y));
    for (bool moved = true; moved;) {
      moved = false;
      held.visit_box(x - r[id], x + r[id], y - r[id], y + r[id], [&](int32_t b) {
        const double reach = r[id] + r[b], dx = x - c[2 * b];
        if (std::fabs(dx) >= reach) return;
        const double dy = y - c[2 * b + 1];
        if (dx * dx + dy * dy >= reach * reach * (1.0 - tol)) return;
        y = c[2 * b + 1] + std::sqrt(reach * reach - dx * dx);  // just on top of b
        moved = true;
      });
    }
    return y;
  };
  dep.reserve(n);
  // The engine numbers disks in the order it holds them: the fixed ones first, by index.
  std::vector<int64_t> original;
  original.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    if (released[i]) continue;
    Placement p;
    p.centre = {packing.centres[2 * i], packing.centres[2 * i + 1]};
    dep.add_placed(packing.radii[i], p);
    held.insert(static_cast<int32_t>(i), p.centre.x, p.centre.y, packing.radii[i]);
    original.push_back(static_cast<int64_t>(i));
  }
  constexpr size_t kProgressEvery = 4096;
  for (size_t q = 0; q < k; ++q) {
    if (progress && q % kProgressEvery == 0 && q > 0 && !progress(q)) {
      out.completed = false;
      break;
    }
    const int64_t id = order[q];
    if (frictionless[q])
      dep.set_one_contact_rule(0.0, 0.0);
    else
      dep.set_one_contact_rule(params.theta, params.cohesion);
    const Placement p = dep.drop(r[id], c[2 * id], lift(id));
    held.insert(static_cast<int32_t>(id), p.centre.x, p.centre.y, r[id]);
    original.push_back(id);
    out.centres[2 * id] = p.centre.x;
    out.centres[2 * id + 1] = p.centre.y;
    out.stop[id] = static_cast<int8_t>(p.stop);
    for (int s = 0; s < 2; ++s)
      out.supports[2 * id + s] = p.support[s] >= 0 ? original[p.support[s]] : p.support[s];
  }
  return out;
}

}  // namespace granpack
