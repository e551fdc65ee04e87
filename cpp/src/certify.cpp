#include "granpack/certify.hpp"

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <limits>
#include <string>

#include "granpack/deposition.hpp"
#include "granpack/ordering.hpp"

namespace granpack {
namespace {

using SpMat = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;
using Solver = Eigen::SimplicialLDLT<SpMat, Eigen::Lower, Eigen::AMDOrdering<int>>;
// project_forces assembles its matrix already in elimination order (upper triangle), which
// Eigen then factorises in place: no ordering or permuted copy of its own.
using InPlaceSolver = Eigen::SimplicialLDLT<SpMat, Eigen::Upper, Eigen::NaturalOrdering<int>>;

// Each disk's place in an AMD ordering of the disk graph (disks touching through a contact).
std::vector<int> disk_rank(const int64_t* ci, const int64_t* cj, size_t m, size_t n) {
  std::vector<std::pair<int64_t, int64_t>> edges;
  edges.reserve(m);
  for (size_t q = 0; q < m; ++q)
    if (cj[q] >= 0) edges.emplace_back(ci[q], cj[q]);
  const std::vector<int64_t> order = amd_order(n, edges);
  std::vector<int> rank(n);
  for (size_t k = 0; k < n; ++k) rank[order[k]] = static_cast<int>(k);
  return rank;
}

// close_gaps: done when every gap is this small (relative), far inside the contact tolerance;
constexpr double kCloseTol = 1e-14;

// project_forces: a contact with no force may still take this fraction of its disk's weight
// per step, and only a variable above the second fraction shortens a step (smaller ones are
// clipped at zero instead). Near a network (an LP's forces, a held one) the small floors keep
// the correction small and local. From a point still far off (`far`: the splitting's) they
// made it crawl (a settled 10^4-disk square box, free: 30 steps, 2.4 to 0.53 of a disk's load,
// then the LP); the large ones took 8-10 steps on settled 3000-10^4-disk packings and 9 on a
// settled 10^5 column, against 18-30 (bench/results/polish-floors.md).
constexpr double kNearScaleFloor = 1e-3, kNearBlockFloor = 1e-3;
constexpr double kFarScaleFloor = 1e-2, kFarBlockFloor = 1.0;
// ... the large ones only while some disk is off by more than this fraction of its weight:
// nearer, clipping below a whole weight stalls the last steps (at 1e-8 to 1e-6).
constexpr double kFarUntil = 1e-2;
// A polish whose best residual has not fallen by 1 % in this many steps has stalled: on
// packings that are not stable it sits at one value or alternates between two (a clipped
// contact taken up and dropped again), 30 steps long; those that succeed make a new best
// within 1-3 steps throughout (bench/results/polish-floors.md).
constexpr int kStallSteps = 5;

void check_pairs(const int64_t* ci, const int64_t* cj, size_t m, size_t n) {
  for (size_t q = 0; q < m; ++q)
    if (ci[q] < 0 || ci[q] >= static_cast<int64_t>(n) || cj[q] >= static_cast<int64_t>(n) ||
        cj[q] < kRightWall || cj[q] == ci[q])
      throw std::invalid_argument("contact " + std::to_string(q) + " (" + std::to_string(ci[q]) +
                                  ", " + std::to_string(cj[q]) + ") names no pair of this packing");
}

}  // namespace

namespace {

// What disk i may touch while it is placed: a placed disk (k >= 0) or a boundary.
struct Partner {
  int64_t k;
  double force;
};

// A uniform grid of the disks placed so far (cell = the largest diameter), for overlap queries.
class PlacedGrid {
 public:
  PlacedGrid(const double* c, size_t n, double r_max) {
    h_ = 2.0 * r_max;
    double x_lo = 0.0, x_hi = 0.0, y_hi = 0.0;
    for (size_t i = 0; i < n; ++i) {
      x_lo = std::min(x_lo, c[2 * i]), x_hi = std::max(x_hi, c[2 * i]);
      y_hi = std::max(y_hi, c[2 * i + 1]);
    }
    x0_ = x_lo - h_;
    nx_ = static_cast<int64_t>((x_hi - x0_) / h_) + 3;
    ny_ = static_cast<int64_t>(std::max(y_hi, 0.0) / h_) + 3;
    cells_.resize(static_cast<size_t>(nx_ * ny_));
  }
  void insert(int64_t k, double x, double y) { cells_[cell(x, y)].push_back(k); }
  // Calls f(k) for every placed disk whose cell lies within `reach` of (x, y).
  template <class F>
  void near(double x, double y, double reach, F&& f) const {
    const int64_t c0 = col(x - reach), c1 = col(x + reach), r0 = row(y - reach), r1 = row(y + reach);
    for (int64_t cc = c0; cc <= c1; ++cc)
      for (int64_t rr = r0; rr <= r1; ++rr)
        for (int64_t k : cells_[static_cast<size_t>(rr * nx_ + cc)]) f(k);
  }

 private:
  int64_t col(double x) const {
    return std::clamp(static_cast<int64_t>(std::floor((x - x0_) / h_)), int64_t{0}, nx_ - 1);
  }
  int64_t row(double y) const {
    return std::clamp(static_cast<int64_t>(std::floor(y / h_)), int64_t{0}, ny_ - 1);
  }
  size_t cell(double x, double y) const { return static_cast<size_t>(row(y) * nx_ + col(x)); }
  double h_ = 1.0, x0_ = 0.0;
  int64_t nx_ = 1, ny_ = 1;
  std::vector<std::vector<int64_t>> cells_;
};

// The set where disk i touches partner k: a circle (disk) or a line (floor, wall).
struct Locus {
  bool circle;
  double cx, cy, R;  // circle: centre and radius r_i + r_k
  double px, py, dx, dy;  // line: a point and its unit direction
};

Locus locus_of(const double* c, const double* r, double width, int64_t i, int64_t k) {
  const double ri = r[i];
  if (k >= 0) return {true, c[2 * k], c[2 * k + 1], ri + r[k], 0, 0, 0, 0};
  if (k == kFloor) return {false, 0, 0, 0, 0.0, ri, 1.0, 0.0};
  if (k == kLeftWall) return {false, 0, 0, 0, ri, 0.0, 0.0, 1.0};
  return {false, 0, 0, 0, width - ri, 0.0, 0.0, 1.0};
}

// The point of the locus nearest p.
bool project_on(const Locus& L, double x, double y, double& qx, double& qy) {
  if (L.circle) {
    const double dx = x - L.cx, dy = y - L.cy, d = std::hypot(dx, dy);
    if (d == 0.0) return false;
    qx = L.cx + L.R * dx / d, qy = L.cy + L.R * dy / d;
    return true;
  }
  const double s = (x - L.px) * L.dx + (y - L.py) * L.dy;
  qx = L.px + s * L.dx, qy = L.py + s * L.dy;
  return true;
}

// The crossing of two loci nearest p (false if they do not cross).
bool cross_nearest(const Locus& A, const Locus& B, double x, double y, double& qx, double& qy) {
  double pts[4];
  int np = 0;
  if (A.circle && B.circle) {
    const double ex = B.cx - A.cx, ey = B.cy - A.cy, d = std::hypot(ex, ey);
    if (d == 0.0 || d > A.R + B.R || d < std::fabs(A.R - B.R)) return false;
    const double along = (d * d + A.R * A.R - B.R * B.R) / (2.0 * d);
    const double h = std::sqrt(std::max(A.R * A.R - along * along, 0.0));
    const double ux = ex / d, uy = ey / d;
    const double mx = A.cx + along * ux, my = A.cy + along * uy;
    pts[0] = mx - h * uy, pts[1] = my + h * ux, pts[2] = mx + h * uy, pts[3] = my - h * ux;
    np = 2;
  } else if (A.circle != B.circle) {
    const Locus& C = A.circle ? A : B;
    const Locus& L = A.circle ? B : A;
    const double s0 = (C.cx - L.px) * L.dx + (C.cy - L.py) * L.dy;
    const double fx = L.px + s0 * L.dx - C.cx, fy = L.py + s0 * L.dy - C.cy;
    const double d2 = fx * fx + fy * fy;
    if (d2 > C.R * C.R) return false;
    const double h = std::sqrt(C.R * C.R - d2);
    for (int s = -1; s <= 1; s += 2)
      pts[2 * np] = C.cx + fx + s * h * L.dx, pts[2 * np + 1] = C.cy + fy + s * h * L.dy, ++np;
  } else {
    const double det = A.dx * B.dy - A.dy * B.dx;
    if (det == 0.0) return false;
    const double t = ((B.px - A.px) * B.dy - (B.py - A.py) * B.dx) / det;
    pts[0] = A.px + t * A.dx, pts[1] = A.py + t * A.dy;
    np = 1;
  }
  double best = std::numeric_limits<double>::infinity();
  for (int q = 0; q < np; ++q) {
    const double d = std::hypot(pts[2 * q] - x, pts[2 * q + 1] - y);
    if (d < best) best = d, qx = pts[2 * q], qy = pts[2 * q + 1];
  }
  return true;
}

}  // namespace

PlaceReport place_on_supports(double* centres, const double* radii, size_t n, double width,
                              bool walls, const int64_t* ci, const int64_t* cj, const double* N,
                              size_t m, double max_move) {
  check_pairs(ci, cj, m, n);
  PlaceReport rep;
  if (n == 0) return rep;
  double r_max = 0.0;
  for (size_t i = 0; i < n; ++i) r_max = std::max(r_max, radii[i]);
  // Each disk's partners with a force, both ways round.
  std::vector<int64_t> start(n + 1, 0);
  for (size_t q = 0; q < m; ++q) {
    ++start[ci[q] + 1];
    if (cj[q] >= 0) ++start[cj[q] + 1];
  }
  for (size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  std::vector<Partner> adj(start[n]);
  {
    std::vector<int64_t> fill(start.begin(), start.end() - 1);
    for (size_t q = 0; q < m; ++q) {
      adj[fill[ci[q]]++] = {cj[q], N[q]};
      if (cj[q] >= 0) adj[fill[cj[q]]++] = {ci[q], N[q]};
    }
  }
  // Lowest first (ties by index), as a deposit grows.
  std::vector<int64_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = static_cast<int64_t>(i);
  std::stable_sort(order.begin(), order.end(), [&](int64_t u, int64_t v) {
    return centres[2 * u + 1] < centres[2 * v + 1];
  });
  std::vector<char> placed(n, 0);
  std::vector<double> shift(2 * n, 0.0);  // how far each placed disk moved
  PlacedGrid grid(centres, n, r_max);
  // Allow this much overlap with what is placed (far inside the contact tolerance).
  constexpr double kSlack = 1e-12;
  std::vector<int64_t> nearby;
  std::vector<Partner> cand;
  for (int64_t i : order) {
    // Where it was, carried along with the placed disks it leans on (force-weighted): a disk
    // keeps its place relative to its supports, so small corrections below do not pile up.
    double px = centres[2 * i], py = centres[2 * i + 1];
    const double ri = radii[i];
    {
      double sx = 0.0, sy = 0.0, sw = 0.0;
      for (int64_t s = start[i]; s < start[i + 1]; ++s) {
        const Partner& p = adj[s];
        if (p.force <= 0.0) continue;
        if (p.k >= 0 && !placed[p.k]) continue;
        if (p.k >= 0) sx += p.force * shift[2 * p.k], sy += p.force * shift[2 * p.k + 1];
        sw += p.force;
      }
      if (sw > 0.0) px += sx / sw, py += sy / sw;
    }
    const double ox = centres[2 * i], oy = centres[2 * i + 1];
    const double reach_move = max_move * ri;
    nearby.clear();
    grid.near(px, py, reach_move + ri + r_max, [&](int64_t k) { nearby.push_back(k); });
    auto free_at = [&](double x, double y) {
      if (y < ri * (1.0 - kSlack)) return false;
      if (walls && (x < ri * (1.0 - kSlack) || x > width - ri * (1.0 - kSlack))) return false;
      for (int64_t k : nearby) {
        const double reach = ri + radii[k];
        if (std::hypot(x - centres[2 * k], y - centres[2 * k + 1]) < reach * (1.0 - kSlack))
          return false;
      }
      return true;
    };
    // The partners it may rest on: placed disks and boundaries with a force, largest first.
    cand.clear();
    for (int64_t s = start[i]; s < start[i + 1]; ++s) {
      const Partner& p = adj[s];
      if (p.force <= 0.0) continue;
      if (p.k >= 0 ? placed[p.k] != 0 : (walls || p.k == kFloor)) cand.push_back(p);
    }
    std::sort(cand.begin(), cand.end(), [](const Partner& u, const Partner& v) {
      return u.force > v.force || (u.force == v.force && u.k < v.k);
    });
    if (cand.size() > 4) cand.resize(4);
    double bx = px, by = py;
    bool found = false;
    int touching = 0;
    // Two partners (largest force sum first), then one, then where it is.
    double best_sum = -1.0;
    for (size_t u = 0; u < cand.size(); ++u)
      for (size_t v = u + 1; v < cand.size(); ++v) {
        const double sum = cand[u].force + cand[v].force;
        if (sum <= best_sum) continue;
        double qx, qy;
        const Locus A = locus_of(centres, radii, width, i, cand[u].k);
        const Locus B = locus_of(centres, radii, width, i, cand[v].k);
        if (!cross_nearest(A, B, px, py, qx, qy)) continue;
        if (std::hypot(qx - px, qy - py) > reach_move || !free_at(qx, qy)) continue;
        best_sum = sum, bx = qx, by = qy, found = true, touching = 2;
      }
    for (size_t u = 0; !found && u < cand.size(); ++u) {
      double qx, qy;
      if (!project_on(locus_of(centres, radii, width, i, cand[u].k), px, py, qx, qy)) continue;
      if (std::hypot(qx - px, qy - py) > reach_move || !free_at(qx, qy)) continue;
      bx = qx, by = qy, found = true, touching = 1;
    }
    if (!found && free_at(px, py)) found = true;
    if (!found) {
      // Nearest free point: on one placed neighbour's circle or a boundary, or where two cross.
      std::vector<int64_t> ks(nearby.begin(), nearby.end());
      ks.push_back(kFloor);
      if (walls) ks.push_back(kLeftWall), ks.push_back(kRightWall);
      double best = std::numeric_limits<double>::infinity();
      for (size_t u = 0; u < ks.size(); ++u) {
        const Locus A = locus_of(centres, radii, width, i, ks[u]);
        double qx, qy;
        if (project_on(A, px, py, qx, qy) && free_at(qx, qy)) {
          const double d = std::hypot(qx - px, qy - py);
          if (d < best) best = d, bx = qx, by = qy, touching = 1;
        }
        for (size_t v = u + 1; v < ks.size(); ++v) {
          if (!cross_nearest(A, locus_of(centres, radii, width, i, ks[v]), px, py, qx, qy))
            continue;
          const double d = std::hypot(qx - px, qy - py);
          if (d < best && free_at(qx, qy)) best = d, bx = qx, by = qy, touching = 2;
        }
      }
      found = best < std::numeric_limits<double>::infinity();
      ++rep.fallback;
    }
    if (!found) {
      ++rep.failed;  // left where it is (the caller sees the overlap)
      bx = px, by = py;
    }
    rep.max_move = std::max(rep.max_move, std::hypot(bx - ox, by - oy) / ri);
    shift[2 * i] = bx - ox, shift[2 * i + 1] = by - oy;
    rep.touching += touching;
    centres[2 * i] = bx, centres[2 * i + 1] = by;
    placed[i] = 1;
    grid.insert(i, bx, by);
  }
  return rep;
}

CloseReport close_gaps(double* centres, const double* radii, size_t n, double width,
                       const int64_t* ci, const int64_t* cj, size_t m, int max_iter,
                       double damping, double* push) {
  check_pairs(ci, cj, m, n);
  CloseReport rep;
  if (push != nullptr) std::fill(push, push + m, 0.0);
  if (m == 0) return rep;
  const int mm = static_cast<int>(m);
  std::vector<double> g(m), ux(m), uy(m), scale(m);
  // Rows of J (d gap / d centres): -u on disk i, +u on disk j (u the unit normal i -> j).
  auto measure = [&]() {
    double worst = 0.0;
    for (size_t q = 0; q < m; ++q) {
      const int64_t i = ci[q], j = cj[q];
      const double xi = centres[2 * i], yi = centres[2 * i + 1];
      if (j >= 0) {
        const double dx = centres[2 * j] - xi, dy = centres[2 * j + 1] - yi, d = std::hypot(dx, dy);
        ux[q] = d > 0.0 ? dx / d : 0.0, uy[q] = d > 0.0 ? dy / d : 1.0;
        g[q] = d - radii[i] - radii[j];
        scale[q] = radii[i] + radii[j];
      } else {
        scale[q] = radii[i];
        if (j == kFloor) ux[q] = 0.0, uy[q] = -1.0, g[q] = yi - radii[i];
        else if (j == kLeftWall) ux[q] = -1.0, uy[q] = 0.0, g[q] = xi - radii[i];
        else ux[q] = 1.0, uy[q] = 0.0, g[q] = width - xi - radii[i];
      }
      worst = std::max(worst, std::fabs(g[q]) / scale[q]);
    }
    return worst;
  };
  // Contacts of each disk, for the pattern of J J^T (two contacts couple when they share a disk).
  std::vector<std::vector<int>> of_disk(n);
  for (size_t q = 0; q < m; ++q) {
    of_disk[ci[q]].push_back(static_cast<int>(q));
    if (cj[q] >= 0) of_disk[cj[q]].push_back(static_cast<int>(q));
  }
  Solver solver;
  bool analysed = false;
  rep.worst_gap = measure();
  for (int it = 0; it < max_iter && rep.worst_gap > kCloseTol; ++it) {
    // Minimum-norm Gauss-Newton step: dx = J^T y, (J J^T + eps D) y = -g.
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(8 * m);
    auto dot = [&](int p, int q, int64_t disk) {  // J_p . J_q on the shared disk's two columns
      const double sp = (ci[p] == disk) ? -1.0 : 1.0, sq = (ci[q] == disk) ? -1.0 : 1.0;
      return sp * sq * (ux[p] * ux[q] + uy[p] * uy[q]);
    };
    for (size_t k = 0; k < n; ++k) {
      const auto& list = of_disk[k];
      for (size_t u = 0; u < list.size(); ++u)
        for (size_t v = 0; v <= u; ++v) {
          const int p = std::max(list[u], list[v]), q = std::min(list[u], list[v]);
          trip.emplace_back(p, q, dot(p, q, static_cast<int64_t>(k)));
        }
    }
    for (int q = 0; q < mm; ++q) trip.emplace_back(q, q, damping);
    SpMat H(mm, mm);
    H.setFromTriplets(trip.begin(), trip.end());
    if (!analysed) solver.analyzePattern(H), analysed = true;
    solver.factorize(H);
    if (solver.info() != Eigen::Success) throw std::runtime_error("close_gaps: factorisation failed");
    Eigen::VectorXd rhs(mm);
    for (int q = 0; q < mm; ++q) rhs[q] = -g[q];
    const Eigen::VectorXd y = solver.solve(rhs);
    if (push != nullptr)
      for (size_t q = 0; q < m; ++q) push[q] += y[q];
    for (size_t q = 0; q < m; ++q) {
      const int64_t i = ci[q], j = cj[q];
      centres[2 * i] -= y[q] * ux[q], centres[2 * i + 1] -= y[q] * uy[q];
      if (j >= 0) centres[2 * j] += y[q] * ux[q], centres[2 * j + 1] += y[q] * uy[q];
    }
    rep.worst_gap = measure();
    rep.iterations = it + 1;
  }
  return rep;
}

ProjectReport project_forces(const double* radii, const double* weight, size_t n,
                             const double* loads, bool rotation_free, double mu, double cohesion,
                             const int64_t* ci, const int64_t* cj, const double* nx,
                             const double* ny, size_t m, double* N, double* T, int max_iter,
                             double tol, bool far) {
  check_pairs(ci, cj, m, n);
  const int dof = rotation_free ? 3 : 2;
  const int dim = static_cast<int>(dof * n);
  // The cone-edge variables of each contact: a, b (N = a + b, T = mu (a - b)) and tau.
  std::vector<double> a(m), b(m), tau(m);
  for (size_t q = 0; q < m; ++q) {
    const double n0 = std::max(N[q], 0.0);
    double t0 = T[q];
    double ta = 0.0;
    if (std::fabs(t0) > mu * n0) {  // beyond friction: the rest is cohesive shear (clipped)
      ta = std::clamp(t0 - std::copysign(mu * n0, t0), -cohesion, cohesion);
      t0 = std::copysign(mu * n0, t0);
    }
    tau[q] = ta;
    if (mu > 0.0) {
      a[q] = std::clamp(0.5 * (n0 + t0 / mu), 0.0, n0);
      b[q] = n0 - a[q];
    } else {
      a[q] = n0;
      b[q] = 0.0;
    }
  }
  // Unit columns in (Fx, Fy, M/r) of disk i and of disk j for a force N = 1 and T = 1.
  auto residual = [&](Eigen::VectorXd& r) {
    r.setZero(dim);
    for (size_t k = 0; k < n; ++k) {
      r[dof * k] = loads[3 * k];
      r[dof * k + 1] = loads[3 * k + 1];
      if (dof == 3) r[dof * k + 2] = loads[3 * k + 2] / radii[k];
    }
    for (size_t q = 0; q < m; ++q) {
      const double nn = a[q] + b[q], tt = mu * (a[q] - b[q]) + tau[q];
      const double fx = -nn * nx[q] - tt * ny[q], fy = -nn * ny[q] + tt * nx[q];
      const int64_t i = ci[q], j = cj[q];
      r[dof * i] += fx, r[dof * i + 1] += fy;
      if (dof == 3) r[dof * i + 2] += tt;
      if (j >= 0) {
        r[dof * j] -= fx, r[dof * j + 1] -= fy;
        if (dof == 3) r[dof * j + 2] += tt;
      }
    }
    double worst = 0.0;
    for (int k = 0; k < dim; ++k) {
      r[k] /= weight[k / dof];  // rows in units of the disk's weight
      worst = std::max(worst, std::fabs(r[k]));
    }
    return worst;
  };
  ProjectReport rep;
  Eigen::VectorXd r;
  rep.worst = residual(r);
  double best = rep.worst;
  int since_best = 0;
  InPlaceSolver solver;
  bool analysed = false;
  Eigen::Index analysed_nnz = 0;
  const std::vector<int> rank = disk_rank(ci, cj, m, n);
  Eigen::VectorXd rhs(dim), lam(dim);
  std::vector<char> clipped;  // per contact, a and b: clipped at zero by the last step
  // Column of variable kind v (0: a, 1: b, 2: tau) of contact q at disk i (sign +) and j (-
  // for force, + for the moment row), scaled by the rows' weights.
  auto column = [&](size_t q, int v, double* ci_col, double* cj_col) {
    const double cn = v == 2 ? 0.0 : 1.0, ct = v == 0 ? mu : (v == 1 ? -mu : 1.0);
    const double fx = -cn * nx[q] - ct * ny[q], fy = -cn * ny[q] + ct * nx[q];
    const double wi = weight[ci[q]], wj = cj[q] >= 0 ? weight[cj[q]] : 1.0;
    ci_col[0] = fx / wi, ci_col[1] = fy / wi, ci_col[2] = ct / wi;
    cj_col[0] = -fx / wj, cj_col[1] = -fy / wj, cj_col[2] = ct / wj;
  };
  // The pattern of K is the same in every step (zeros kept): it is built once, and each step
  // adds its values straight into the slots found then (a step's assembly by triplets cost
  // about half as much as its factorisation at 10^5 disks).
  SpMat K;
  std::vector<Eigen::Triplet<double>> trip;
  std::vector<int64_t> slot;  // per emitted entry, in emission order: its index in K's values
  for (int it = 0; it < max_iter && rep.worst > tol; ++it) {
    const bool big = far && rep.worst > kFarUntil;
    const double scale_floor = big ? kFarScaleFloor : kNearScaleFloor;
    const double block_floor = big ? kFarBlockFloor : kNearBlockFloor;
    const bool first = slot.empty();
    size_t cursor = 0;
    if (first) trip.reserve(21 * m + static_cast<size_t>(dim));
    else std::fill(K.valuePtr(), K.valuePtr() + K.nonZeros(), 0.0);
    auto emit = [&](int row, int col, double value) {
      if (first) trip.emplace_back(row, col, value);
      else K.valuePtr()[slot[cursor++]] += value;
    };
    // Affine scaling: each variable changes in proportion to its distance from its bound (and
    // a little from zero, so that a contact the estimate left unloaded can take load).
    std::vector<double> d(3 * m);
    if (clipped.empty()) clipped.assign(2 * m, 0);
    double dmax = 0.0;
    for (size_t q = 0; q < m; ++q) {
      const double floor = scale_floor * weight[ci[q]];
      // A variable the last step pushed below zero (clipped there) stays put for one step:
      // scaled by the floor it would be pushed below again, slowing every step to a crawl.
      const double fa = clipped[2 * q] ? 0.0 : floor, fb = clipped[2 * q + 1] ? 0.0 : floor;
      d[3 * q] = (a[q] + fa) * (a[q] + fa);
      d[3 * q + 1] = mu > 0.0 ? (b[q] + fb) * (b[q] + fb) : 0.0;
      const double room = cohesion - std::fabs(tau[q]);
      d[3 * q + 2] = cohesion > 0.0 ? room * room : 0.0;
      const double wi = weight[ci[q]];
      dmax = std::max({dmax, d[3 * q] / (wi * wi), d[3 * q + 1] / (wi * wi), d[3 * q + 2] / (wi * wi)});
      double local[6][6] = {};
      for (int v = 0; v < 3; ++v) {
        if (d[3 * q + v] == 0.0) continue;
        double gi[3], gj[3], g[6];
        column(q, v, gi, gj);
        for (int u = 0; u < 3; ++u) g[u] = gi[u], g[3 + u] = gj[u];
        for (int u = 0; u < 6; ++u)
          for (int w = 0; w < 6; ++w) local[u][w] += d[3 * q + v] * g[u] * g[w];
      }
      // rows and columns in elimination order: disk k's DOFs at dof * rank[k] + u
      const int ri = dof * rank[ci[q]], rj = cj[q] >= 0 ? dof * rank[cj[q]] : 0;
      const int idx[6] = {ri, ri + 1, ri + 2, rj, rj + 1, rj + 2};
      for (int u = 0; u < 6; ++u) {
        if ((u % 3) >= dof || (u >= 3 && cj[q] < 0)) continue;
        for (int w = 0; w < 6; ++w) {
          if ((w % 3) >= dof || (w >= 3 && cj[q] < 0) || idx[w] < idx[u]) continue;
          emit(idx[u], idx[w], local[u][w]);  // zeros too: one pattern throughout
        }
      }
    }
    const double delta = 1e-13 * std::max(dmax, 1e-300);
    for (int k = 0; k < dim; ++k) emit(k, k, delta);
    if (first) {
      K.resize(dim, dim);
      K.setFromTriplets(trip.begin(), trip.end());
      slot.resize(trip.size());
      for (size_t e = 0; e < trip.size(); ++e) {
        const int c = trip[e].col();
        const int* lo = K.innerIndexPtr() + K.outerIndexPtr()[c];
        const int* hi = K.innerIndexPtr() + K.outerIndexPtr()[c + 1];
        slot[e] = std::lower_bound(lo, hi, trip[e].row()) - K.innerIndexPtr();
      }
      std::vector<Eigen::Triplet<double>>().swap(trip);
    }
    // factorize() may only follow an analysis of the same pattern (else undefined behaviour).
    if (!analysed || K.nonZeros() != analysed_nnz) {
      solver.analyzePattern(K);
      analysed = true;
      analysed_nnz = K.nonZeros();
    }
    solver.factorize(K);
    if (solver.info() != Eigen::Success) break;
    for (size_t k = 0; k < n; ++k)
      for (int u = 0; u < dof; ++u) rhs[dof * rank[k] + u] = -r[dof * k + u];
    const Eigen::VectorXd sol = solver.solve(rhs);
    for (size_t k = 0; k < n; ++k)
      for (int u = 0; u < dof; ++u) lam[dof * k + u] = sol[dof * rank[k] + u];
    // The full step, shortened so that no loaded variable crosses its bound (those already at
    // a bound are clipped instead: they cannot stop the others).
    std::vector<double> step(3 * m, 0.0);
    double alpha = 1.0;
    for (size_t q = 0; q < m; ++q) {
      double gi[3], gj[3];
      const double x[3] = {a[q], b[q], tau[q]};
      for (int v = 0; v < 3; ++v) {
        if (d[3 * q + v] == 0.0) continue;
        column(q, v, gi, gj);
        double s = 0.0;
        for (int u = 0; u < dof; ++u) {
          s += gi[u] * lam[dof * ci[q] + u];
          if (cj[q] >= 0) s += gj[u] * lam[dof * cj[q] + u];
        }
        step[3 * q + v] = d[3 * q + v] * s;
        const double dx = step[3 * q + v];
        // Only a variable well above its bound (block_floor) shortens the step; a smaller one
        // is clipped instead, so that a lightly loaded contact cannot stop the whole correction.
        const double floor = block_floor * weight[ci[q]];
        if (v < 2 && x[v] > floor && dx < 0.0) alpha = std::min(alpha, 0.95 * x[v] / -dx);
        if (v == 2 && dx != 0.0) {
          const double room = cohesion - std::copysign(x[v], dx);
          if (room > floor) alpha = std::min(alpha, 0.95 * room / std::fabs(dx));
        }
      }
    }
    if (alpha >= 0.95) alpha = 1.0;  // the last step lands exactly (clipping what is left)
    std::vector<double> a0 = a, b0 = b, tau0 = tau;
    for (size_t q = 0; q < m; ++q) {
      clipped[2 * q] = a[q] + alpha * step[3 * q] < 0.0;
      clipped[2 * q + 1] = b[q] + alpha * step[3 * q + 1] < 0.0;
      a[q] = std::max(a[q] + alpha * step[3 * q], 0.0);
      b[q] = std::max(b[q] + alpha * step[3 * q + 1], 0.0);
      tau[q] = std::clamp(tau[q] + alpha * step[3 * q + 2], -cohesion, cohesion);
    }
    const double before = rep.worst;
    rep.worst = residual(r);
    rep.iterations = it + 1;
    if (!(rep.worst < 10.0 * before)) {  // diverging (or NaN): keep the better point, stop
      a.swap(a0), b.swap(b0), tau.swap(tau0);
      rep.worst = residual(r);
      break;
    }
    if (rep.worst < 0.99 * best) {
      best = rep.worst;
      since_best = 0;
    } else if (++since_best >= kStallSteps) {
      break;
    }
  }
  for (size_t q = 0; q < m; ++q) {
    N[q] = a[q] + b[q];
    T[q] = mu * (a[q] - b[q]) + tau[q];
  }
  return rep;
}

}  // namespace granpack
