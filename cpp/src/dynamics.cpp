#include "granpack/dynamics.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "granpack/contacts.hpp"
#include "granpack/deposition.hpp"
#include "granpack/limits.hpp"

namespace granpack {
namespace {

constexpr double kPi = 3.14159265358979323846;

// One candidate contact, laid out for the sweep.
struct Pair {
  int32_t i, j;       // j < 0: floor or wall (fixed, infinitely heavy)
  double nx, ny;      // unit normal from i towards j
  double ri, rj;      // lever arms (rj = 0 for a boundary)
  double wn, wt;      // inverse of the normal and tangential Delassus entries
  double b;           // gap / dt (overlap: relaxed): u_N + b >= 0 at the end of the step
  double scale;       // lighter weight * dt: the impulse scale of the sweep tolerance
  double pn, pt;      // impulses
};

struct Bodies {
  std::vector<double> inv_m, inv_i;  // inverse mass and inertia (inertia 0 when locked)
  std::vector<double> v;             // 3N
};

Bodies make_bodies(const DynamicsParams& p, const double* radii, size_t n) {
  Bodies b;
  b.inv_m.resize(n);
  b.inv_i.resize(n);
  for (size_t k = 0; k < n; ++k) {
    const double m = p.gs * kPi * radii[k] * radii[k];
    b.inv_m[k] = 1.0 / m;
    b.inv_i[k] = p.rotation_free ? 2.0 / (m * radii[k] * radii[k]) : 0.0;  // I = m r^2 / 2
  }
  b.v.assign(3 * n, 0.0);
  return b;
}

void fill_pair(Pair& c, const Bodies& b, double dt) {
  const size_t i = static_cast<size_t>(c.i);
  double wnn = b.inv_m[i], wtt = b.inv_m[i] + b.inv_i[i] * c.ri * c.ri;
  double scale = 1.0 / b.inv_m[i];
  if (c.j >= 0) {
    const size_t j = static_cast<size_t>(c.j);
    wnn += b.inv_m[j];
    wtt += b.inv_m[j] + b.inv_i[j] * c.rj * c.rj;
    scale = std::min(scale, 1.0 / b.inv_m[j]);
  }
  c.wn = 1.0 / wnn;
  c.wt = 1.0 / wtt;
  c.scale = scale * dt;
}

// Adds the impulse (dpn, dpt) of contact c to the velocities.
inline void apply(const Pair& c, Bodies& b, double dpn, double dpt) {
  const double tx = -c.ny, ty = c.nx;
  const double px = -dpn * c.nx + dpt * tx, py = -dpn * c.ny + dpt * ty;  // on i
  double* vi = &b.v[3 * static_cast<size_t>(c.i)];
  const double mi = b.inv_m[static_cast<size_t>(c.i)];
  vi[0] += mi * px;
  vi[1] += mi * py;
  vi[2] += b.inv_i[static_cast<size_t>(c.i)] * c.ri * dpt;
  if (c.j >= 0) {
    double* vj = &b.v[3 * static_cast<size_t>(c.j)];
    const double mj = b.inv_m[static_cast<size_t>(c.j)];
    vj[0] -= mj * px;
    vj[1] -= mj * py;
    vj[2] += b.inv_i[static_cast<size_t>(c.j)] * c.rj * dpt;
  }
}

// One projected Gauss-Seidel update of contact c; returns its largest impulse change over its
// scale.
inline double relax(Pair& c, Bodies& b, double mu, double c_dt) {
  const double* vi = &b.v[3 * static_cast<size_t>(c.i)];
  double dvx = -vi[0], dvy = -vi[1], spin = vi[2] * c.ri;
  if (c.j >= 0) {
    const double* vj = &b.v[3 * static_cast<size_t>(c.j)];
    dvx += vj[0];
    dvy += vj[1];
    spin += vj[2] * c.rj;
  }
  const double un = dvx * c.nx + dvy * c.ny;
  const double ut = -dvx * c.ny + dvy * c.nx - spin;
  const double pn = std::max(0.0, c.pn - (un + c.b) * c.wn);
  const double bound = mu * pn + c_dt;
  const double pt = std::clamp(c.pt + ut * c.wt, -bound, bound);
  const double dpn = pn - c.pn, dpt = pt - c.pt;
  if (dpn == 0.0 && dpt == 0.0) return 0.0;
  apply(c, b, dpn, dpt);
  c.pn = pn;
  c.pt = pt;
  return std::max(std::fabs(dpn), std::fabs(dpt)) / c.scale;
}

// Sweeps until no impulse changes by more than tol (or max_sweeps), alternating direction.
int64_t sweep(std::vector<Pair>& pairs, Bodies& b, double mu, double c_dt, int max_sweeps,
              double tol) {
  int64_t k = 0;
  for (; k < max_sweeps; ++k) {
    double worst = 0.0;
    if (k % 2 == 0)
      for (auto& c : pairs) worst = std::max(worst, relax(c, b, mu, c_dt));
    else
      for (auto it = pairs.rbegin(); it != pairs.rend(); ++it) worst = std::max(worst, relax(*it, b, mu, c_dt));
    if (worst <= tol) return k + 1;
  }
  return k;
}

inline int64_t pair_key(int64_t i, int64_t j, int64_t n) { return i * (n + 4) + (j + 4); }

void check_params(const DynamicsParams& p, const double* radii, size_t n) {
  if (!(p.theta >= 0.0 && p.theta < kPi / 2))
    throw std::invalid_argument("theta must be in [0, pi/2), got " + fmt_double(p.theta));
  if (!(p.cohesion >= 0.0 && std::isfinite(p.cohesion)))
    throw std::invalid_argument("cohesion must be finite and >= 0, got " + fmt_double(p.cohesion));
  if (!(p.gs > 0.0 && std::isfinite(p.gs)))
    throw std::invalid_argument("gs must be finite and > 0, got " + fmt_double(p.gs));
  if (p.max_sweeps < 1) throw std::invalid_argument("max_sweeps must be >= 1");
  if (!(p.skin > 0.0 && p.skin <= 1.0))
    throw std::invalid_argument("skin must be in (0, 1], got " + fmt_double(p.skin));
  for (size_t k = 0; k < n; ++k)
    if (!(radii[k] > 0.0 && std::isfinite(radii[k])))
      throw std::invalid_argument("radii[" + std::to_string(k) + "] must be positive and finite");
}

double mean_radius(const double* radii, size_t n) {
  double s = 0.0;
  for (size_t k = 0; k < n; ++k) s += radii[k];
  return n ? s / static_cast<double>(n) : 1.0;
}

}  // namespace

DynamicsReport run_dynamics(const DynamicsParams& params, const double* radii, size_t n,
                            DynamicsState& st, int64_t max_steps, double rest_speed,
                            const std::function<bool(size_t)>& progress) {
  check_params(params, radii, n);
  if (st.centres.size() != 2 * n || st.vel.size() != 3 * n)
    throw std::invalid_argument("dynamics state does not match the number of disks");
  if (st.ci.size() != st.cj.size() || st.ci.size() != st.pn.size() || st.ci.size() != st.pt.size())
    throw std::invalid_argument("dynamics state: contact arrays of different lengths");
  DynamicsReport rep;
  if (n == 0 || max_steps <= 0) return rep;
  const double r_mean = mean_radius(radii, n);
  const double dt = params.dt > 0.0 ? params.dt : kStepFraction * std::sqrt(r_mean);
  const double mu = std::tan(params.theta), c_dt = params.cohesion * dt;
  Bodies b = make_bodies(params, radii, n);
  b.v = st.vel;
  double r_min = radii[0], total_w = 0.0;
  for (size_t k = 0; k < n; ++k) {
    r_min = std::min(r_min, radii[k]);
    total_w += 1.0 / b.inv_m[k];
  }

  // Warm start: the impulses of the previous call, by contact.
  std::unordered_map<int64_t, std::pair<double, double>> warm;
  warm.reserve(st.ci.size() * 2);
  for (size_t q = 0; q < st.ci.size(); ++q)
    warm[pair_key(st.ci[q], st.cj[q], static_cast<int64_t>(n))] = {st.pn[q], st.pt[q]};

  std::vector<Pair> pairs;
  std::vector<double> built_at(2 * n);
  const double rebuild_at = 0.45 * params.skin * r_min;  // a pair outside the list is farther
  // than 2 skin r_min apart: it cannot close before some disk moves half that
  auto rebuild = [&]() {
    if (!pairs.empty()) {
      warm.clear();
      for (const auto& c : pairs)
        if (c.pn != 0.0 || c.pt != 0.0) warm[pair_key(c.i, c.j, static_cast<int64_t>(n))] = {c.pn, c.pt};
    }
    const ContactList cl = find_contacts(st.centres.data(), radii, n, params.width, params.walls,
                                         params.skin);
    pairs.clear();
    pairs.reserve(cl.size());
    std::vector<double> height;
    height.reserve(cl.size());
    for (size_t q = 0; q < cl.size(); ++q) {
      Pair c{};
      c.i = static_cast<int32_t>(cl.i[q]);
      c.j = static_cast<int32_t>(cl.j[q]);
      c.ri = radii[cl.i[q]];
      c.rj = cl.j[q] >= 0 ? radii[cl.j[q]] : 0.0;
      fill_pair(c, b, dt);
      const auto it = warm.find(pair_key(cl.i[q], cl.j[q], static_cast<int64_t>(n)));
      if (it != warm.end()) {
        c.pn = it->second.first;
        c.pt = it->second.second;
      }
      pairs.push_back(c);
      height.push_back(st.centres[2 * cl.i[q] + 1]);
    }
    // Top down: one sweep passes the weight of a column down the whole pile.
    std::vector<size_t> order(pairs.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](size_t a, size_t c) { return height[a] > height[c]; });
    std::vector<Pair> sorted(pairs.size());
    for (size_t q = 0; q < order.size(); ++q) sorted[q] = pairs[order[q]];
    pairs.swap(sorted);
    built_at = st.centres;
    ++rep.rebuilds;
  };
  auto geometry = [&]() {  // normals and gaps at the current centres
    for (auto& c : pairs) {
      const double xi = st.centres[2 * c.i], yi = st.centres[2 * c.i + 1];
      double g;
      if (c.j >= 0) {
        const double dx = st.centres[2 * c.j] - xi, dy = st.centres[2 * c.j + 1] - yi;
        const double d = std::hypot(dx, dy);
        c.nx = d > 0.0 ? dx / d : 0.0;
        c.ny = d > 0.0 ? dy / d : 1.0;
        g = d - c.ri - c.rj;
      } else if (c.j == kFloor) {
        c.nx = 0.0, c.ny = -1.0, g = yi - c.ri;
      } else if (c.j == kLeftWall) {
        c.nx = -1.0, c.ny = 0.0, g = xi - c.ri;
      } else {
        c.nx = 1.0, c.ny = 0.0, g = params.width - xi - c.ri;
      }
      c.b = (g >= 0.0 ? g : params.overlap_relax * g) / dt;
    }
  };

  rebuild();
  int quiet = 0;
  auto last_report = std::chrono::steady_clock::now();
  for (int64_t s = 0; s < max_steps; ++s) {
    double moved = 0.0;
    for (size_t k = 0; k < 2 * n; ++k) moved = std::max(moved, std::fabs(st.centres[k] - built_at[k]));
    if (moved > rebuild_at) rebuild();
    geometry();
    if (params.quench) std::fill(b.v.begin(), b.v.end(), 0.0);
    for (size_t k = 0; k < n; ++k) b.v[3 * k + 1] -= dt;  // gravity, g = 1
    for (const auto& c : pairs)
      if (c.pn != 0.0 || c.pt != 0.0) apply(c, b, c.pn, c.pt);  // last step's impulses
    rep.sweeps += sweep(pairs, b, mu, c_dt, params.max_sweeps, params.sweep_tol);
    double vmax = 0.0;
    for (size_t k = 0; k < n; ++k) {
      st.centres[2 * k] += dt * b.v[3 * k];
      st.centres[2 * k + 1] += dt * b.v[3 * k + 1];
      const double speed = std::hypot(b.v[3 * k], b.v[3 * k + 1]) + radii[k] * std::fabs(b.v[3 * k + 2]);
      vmax = std::max(vmax, speed / std::sqrt(radii[k]));
    }
    ++rep.steps;
    rep.vmax = vmax;
    // At rest: two quiet steps in a row (the step of a plastic impact stops a disk dead, but
    // its impulse is the impact's, not the weight's; the next step's is the weight's).
    quiet = vmax <= rest_speed ? quiet + 1 : 0;
    if (quiet >= 2) {
      rep.at_rest = true;
      break;
    }
    if (progress) {
      const auto now = std::chrono::steady_clock::now();
      if (now - last_report > std::chrono::milliseconds(200)) {
        last_report = now;
        if (!progress(static_cast<size_t>(rep.steps))) {
          rep.completed = false;
          break;
        }
      }
    }
  }
  // Report: kinetic energy, and how far the last step's forces are from balancing the weight.
  double kin = 0.0, imb = 0.0;
  std::vector<double> f(3 * n, 0.0);
  for (size_t k = 0; k < n; ++k) {
    const double m = 1.0 / b.inv_m[k];
    kin += 0.5 * m * (b.v[3 * k] * b.v[3 * k] + b.v[3 * k + 1] * b.v[3 * k + 1]) +
           (params.rotation_free ? 0.25 * m * radii[k] * radii[k] * b.v[3 * k + 2] * b.v[3 * k + 2] : 0.0);
    f[3 * k + 1] = -m;
  }
  for (const auto& c : pairs) {
    const double tx = -c.ny, ty = c.nx;
    const double fx = (-c.pn * c.nx + c.pt * tx) / dt, fy = (-c.pn * c.ny + c.pt * ty) / dt;
    f[3 * c.i] += fx, f[3 * c.i + 1] += fy, f[3 * c.i + 2] += c.pt / dt;
    if (c.j >= 0) f[3 * c.j] -= fx, f[3 * c.j + 1] -= fy, f[3 * c.j + 2] += c.pt / dt;
  }
  for (size_t k = 0; k < n; ++k)
    imb += std::fabs(f[3 * k]) + std::fabs(f[3 * k + 1]) + (params.rotation_free ? std::fabs(f[3 * k + 2]) : 0.0);
  rep.kinetic = kin / (total_w * r_mean);
  rep.imbalance = imb / total_w;
  st.vel = b.v;
  st.ci.clear(), st.cj.clear(), st.pn.clear(), st.pt.clear();
  for (const auto& c : pairs)
    if (c.pn != 0.0 || c.pt != 0.0) {
      st.ci.push_back(c.i), st.cj.push_back(c.j), st.pn.push_back(c.pn), st.pt.push_back(c.pt);
    }
  return rep;
}

}  // namespace granpack
