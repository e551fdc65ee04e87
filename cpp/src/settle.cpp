#include "granpack/settle.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "granpack/limits.hpp"

namespace granpack {

RefallResult refall(const DepositionParams& params, const PackingArrays& packing,
                    const int64_t* order, size_t k, const uint8_t* frictionless,
                    const std::function<bool(size_t)>& progress, const int8_t* slide,
                    const int8_t* pivot) {
  const size_t n = packing.size();
  if (packing.centres.size() != 2 * n || packing.stop.size() != n || packing.supports.size() != 2 * n)
    throw std::invalid_argument("packing arrays have inconsistent lengths");
  // Every disk finite, on or above the floor and inside the walls (up to the contact
  // tolerance): the fall's spatial index and its events assume it (a disk sunk into the floor
  // crashed it).
  for (size_t i = 0; i < n; ++i) {
    const double x = packing.centres[2 * i], y = packing.centres[2 * i + 1], r = packing.radii[i];
    const double room = kTouchRel * r + kTouchUlps * kEps * (std::fabs(x) + std::fabs(y) + r + params.width);
    const double slack = r - room;
    if (!std::isfinite(x) || !std::isfinite(y) || !(r > 0.0) || !std::isfinite(r))
      throw std::invalid_argument("disk " + std::to_string(i) + ": centre and radius must be "
                                  "finite and the radius positive");
    if (params.periodic && !(x >= 0.0 && x < params.width))
      throw std::invalid_argument("disk " + std::to_string(i) + " at x = " + std::to_string(x) +
                                  " is outside the period [0, width)");
    if (y < slack || (params.walls && (x < slack || x > params.width - slack)))
      throw std::invalid_argument("disk " + std::to_string(i) + " at (" + std::to_string(x) + ", " +
                                  std::to_string(y) + ") with radius " + std::to_string(r) +
                                  " overlaps the floor or a wall beyond the contact tolerance");
  }
  std::vector<uint8_t> released(n, 0);
  for (size_t q = 0; q < k; ++q) {
    const int64_t id = order[q];
    if (id < 0 || static_cast<size_t>(id) >= n || released[id])
      throw std::invalid_argument("order must hold distinct disk ids in [0, n), got " +
                                  std::to_string(id));
    released[id] = 1;
    if (slide && (slide[q] < -1 || slide[q] > 1))
      throw std::invalid_argument("slide[" + std::to_string(q) + "] = " + std::to_string(slide[q]) +
                                  " must be -1, 0 or +1");
    if (pivot && (pivot[q] < -1 || pivot[q] > 1))
      throw std::invalid_argument("pivot[" + std::to_string(q) + "] = " + std::to_string(pivot[q]) +
                                  " must be -1, 0 or +1");
  }
  RefallResult out;
  out.centres = packing.centres;
  out.stop = packing.stop;
  out.supports = packing.supports;
  if (k == 0) return out;
  double r_big = 0.0, x_lo = 0.0, x_hi = params.width,
         scale = params.walls ? params.width : params.periodic ? kPeriodicExtent * params.width : 0.0;
  for (size_t i = 0; i < n; ++i) {
    r_big = std::max(r_big, packing.radii[i]);
    x_lo = std::min(x_lo, packing.centres[2 * i] - packing.radii[i]);
    x_hi = std::max(x_hi, packing.centres[2 * i] + packing.radii[i]);
    scale = std::max(scale, scene_extent(0.0, packing.centres[2 * i], packing.centres[2 * i + 1],
                                         packing.radii[i]));
  }
  if (params.periodic) {  // the images our own indexes hold
    x_lo = -6.0 * r_big;
    x_hi = params.width + 6.0 * r_big;
  }
  Deposition dep(params, r_big, x_lo, x_hi, packing.radii.data(), n);
  // Periodic: a disk near a seam is held in our indexes by its images one period over too,
  // and every query below reads positions off the items (an image's own x).
  const double w = params.width, near_seam = 6.0 * r_big;
  auto insert = [&](DiskGrid& g, int64_t id, double x, double y) {
    g.insert(static_cast<int32_t>(id), x, y, packing.radii[id]);
    if (!params.periodic) return;
    if (x < near_seam) g.insert(static_cast<int32_t>(id), x + w, y, packing.radii[id], 1);
    if (x > w - near_seam) g.insert(static_cast<int32_t>(id), x - w, y, packing.radii[id], -1);
  };
  // Periodic: x back into [0, width).
  auto wrap = [&](double x) {
    if (!params.periodic) return x;
    if (x >= w) x -= w;
    if (x < 0.0) x += w;
    return x >= w ? 0.0 : x;
  };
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
      held.visit_items(x - r[id], x + r[id], y - r[id], y + r[id], [&](const GridItem& b) {
        const double reach = r[id] + b.r, dx = x - b.x;
        if (std::fabs(dx) >= reach) return;
        const double dy = y - b.y;
        if (dx * dx + dy * dy >= reach * reach * (1.0 - tol)) return;
        y = b.y + std::sqrt(reach * reach - dx * dx);  // just on top of b
        moved = true;
      });
    }
    return y;
  };
  // Released floor disks not re-placed yet also end a slide (where they are): a disk does not
  // pass through one that will move after it.
  DiskGrid waiting(r_big, x_lo, x_hi, packing.radii.data(), n);
  std::vector<uint8_t> placed(n, 0);
  auto on_floor = [&](int64_t id) {
    return std::fabs(c[2 * id + 1] - r[id]) <= touch_tolerance(r[id], scale);
  };
  if (slide)
    for (size_t q = 0; q < k; ++q)
      if (on_floor(order[q]))
        insert(waiting, order[q], c[2 * order[q]], c[2 * order[q] + 1]);
  std::vector<DiskGrid::Visited> seen_held, seen_waiting;
  // Where disk id, on the floor, stops sliding in direction s (see settle.hpp).
  auto slide_to = [&](int64_t id, int s) {
    const double x = c[2 * id], y = r[id], ri = r[id];
    const double wall = s > 0 ? params.width - ri : ri;
    const double run = params.walls ? s * (wall - x) : 2.0 * kOpenSlide * ri;  // periodic: open
    if (!(run > 0.0)) return x;
    double best = run;
    auto meet = [&](const GridItem& d) {
      const double dx = s * (d.x - x), dy = d.y - y, reach = ri + d.r;
      if (dx <= 0.0 || std::fabs(dy) >= reach) return;  // behind it, or off its path
      const double gap = std::sqrt(dx * dx + dy * dy) - reach;
      if (gap <= touch_tolerance(reach, scale))
        best = 0.0;  // already touching on that side: blocked
      else
        best = std::min(best, dx - std::sqrt((reach - dy) * (reach + dy)));
    };
    // Boxes growing along the path (each holds the previous), so each disk is seen once.
    seen_held.clear();
    seen_waiting.clear();
    for (double len = 2.0 * ri;; len *= 2.0) {
      const double go = std::min(len, run);
      const double a = s > 0 ? x : x - go, b = s > 0 ? x + go : x;
      held.visit_growing(a - ri, b + ri, y - ri, y + ri, seen_held, meet);
      waiting.visit_growing(a - ri, b + ri, y - ri, y + ri, seen_waiting, [&](const GridItem& d) {
        if (d.id != id && !placed[d.id]) meet(d);  // not itself, nor one re-placed since
      });
      if (best <= go || go >= run) break;
    }
    if (params.walls && best == run) return wall;  // exactly against it
    return best > 0.0 ? wrap(x + s * best) : x;
  };
  // Disk id pivots over its disk support on side s (see settle.hpp): returns whether it did
  // (its centre c is then the end of the turn). The turn is the arc of radius R = r_id + r_b
  // about b's centre from where id is to kPivotPast past b's top; a held disk d blocks it if
  // the arc comes within r_id + r_d of d's centre (one it touches where it starts, e.g. its
  // other support, blocks only if the turn goes towards it or ends inside it).
  auto pivot_over = [&](int64_t id, int s) {
    int64_t b = -1;
    int found = 0;
    for (int t = 0; t < 2; ++t) {
      const int64_t cand = out.supports[2 * id + t];
      // (one straight below counts: from the top, the fall would leave it there)
      double dxc = cand >= 0 ? c[2 * cand] - c[2 * id] : 0.0;
      if (params.periodic) dxc -= w * std::round(dxc / w);
      if (cand >= 0 && s * dxc > -1e-9 * (r[id] + r[cand])) b = cand, ++found;
    }
    // None on that side, two (no cradle to leave), or one not held where it is.
    if (found != 1 || (released[b] && !placed[b])) return false;
    double bx = c[2 * b];
    if (params.periodic) bx -= w * std::round((bx - c[2 * id]) / w);  // b's image nearest id
    const double by = c[2 * b + 1], R = r[id] + r[b];
    const double ux = c[2 * id] - bx, uy = c[2 * id + 1] - by;
    if (!(uy > 0.0) || std::fabs(std::hypot(ux, uy) - R) > touch_tolerance(R, scale)) return false;
    const double half_pi = 2.0 * std::atan(1.0);
    const double phi0 = std::atan2(uy, ux), phi1 = half_pi - s * kPivotPast;
    const double lo = std::min(phi0, phi1), hi = std::max(phi0, phi1), two_pi = 4.0 * half_pi;
    // A wall blocks it too (x moves monotonically along the arc, so only its end can cross one).
    const double x_end = bx + R * std::cos(phi1);
    bool blocked = params.walls && (x_end < r[id] || x_end > params.width - r[id]);
    const double span = R + r[id] + r_big;
    held.visit_items(bx - span, bx + span, by - span, by + span, [&](const GridItem& item) {
      const int64_t d = item.id;
      if (blocked || d == id || d == b) return;
      const double dx = item.x - bx, dy = item.y - by, dist = std::hypot(dx, dy);
      const double rho = r[id] + r[d];
      // On the arc, |P(phi) - d|^2 < rho^2  <=>  cos(phi - psi) > kappa.
      const double kappa = (R * R + dist * dist - rho * rho) / (2.0 * R * dist);
      if (!(kappa < 1.0)) return;
      const double psi = std::atan2(dy, dx);
      const double gap0 = std::hypot(c[2 * id] - item.x, c[2 * id + 1] - item.y) - rho;
      if (gap0 <= touch_tolerance(rho, scale)) {
        // Touching where the turn starts: it blocks if the turn goes towards it (the distance,
        // falling with cos(phi - psi), falls at the start) or ends nearer than rho.
        const double away = s > 0 ? -std::sin(phi0 - psi) : std::sin(phi0 - psi);
        if (away <= 0.0 || std::cos(phi1 - psi) > kappa) blocked = true;
        return;
      }
      double w = psi;  // psi brought into [lo - pi, lo + pi)
      while (w < lo - 0.5 * two_pi) w += two_pi;
      while (w >= lo + 0.5 * two_pi) w -= two_pi;
      const double best = (w >= lo && w <= hi) ? 1.0 : std::max(std::cos(lo - w), std::cos(hi - w));
      if (best > kappa) blocked = true;
    });
    if (blocked) return false;
    c[2 * id] = wrap(x_end);
    c[2 * id + 1] = by + R * std::sin(phi1);
    return true;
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
    insert(held, static_cast<int64_t>(i), p.centre.x, p.centre.y);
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
    double y = lift(id);
    if (slide && slide[q] != 0 && y == c[2 * id + 1] && on_floor(id)) {
      c[2 * id] = slide_to(id, slide[q]);
      y = r[id];
    } else if (pivot && pivot[q] != 0 && y == c[2 * id + 1] && pivot_over(id, pivot[q])) {
      y = c[2 * id + 1];
    }
    placed[id] = 1;
    const Placement p = dep.drop(r[id], c[2 * id], y);
    insert(held, id, p.centre.x, p.centre.y);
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
