#include "granpack/deposition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace granpack {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kRankFloor = 0, kRankWall = 1, kRankDisk = 2, kRankEquator = 3;

// Among candidates whose key is within tol of the best key, the lowest (rank, id) wins: the
// tie rule of SPEC 3.6. `highest` selects the best key as the maximum (falls) or minimum (slides).
template <class C>
C pick(const std::vector<C>& cands, double tol, bool highest) {
  double best = highest ? -kInf : kInf;
  for (const C& c : cands) best = highest ? std::max(best, c.key) : std::min(best, c.key);
  const C* win = nullptr;
  for (const C& c : cands) {
    const bool near = highest ? c.key >= best - tol : c.key <= best + tol;
    if (!near) continue;
    if (!win || c.rank < win->rank || (c.rank == win->rank && c.id < win->id)) win = &c;
  }
  return *win;
}

// Puts angle e into [lo, lo + 2 pi).
double wrap_from(double e, double lo) {
  double t = std::fmod(e - lo, 2.0 * kPi);
  if (t < 0.0) t += 2.0 * kPi;
  return lo + t;
}

}  // namespace

Deposition::Deposition(const DepositionParams& params, double r_big, double x_lo, double x_hi,
                       const double* radii, size_t n)
    : p_(params),
      tan_theta_(std::tan(params.theta)),
      grid_(r_big, x_lo, x_hi, radii, n),
      extent_(params.walls ? params.width : params.periodic ? kPeriodicExtent * params.width : 0.0),
      // a step starts with the disk in [0, width): its support lies within 2 r_big of there,
      // the slide's end within 2 r_big of that, and what it meets within 2 r_big more
      ghost_(params.periodic ? 6.0 * r_big : 0.0) {}

void Deposition::insert_images(int32_t id, double x, double y, double r) {
  if (!p_.periodic) return;
  const double w = p_.width;
  for (int k = -2; k <= 2; ++k) {  // width > 4 r_big: ghost_ < 1.5 width, two periods reach
    if (k == 0) continue;
    const double xs = x + k * w;
    if (xs > -ghost_ && xs < w + ghost_) grid_.insert(id, xs, y, r, k);
  }
}

void Deposition::wrap(Vec2& pos, int& on_image) const {
  if (!p_.periodic) return;
  if (pos.x >= p_.width) {
    pos.x -= p_.width;  // exact (Sterbenz): a step moves a disk less than a width
    --on_image;
  } else if (pos.x < 0.0) {
    pos.x += p_.width;
    ++on_image;
    if (pos.x >= p_.width) pos.x = 0.0;  // -tiny + width rounded up to the width
  }
}

void Deposition::add_placed(double r, const Placement& p) {
  const auto id = static_cast<int32_t>(disks_.size());
  grid_.insert(id, p.centre.x, p.centre.y, r);
  insert_images(id, p.centre.x, p.centre.y, r);
  disks_.push_back({p.centre.x, p.centre.y, r});
  stop_.push_back(static_cast<int8_t>(p.stop));
  supports_.push_back(p.support[0]);
  supports_.push_back(p.support[1]);
  top_ = std::max(top_, p.centre.y + r);
  extent_ = std::max(extent_, scene_extent(0.0, p.centre.x, p.centre.y, r));
}

void Deposition::add_placed(const PackingArrays& onto) {
  grid_.insert_all(onto.centres.data(), onto.radii.data(), onto.size());
  for (size_t i = 0; i < onto.size(); ++i) {
    const double x = onto.centres[2 * i], y = onto.centres[2 * i + 1], r = onto.radii[i];
    insert_images(static_cast<int32_t>(i), x, y, r);
    disks_.push_back({x, y, r});
    stop_.push_back(onto.stop[i]);
    supports_.push_back(onto.supports[2 * i]);
    supports_.push_back(onto.supports[2 * i + 1]);
    top_ = std::max(top_, y + r);
    extent_ = std::max(extent_, scene_extent(0.0, x, y, r));
  }
}

void Deposition::reserve(size_t n) {
  disks_.reserve(n);
  stop_.reserve(n);
  supports_.reserve(2 * n);
}

PackingArrays Deposition::release() {
  // Free the index first: the outputs are then built within the engine's own peak.
  grid_.clear();
  PackingArrays a;
  a.centres.resize(2 * disks_.size());
  a.radii.resize(disks_.size());
  for (size_t i = 0; i < disks_.size(); ++i) {
    a.centres[2 * i] = disks_[i].x;
    a.centres[2 * i + 1] = disks_[i].y;
    a.radii[i] = disks_[i].r;
  }
  std::vector<Disk>().swap(disks_);
  a.stop = std::move(stop_);
  a.supports = std::move(supports_);
  return a;
}

Deposition::Candidate Deposition::fall(double r, Vec2& pos, int64_t exclude, double tau) const {
  const double x = pos.x, y0 = pos.y;
  std::vector<Candidate>& cands = fall_buf_;
  cands.clear();
  double best = -kInf;
  if (r <= y0 + tau) {
    cands.push_back({r, kRankFloor, kFloor});
    best = r;
  }
  for (const GridLevel& L : grid_.levels()) {
    if (L.count == 0) continue;
    const double reach = r + L.r_bound;
    int64_t c_lo = L.col_of(x - reach), c_hi = L.col_of(x + reach);
    if (!L.clamp_cols(c_lo, c_hi)) continue;
    // Columns from the one under the disk outwards, so the highest landing is found early and
    // prunes the rest; in each column, rows from its top down to where no landing can beat it.
    // On a sparse level wider than the columns it holds, only the held ones (a big disk over a
    // few small ones far apart).
    const bool walk = L.sparse_range(c_lo, c_hi);
    if (walk) {
      held_.clear();
      for (const auto& kv : L.by_col)
        if (kv.first >= c_lo && kv.first <= c_hi) held_.push_back({kv.first, &kv.second});
    }
    const int64_t c_mid = std::clamp(L.col_of(x), c_lo, c_hi);
    const int64_t count = walk ? static_cast<int64_t>(held_.size()) : c_hi - c_lo + 1;
    // Rounding in the landing bound below: a few units of the scene scale (every |y| and landing
    // height is within extent_ + reach), and a relative 1e-9 of the reach to spare.
    const double margin = 1e-9 * reach + 16.0 * kEps * (extent_ + 2.0 * reach);
    for (int64_t k = 0; k < count; ++k) {
      int64_t c;
      const GridColumn* col;
      if (walk) {
        c = held_[k].first;
        col = held_[k].second;
      } else {
        // c_mid, then alternately right and left of it while both sides last, then the rest.
        const int64_t right = c_hi - c_mid, left = c_mid - c_lo, both = 2 * std::min(left, right);
        if (k <= both)
          c = k % 2 == 0 ? c_mid + k / 2 : c_mid - (k + 1) / 2;
        else
          c = right > left ? c_mid + (k - left) : c_mid - (k - right);
        if (!L.sparse) {
          col = &L.cols[static_cast<size_t>(c - L.col0)];  // within range: clamp_cols
        } else if (!(col = L.column(c))) {
          continue;
        }
      }
      const double top = col->top;
      if (top == -kInf || top + r < best - tau) continue;  // a landing here is at most top + r
      // The nearest a centre in this column can be to x, less what rounding in the column's
      // bounds and its disks' assignment to it can hide.
      const double ch = c * L.h;
      const double edge = std::max({0.0, ch - x, x - (ch + L.h)}) - 8.0 * kEps * (std::fabs(x) + std::fabs(ch) + L.h);
      if (edge >= reach) continue;
      const double e = std::max(edge, 0.0);
      const double rise = std::sqrt((reach - e) * (reach + e));  // max landing above a centre
      // The disks from the highest down; past the first centre lower than best - tau - rise
      // (with a margin for rounding) no landing can come within the tie of the best.
      const double below = tau + rise + margin;
      double stop_y = best - below;
      const GridItem* items = col->items.data();
      size_t i = col->items.size();
      if (y0 != kInf) {  // a fall again, from a finite height: skip the disks above it
        const int64_t row = std::min<int64_t>(L.row_of(y0 + tau), col->row_end() - 1);
        i = row < col->row0 ? 0 : col->at_row(row + 1);
        while (i > 0 && items[i - 1].y > y0 + tau) --i;
      }
      while (i > 0) {
        const GridItem& d = items[--i];
        if (d.y < stop_y) break;
        if (d.id == exclude) continue;
        const double reach_b = r + d.r;
        // Grazing (to within the tie tolerance): the fall does not press on it.
        if (std::fabs(x - d.x) >= reach_b - tau) continue;
        const double yc = landing_height(x, d.x, d.y, reach_b);
        if (yc > y0 + tau || yc < best - tau) continue;
        cands.push_back({yc, kRankDisk, d.id, d.image});
        if (yc > best) {
          best = yc;
          stop_y = best - below;
        }
      }
    }
  }
  const Candidate c = pick(cands, tau, true);
  pos.y = c.key;
  return c;
}

// Coulomb check of SPEC 3.3 for a disk resting at angle a from the top of its support, divided
// by the weight W: W sin a <= W cos a tan(theta) + C. Without cohesion W drops out (a weight
// that under- or overflows cannot decide); with it, C / W may be 0 or infinite, as it should.
// The angle is not needed: with the centre offset (u, v) = (|dx|, dy) from the support, at
// distance d, sin a = u / d and cos a = v / d, so the test is u <= v tan(theta) + (C / W) d --
// no libm call unless there is cohesion (one sqrt).
bool Deposition::stable_on(double r, double u, double v) const {
  if (p_.cohesion == 0.0) return u <= v * tan_theta_;
  const double c_per_w = p_.cohesion / (p_.gs * kPi * r * r);
  return u <= v * tan_theta_ + c_per_w * std::sqrt(u * u + v * v);
}

Deposition::Candidate Deposition::slide(double r, Vec2 pos, int64_t on, int on_image, double a0,
                                        double tau, double& a_event) const {
  const Vec2 b = centre(on, on_image);
  const double reach = r + disks_[on].r;
  const int s = pos.x - b.x >= 0.0 ? 1 : -1;
  const double tau_a = tau / reach;

  // Floor, wall and equator end the arc wherever it has not ended before.
  std::vector<Candidate>& ev = slide_buf_;
  ev.clear();
  if (pos.y - r <= tau) {
    ev.push_back({a0, kRankFloor, kFloor});
  } else if (b.y - r <= tau) {
    const double u = std::clamp(r - b.y, 0.0, reach);
    ev.push_back({std::max(angle_at_depth(u, reach), a0), kRankFloor, kFloor});
  }
  if (p_.walls) {
    const double gap = s > 0 ? p_.width - r - pos.x : pos.x - r;
    const double u = s > 0 ? p_.width - r - b.x : b.x - r;  // sideways run to the wall
    const int64_t wall = s > 0 ? kRightWall : kLeftWall;
    if (gap <= tau)
      ev.push_back({a0, kRankWall, wall});
    else if (std::fabs(reach - u) <= tau)  // reached at the equator, to within the tie
      ev.push_back({std::max(kHalfPi, a0), kRankWall, wall});
    else if (u < reach)
      ev.push_back({std::max(angle_at_offset(std::max(u, 0.0), reach), a0), kRankWall, wall});
  }
  ev.push_back({std::max(kHalfPi, a0), kRankEquator, kNoSupport});
  double arc_end = kInf;
  for (const Candidate& e : ev) arc_end = std::min(arc_end, e.key);
  const double a_max = arc_end + tau_a;

  // Disks: walk the arc in growing sub-arcs and stop at the first one that holds an event.
  double first_disk = kInf;
  // The whole remaining arc lies in this box (x and y are monotone on the quadrant): a disk
  // whose contact circle misses the box cannot be met, and needs no trigonometry.
  const Vec2 p_end = arc_point(b, reach, s, std::min(a_max, kHalfPi));
  const double box_x0 = std::min(pos.x, p_end.x), box_x1 = std::max(pos.x, p_end.x);
  const double box_y0 = std::min(pos.y, p_end.y), box_y1 = std::max(pos.y, p_end.y);
  auto consider = [&](const GridItem& d) {
    const int32_t id = d.id;
    if (id == on) return;
    const Vec2 c{d.x, d.y};
    const double reach_c = r + d.r;
    const double ox = std::max({box_x0 - c.x, 0.0, c.x - box_x1});
    const double oy = std::max({box_y0 - c.y, 0.0, c.y - box_y1});
    const double lim = reach_c + 2.0 * tau;
    if (ox * ox + oy * oy > lim * lim) return;
    const double bcx = c.x - b.x, bcy = c.y - b.y, far = reach + reach_c;
    if (bcx * bcx + bcy * bcy > far * far) return;  // C cannot meet the slide circle
    const double g0 = std::sqrt((pos.x - c.x) * (pos.x - c.x) + (pos.y - c.y) * (pos.y - c.y)) - reach_c;
    double alpha = 0.0, beta = 0.0;
    const bool crosses = arc_crossing(b, reach, s, c, reach_c, tau, alpha, beta);
    double e = kInf;
    if (g0 <= tau) {  // touching at the start: an event now if the motion presses into it
      const Vec2 v = arc_velocity(s, a0);
      if (v.x * (c.x - pos.x) + v.y * (c.y - pos.y) > 0.0) {
        e = a0;
      } else if (crosses) {
        e = wrap_from(alpha - beta, a0 - tau_a);
        if (e <= a0 + tau_a) e = kInf;  // grazing, or the exit point we are at
      }
    } else if (crosses) {
      e = std::max(wrap_from(alpha - beta, a0 - tau_a), a0);
    }
    if (e <= a_max) {
      ev.push_back({e, kRankDisk, id, d.image});
      first_disk = std::min(first_disk, e);
    }
  };
  // First sub-arc: a radius of A long, or 1/64 rad when that is not much longer (a small disk on
  // a big one would otherwise scan a box of thousands of its own cells at once).
  double lo = a0, step = std::max(r / reach, std::min(1.0 / 64.0, 8.0 * r / reach));
  // The sub-arcs' boxes grow from the start point: each holds the arc so far (x and y are
  // monotone on the quadrant, and pos is the arc's start to within the tie, which the margin
  // 2 tau covers), and the grid visits each disk once over all of them.
  visited_.clear();
  double x0 = pos.x, x1 = pos.x, y0 = pos.y, y1 = pos.y;
  const double grow = r + 2.0 * tau;
  while (true) {
    const double hi = std::min(lo + step, a_max);
    const Vec2 p_hi = arc_point(b, reach, s, hi);
    x0 = std::min(x0, p_hi.x), x1 = std::max(x1, p_hi.x), y0 = std::min(y0, p_hi.y), y1 = std::max(y1, p_hi.y);
    grid_.visit_growing(x0 - grow, x1 + grow, y0 - grow, y1 + grow, visited_, consider);
    if (first_disk <= hi || hi >= a_max) break;
    lo = hi;
    step *= 2.0;
  }
  const Candidate win = pick(ev, tau_a, false);
  a_event = win.key;
  return win;
}

void Deposition::set_one_contact_rule(double theta, double cohesion) {
  tan_theta_ = std::tan(theta);
  p_.cohesion = cohesion;
}

Placement Deposition::drop(double r, double x_drop, double y_start) {
  // A fall from a given centre (settling) may start above every placed disk.
  const double scale = std::isfinite(y_start)
                           ? std::max(scale_for(r, x_drop), scene_extent(0.0, x_drop, y_start, r))
                           : scale_for(r, x_drop);
  const double tau = tie_tolerance(r, scale);
  const int64_t self = static_cast<int64_t>(disks_.size());
  const long max_events = 100000 + 10 * static_cast<long>(disks_.size());
  Placement out;
  Vec2 pos{x_drop, y_start};
  int64_t exclude = kNoSupport;
  long events = 0;
  bool done = false;
  int image = 0;  // of the disk rested on
  while (!done) {
    wrap(pos, image);  // a fall again from past a seam
    const Candidate hit = fall(r, pos, exclude, tau);
    if (hit.rank == kRankFloor) {
      out.stop = Stop::Floor;
      out.support[0] = kFloor;
      break;
    }
    int64_t on = hit.id;
    image = hit.image;
    while (true) {
      wrap(pos, image);
      if (++events > max_events)
        throw std::runtime_error("deposition: disk " + std::to_string(self) +
                                 " did not come to rest after " + std::to_string(max_events) +
                                 " events (a bug: please report its radii and drops)");
      const Vec2 b = centre(on, image);
      if (stable_on(r, std::fabs(pos.x - b.x), pos.y - b.y)) {
        out.stop = Stop::Perched;
        out.support[0] = on;
        done = true;
        break;
      }
      const double a0 = std::atan2(std::fabs(pos.x - b.x), pos.y - b.y);
      const double reach = r + disks_[on].r;
      const int s = pos.x - b.x >= 0.0 ? 1 : -1;
      double a = a0;
      const Candidate e = slide(r, pos, on, image, a0, tau, a);
      if (a > a0) pos = arc_point(b, reach, s, a);
      if (e.rank == kRankFloor) {
        pos.y = r;
        out.stop = Stop::Floor;
        out.support[0] = on;
        out.support[1] = kFloor;
        done = true;
      } else if (e.rank == kRankWall) {
        pos.x = e.id == kRightWall ? p_.width - r : r;
        out.stop = Stop::Wall;
        out.support[0] = on;
        out.support[1] = e.id;
        done = true;
      } else if (e.rank == kRankDisk) {
        // Brackets within the tie tolerance: a centre exactly above C counts as cradled.
        const double cx = centre(e.id, e.image).x;
        if ((b.x - tau <= pos.x && pos.x <= cx + tau) || (cx - tau <= pos.x && pos.x <= b.x + tau)) {
          out.stop = Stop::Cradled;
          out.support[0] = on;
          out.support[1] = e.id;
          done = true;
        } else {
          on = e.id;  // rests on the new disk alone: check it again
          image = e.image;
          continue;
        }
      } else {  // past the equator: fall freely again, not onto the disk just left
        pos = {b.x + s * reach, b.y};
        exclude = on;
      }
      break;
    }
  }
  wrap(pos, image);
  out.centre = pos;
  add_placed(r, out);
  return out;
}

namespace {

std::string at(const char* name, size_t i) { return Param{name, static_cast<long long>(i)}.str(); }
Param el(const char* name, size_t i, const char* suffix = "") {
  return Param{name, static_cast<long long>(i), suffix};
}

// The caller is not trusted: every array is checked before the index is built.
void check_inputs(const DepositionParams& params, const double* radii, const double* x_drop,
                  size_t n, const PackingArrays& onto) {
  const size_t m = onto.size();
  if (onto.centres.size() != 2 * m || onto.stop.size() != m || onto.supports.size() != 2 * m)
    throw std::invalid_argument("onto arrays have inconsistent lengths: " + std::to_string(m) +
                                " radii, " + std::to_string(onto.centres.size()) + " centre coordinates, " +
                                std::to_string(onto.stop.size()) + " stop codes, " +
                                std::to_string(onto.supports.size()) + " support entries");
  check_length(Param{"width"}, params.width);
  if (!(params.theta >= 0.0 && params.theta < kHalfPi))
    throw std::invalid_argument("theta must be in [0, pi/2), got " + fmt_double(params.theta));
  if (!(params.cohesion >= 0.0) || !std::isfinite(params.cohesion))
    throw std::invalid_argument("cohesion must be >= 0 and finite, got " + fmt_double(params.cohesion));
  if (!(params.gs > 0.0) || !std::isfinite(params.gs))
    throw std::invalid_argument("gs must be positive and finite, got " + fmt_double(params.gs));
  if (params.periodic && params.walls)
    throw std::invalid_argument("periodic: a periodic box has no walls (walls must be false)");
  double extent = params.walls ? params.width : params.periodic ? kPeriodicExtent * params.width : 0.0;
  for (size_t i = 0; i < m; ++i) {
    const double r = onto.radii[i], x = onto.centres[2 * i], y = onto.centres[2 * i + 1];
    check_length(el("onto.radii", i), r);
    check_coordinate(el("onto.centers", i, "[0]"), x);
    check_coordinate(el("onto.centers", i, "[1]"), y);
    if (onto.stop[i] < 0 || onto.stop[i] > static_cast<int8_t>(Stop::Cradled))
      throw std::invalid_argument(at("onto.stop_code", i) + " = " + std::to_string(onto.stop[i]) +
                                  " is not a stop code (0 floor, 1 wall, 2 perched, 3 cradled)");
    for (int k = 0; k < 2; ++k) {
      const int64_t s = onto.supports[2 * i + k];
      // any other disk: after settling (SPEC 7.2) a disk may rest on one placed after it
      if (s < kNoSupport || s >= static_cast<int64_t>(m) || s == static_cast<int64_t>(i))
        throw std::invalid_argument(at("onto.supports", i) + "[" + std::to_string(k) + "] = " +
                                    std::to_string(s) + " points to no other disk nor a boundary "
                                    "(-1 floor, -2 left wall, -3 right wall, -4 none)");
    }
    if (params.periodic && !(x >= 0.0 && x < params.width))
      throw std::invalid_argument(at("onto.centers", i) + "[0] = " + fmt_double(x) +
                                  " is outside the period [0, width) = [0, " +
                                  fmt_double(params.width) + ")");
    if (params.periodic && !(4.0 * r < params.width))
      throw std::invalid_argument(at("onto.radii", i) + " = " + fmt_double(r) +
                                  " is not below a quarter of the period " + fmt_double(params.width));
    extent = std::max(extent, scene_extent(0.0, x, y, r));
  }
  for (size_t i = 0; i < m; ++i) check_resolution(el("onto.radii", i), onto.radii[i], extent);
  for (size_t i = 0; i < n; ++i) {
    const double r = radii[i], x = x_drop[i];
    check_length(el("radii", i), r);
    check_coordinate(el("x_drop", i), x);
    if (params.walls && !(2.0 * r <= params.width))
      throw std::invalid_argument(at("radii", i) + " = " + fmt_double(r) +
                                  " exceeds half the width " + fmt_double(params.width));
    if (params.walls && !(x >= r && x <= params.width - r))
      throw std::invalid_argument(at("x_drop", i) + " = " + fmt_double(x) +
                                  " is outside [r, width - r] for r = " + fmt_double(r));
    // a pair touches through one image only, and the index's images reach two periods
    if (params.periodic && !(4.0 * r < params.width))
      throw std::invalid_argument(at("radii", i) + " = " + fmt_double(r) +
                                  " is not below a quarter of the period " + fmt_double(params.width));
    if (params.periodic && !(x >= 0.0 && x < params.width))
      throw std::invalid_argument(at("x_drop", i) + " = " + fmt_double(x) +
                                  " is outside the period [0, width) = [0, " +
                                  fmt_double(params.width) + ")");
  }
  // The resolution limit against the scene known before the first drop (the pile's growth is
  // checked as it happens).
  for (size_t i = 0; i < n; ++i) extent = std::max(extent, std::fabs(x_drop[i]) + radii[i]);
  for (size_t i = 0; i < n; ++i) check_resolution(el("radii", i), radii[i], extent + radii[i]);
}

}  // namespace

DepositionResult deposit(const DepositionParams& params, const double* radii,
                         const double* x_drop, size_t n, const PackingArrays& onto,
                         const std::function<bool(size_t)>& progress) {
  check_inputs(params, radii, x_drop, n, onto);
  const size_t m = onto.size();
  double r_big = 0.0, x_lo = 0.0, x_hi = params.width;
  for (size_t i = 0; i < n; ++i) {
    r_big = std::max(r_big, radii[i]);
    x_lo = std::min(x_lo, x_drop[i] - radii[i]);
    x_hi = std::max(x_hi, x_drop[i] + radii[i]);
  }
  for (size_t i = 0; i < m; ++i) {
    r_big = std::max(r_big, onto.radii[i]);
    x_lo = std::min(x_lo, onto.centres[2 * i]);
    x_hi = std::max(x_hi, onto.centres[2 * i]);
  }
  if (params.periodic) {  // the images the index holds
    x_lo = -6.0 * r_big;
    x_hi = params.width + 6.0 * r_big;
  }
  DepositionResult res;
  if (r_big == 0.0) {
    res.arrays = onto;
    return res;
  }
  Deposition dep(params, r_big, x_lo, x_hi, radii, n);
  dep.reserve(n + m);
  try {
    dep.add_placed(onto);
  } catch (const std::length_error&) {
    throw std::invalid_argument(
        "onto: its disks are scattered over far more height than they fill: not a deposited "
        "packing, and too sparse for the spatial index");
  }
  constexpr size_t kProgressEvery = 4096;
  for (size_t i = 0; i < n; ++i) {
    if (progress && i % kProgressEvery == 0 && i > 0 && !progress(i)) {
      res.completed = false;
      break;
    }
    // The pile may have grown beyond what this disk's size can resolve (a tall column).
    const double scale = dep.scale_for(radii[i], x_drop[i]);
    if (!(radii[i] >= kResolution * scale))
      throw std::invalid_argument(at("radii", i) + " = " + fmt_double(radii[i]) +
                                  " is below " + fmt_double(kResolution) + " of the scene scale " +
                                  fmt_double(scale) +
                                  " the packing has grown to: double precision cannot resolve "
                                  "its contacts there");
    dep.drop(radii[i], x_drop[i]);
  }
  res.arrays = dep.release();
  return res;
}

}  // namespace granpack
