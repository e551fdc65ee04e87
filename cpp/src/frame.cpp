#include "granpack/frame.hpp"
#include "granpack/ordering.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#ifdef GRANPACK_HAVE_METIS
#include <iostream>  // Eigen/MetisSupport uses std::cerr without including it
#include <Eigen/MetisSupport>
#include <metis.h>
#endif

namespace granpack {

bool metis_available() {
#ifdef GRANPACK_HAVE_METIS
  return true;
#else
  return false;
#endif
}

namespace {

using SpMat = Eigen::SparseMatrix<double>;
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

const char* const kMechanism =
    "LDLT factorisation met a zero pivot: the frame is singular, likely a mechanism (a group of "
    "disks that can move without deforming any member; usual for a truss, since a packing's "
    "contact network is rarely triangulated: try model='frame')";

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

std::string list_ids(const std::vector<int64_t>& ids) {
  std::string s;
  for (size_t k = 0; k < ids.size() && k < 20; ++k) s += (k ? ", " : "") + std::to_string(ids[k]);
  if (ids.size() > 20) s += ", ... (" + std::to_string(ids.size()) + " in all)";
  return s;
}

// Global stiffness blocks of one member: k11 (i,i), k12 (i,j), k22 (j,j), each dpn x dpn.
struct MemberBlocks {
  double k11[9], k12[9], k22[9];
};

MemberBlocks member_blocks(const FrameModel& m, size_t e) {
  const double c = m.nx[e], s = m.ny[e], l = m.length[e], K = m.K[e];
  const double Lt = m.axial_only[e] ? 0.0 : m.L_t[e];
  // Local stiffness (u, v, theta at i; u, v, theta at j), EA/l = K and 12 EI/l^3 = L_t.
  const double kl[6][6] = {
      {K, 0, 0, -K, 0, 0},
      {0, Lt, Lt * l / 2, 0, -Lt, Lt * l / 2},
      {0, Lt * l / 2, Lt * l * l / 3, 0, -Lt * l / 2, Lt * l * l / 6},
      {-K, 0, 0, K, 0, 0},
      {0, -Lt, -Lt * l / 2, 0, Lt, -Lt * l / 2},
      {0, Lt * l / 2, Lt * l * l / 6, 0, -Lt * l / 2, Lt * l * l / 3}};
  const double R[3][3] = {{c, s, 0}, {-s, c, 0}, {0, 0, 1}};
  const int d = m.truss ? 2 : 3;
  MemberBlocks b{};
  auto block = [&](int bi, int bj, double* out) {  // R^T kl_block R
    for (int p = 0; p < d; ++p)
      for (int q = 0; q < d; ++q) {
        double v = 0.0;
        for (int a = 0; a < 3; ++a)
          for (int g = 0; g < 3; ++g) v += R[a][p] * kl[3 * bi + a][3 * bj + g] * R[g][q];
        out[p * d + q] = v;
      }
  };
  block(0, 0, b.k11);
  block(0, 1, b.k12);
  block(1, 1, b.k22);
  return b;
}

struct Dsu {
  std::vector<int64_t> parent;
  explicit Dsu(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int64_t find(int64_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  void unite(int64_t a, int64_t b) { parent[find(a)] = find(b); }
};

// Node adjacency (node-node members only), CSR.
void adjacency(const FrameModel& m, std::vector<int64_t>& start, std::vector<int64_t>& nbr) {
  start.assign(m.n_nodes + 1, 0);
  for (size_t e = 0; e < m.members(); ++e)
    if (m.j[e] >= 0) ++start[m.i[e] + 1], ++start[m.j[e] + 1];
  for (size_t k = 0; k < m.n_nodes; ++k) start[k + 1] += start[k];
  nbr.assign(start.back(), 0);
  std::vector<int64_t> fill(start.begin(), start.end() - 1);
  for (size_t e = 0; e < m.members(); ++e)
    if (m.j[e] >= 0) nbr[fill[m.i[e]]++] = m.j[e], nbr[fill[m.j[e]]++] = m.i[e];
}

// Appends `nodes` in the order AMD gives their induced subgraph (side[] is scratch, left 0).
void amd_subset(const std::vector<int64_t>& start, const std::vector<int64_t>& nbr,
                const std::vector<int64_t>& nodes, std::vector<int>& side, std::vector<int64_t>& out) {
  const int64_t n = static_cast<int64_t>(nodes.size());
  if (n <= 2) {
    out.insert(out.end(), nodes.begin(), nodes.end());
    return;
  }
  // side[] holds the local index + 1 of the subset's nodes meanwhile
  for (int64_t k = 0; k < n; ++k) side[nodes[k]] = static_cast<int>(k + 1);
  std::vector<std::pair<int64_t, int64_t>> edges;
  for (int64_t k = 0; k < n; ++k)
    for (int64_t q = start[nodes[k]]; q < start[nodes[k] + 1]; ++q)
      if (side[nbr[q]] > k + 1) edges.emplace_back(k, side[nbr[q]] - 1);
  for (int64_t k = 0; k < n; ++k) side[nodes[k]] = 0;
  for (int64_t k : amd_order(static_cast<size_t>(n), edges)) out.push_back(nodes[k]);
}

// Geometric nested dissection: split at the median of the longer extent, order the two halves
// recursively and the separator (nodes of one half with a neighbour in the other) last.
void dissect(const FrameModel& m, const std::vector<int64_t>& start, const std::vector<int64_t>& nbr,
             std::vector<int64_t>& nodes, std::vector<int>& side, std::vector<int64_t>& out) {
  constexpr size_t kLeaf = 64;  // below this, AMD on the induced subgraph (measured best)
  if (nodes.size() <= kLeaf) {
    amd_subset(start, nbr, nodes, side, out);
    return;
  }
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (int64_t v : nodes) {
    x0 = std::min(x0, m.x[v]), x1 = std::max(x1, m.x[v]);
    y0 = std::min(y0, m.y[v]), y1 = std::max(y1, m.y[v]);
  }
  const std::vector<double>& coord = (x1 - x0 >= y1 - y0) ? m.x : m.y;
  const size_t half = nodes.size() / 2;
  std::nth_element(nodes.begin(), nodes.begin() + half, nodes.end(),
                   [&](int64_t a, int64_t b) { return coord[a] < coord[b] || (coord[a] == coord[b] && a < b); });
  for (size_t k = 0; k < nodes.size(); ++k) side[nodes[k]] = k < half ? 1 : 2;
  // The separator: the nodes of one half that touch the other half (the smaller such set).
  std::vector<int64_t> left, right, sep, cut_l, cut_r;
  std::vector<int64_t> in_l, in_r;
  for (size_t k = 0; k < nodes.size(); ++k) {
    const int64_t v = nodes[k];
    bool cut = false;
    for (int64_t q = start[v]; q < start[v + 1] && !cut; ++q) cut = side[nbr[q]] == 3 - side[v];
    if (side[v] == 1) (cut ? cut_l : in_l).push_back(v);
    else (cut ? cut_r : in_r).push_back(v);
  }
  const bool sep_left = cut_l.size() <= cut_r.size();
  if (sep_left) {
    left = std::move(in_l), sep = std::move(cut_l), right = std::move(in_r);
    right.insert(right.end(), cut_r.begin(), cut_r.end());
  } else {
    left = std::move(in_l), sep = std::move(cut_r), right = std::move(in_r);
    left.insert(left.end(), cut_l.begin(), cut_l.end());
  }
  for (int64_t v : nodes) side[v] = 0;
  std::vector<int64_t>().swap(nodes);
  if (left.empty() || right.empty()) {  // degenerate split: no progress possible
    out.insert(out.end(), left.begin(), left.end());
    out.insert(out.end(), right.begin(), right.end());
    out.insert(out.end(), sep.begin(), sep.end());
    return;
  }
  dissect(m, start, nbr, left, side, out);
  dissect(m, start, nbr, right, side, out);
  out.insert(out.end(), sep.begin(), sep.end());
}

// b - K x accumulated in long double (a 64-bit mantissa on x86), so that refinement sees the
// true residual of x rather than the rounding of the product.
Eigen::VectorXd residual(const SpMat& K, const Eigen::VectorXd& x, const Eigen::VectorXd& b) {
  std::vector<long double> acc(b.data(), b.data() + b.size());
  for (Eigen::Index c = 0; c < K.outerSize(); ++c) {
    const long double xc = x[c];
    for (SpMat::InnerIterator it(K, c); it; ++it) acc[it.row()] -= static_cast<long double>(it.value()) * xc;
  }
  Eigen::VectorXd r(b.size());
  for (Eigen::Index k = 0; k < b.size(); ++k) r[k] = static_cast<double>(acc[k]);
  return r;
}

}  // namespace

ContactStiffness hertz_mindlin(double G, double nu, double P, double r_eff) {
  auto positive = [](const char* name, double v) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw std::invalid_argument(std::string(name) + " must be positive and finite, got " + fmt(v));
  };
  positive("G", G), positive("P", P), positive("r_eff", r_eff);
  if (!(nu > -1.0 && nu <= 0.5)) throw std::invalid_argument("nu must be in (-1, 0.5], got " + fmt(nu));
  // constants applied last, so that only a real overflow of a product fails (as in frame.py)
  const double pr = P * r_eff, x = 0.75 * (1.0 - nu) * pr / G;
  const double a = std::cbrt(x), Ga = G * a, K = 2.0 / (1.0 - nu) * Ga, L_t = 4.0 / (2.0 - nu) * Ga;
  auto normal = [](double v) { return std::isfinite(v) && std::fabs(v) >= 2.2250738585072014e-308; };
  if (!normal(pr)) throw std::domain_error("P * r_eff = " + fmt(pr) + " is outside double precision");
  if (!normal(x)) throw std::domain_error("3 (1 - nu) P r_eff / (4 G) = " + fmt(x) + " is outside double precision");
  if (!normal(Ga)) throw std::domain_error("G * a = " + fmt(Ga) + " is outside double precision");
  if (!normal(K) || !normal(L_t)) throw std::domain_error("K = " + fmt(K) + " or L_t = " + fmt(L_t) + " is outside double precision");
  return {a, K, L_t};
}

void check_model(const FrameModel& m, bool with_stiffness) {
  const size_t e = m.members();
  auto bad = [](const std::string& what) { throw std::invalid_argument("frame model: " + what); };
  if (m.n_nodes == 0) bad("no nodes");
  if (m.x.size() != m.n_nodes || m.y.size() != m.n_nodes) bad("x and y must hold one value per node");
  if (m.j.size() != e || m.nx.size() != e || m.ny.size() != e ||
      (with_stiffness && (m.length.size() != e || m.K.size() != e || m.L_t.size() != e || m.axial_only.size() != e)))
    bad("member arrays have inconsistent lengths");
  if (m.refine < 0 || m.refine > kMaxRefine)
    bad("refine must be in [0, " + std::to_string(kMaxRefine) + "], got " + std::to_string(m.refine));
  for (size_t k = 0; k < m.n_nodes; ++k)
    if (!std::isfinite(m.x[k]) || !std::isfinite(m.y[k]))
      bad("node " + std::to_string(k) + " has a non-finite position (" + fmt(m.x[k]) + ", " + fmt(m.y[k]) + ")");
  const auto n = static_cast<int64_t>(m.n_nodes);
  for (size_t k = 0; k < e; ++k) {
    const std::string id = "member " + std::to_string(k);
    if (m.i[k] < 0 || m.i[k] >= n || m.j[k] >= n || m.j[k] == m.i[k])
      bad(id + " joins nodes " + std::to_string(m.i[k]) + " and " + std::to_string(m.j[k]) +
          " (nodes are 0.." + std::to_string(n - 1) + ", a support is j < 0)");
    const double h = std::sqrt(m.nx[k] * m.nx[k] + m.ny[k] * m.ny[k]);
    if (!(std::fabs(h - 1.0) <= 1e-6)) bad(id + " has a direction of length " + fmt(h) + ", not a unit vector");
    if (!with_stiffness) continue;
    const double l = m.length[k], K = m.K[k], Lt = m.L_t[k];
    if (!(l > 0.0) || !std::isfinite(l)) bad(id + " has length " + fmt(l));
    if (!(K > 0.0) || !std::isfinite(K)) bad(id + " has axial stiffness " + fmt(K));
    if (!(Lt >= 0.0) || !std::isfinite(Lt)) bad(id + " has transverse stiffness " + fmt(Lt));
    if (!std::isfinite(Lt * l * l) || !std::isfinite(Lt * l))
      bad(id + ": L_t * length^2 = " + fmt(Lt * l * l) + " overflows double precision");
  }
}

namespace {
std::vector<int64_t> unsupported(const FrameModel& m) {
  const int64_t ground = static_cast<int64_t>(m.n_nodes);
  Dsu dsu(m.n_nodes + 1);
  for (size_t e = 0; e < m.members(); ++e) dsu.unite(m.i[e], m.j[e] >= 0 ? m.j[e] : ground);
  std::vector<int64_t> bad;
  for (size_t k = 0; k < m.n_nodes; ++k)
    if (dsu.find(k) != dsu.find(ground)) bad.push_back(static_cast<int64_t>(k));
  return bad;
}
}  // namespace

std::vector<int64_t> unsupported_nodes(const FrameModel& m) {
  check_model(m, false);
  return unsupported(m);
}

std::vector<int64_t> prune_truss(FrameModel& m) {
  check_model(m, false);
  const size_t n = m.n_nodes;
  std::vector<std::vector<size_t>> at(n);
  for (size_t e = 0; e < m.members(); ++e) {
    at[m.i[e]].push_back(e);
    if (m.j[e] >= 0) at[m.j[e]].push_back(e);
  }
  std::vector<uint8_t> dead_member(m.members(), 0), removed(n, 0);
  auto carries = [&](size_t v) {  // two live members in different directions
    double dx = 0, dy = 0;
    bool have = false;
    for (size_t e : at[v]) {
      if (dead_member[e]) continue;
      const double ex = m.nx[e], ey = m.ny[e];
      if (!have) {
        dx = ex, dy = ey, have = true;
      } else if (std::fabs(dx * ey - dy * ex) > 1e-9) {
        return true;
      }
    }
    return false;
  };
  std::vector<size_t> queue(n);
  std::iota(queue.begin(), queue.end(), 0);
  std::vector<int64_t> gone;
  while (!queue.empty()) {
    const size_t v = queue.back();
    queue.pop_back();
    if (removed[v] || carries(v)) continue;
    removed[v] = 1;
    gone.push_back(static_cast<int64_t>(v));
    for (size_t e : at[v]) {
      if (dead_member[e]) continue;
      dead_member[e] = 1;
      const int64_t other = m.i[e] == static_cast<int64_t>(v) ? m.j[e] : m.i[e];
      if (other >= 0 && !removed[other]) queue.push_back(static_cast<size_t>(other));
    }
  }
  FrameModel kept = m;
  kept.i.clear(), kept.j.clear(), kept.nx.clear(), kept.ny.clear(), kept.length.clear();
  kept.K.clear(), kept.L_t.clear(), kept.axial_only.clear();
  for (size_t e = 0; e < m.members(); ++e) {
    if (dead_member[e]) continue;
    kept.i.push_back(m.i[e]), kept.j.push_back(m.j[e]), kept.nx.push_back(m.nx[e]);
    kept.ny.push_back(m.ny[e]), kept.length.push_back(m.length[e]), kept.K.push_back(m.K[e]);
    kept.L_t.push_back(m.L_t[e]), kept.axial_only.push_back(m.axial_only[e]);
  }
  m = std::move(kept);
  std::sort(gone.begin(), gone.end());
  return gone;
}

namespace {

// Exposes the column counts that SimplicialLDLT's symbolic analysis computes.
struct FillProbe : Eigen::SimplicialLDLT<SpMat, Eigen::Lower, Eigen::NaturalOrdering<int>> {
  int64_t fill() const { return m_nonZerosPerCol.cast<int64_t>().sum(); }
  double flops() const { return m_nonZerosPerCol.cast<double>().squaredNorm(); }  // ~ factor work
};

// Symbolic factor of the node graph in the given order: nnz and sum of squared column counts.
struct NodeSymbolic {
  int64_t fill;
  double flops;
};
NodeSymbolic node_symbolic(const FrameModel& m, const std::vector<int64_t>& order) {
  const size_t n = m.n_nodes;
  std::vector<int64_t> pos(n);
  for (size_t k = 0; k < n; ++k) pos[order[k]] = static_cast<int64_t>(k);
  std::vector<Eigen::Triplet<double>> t;
  for (size_t k = 0; k < n; ++k) t.emplace_back(k, k, 1.0);
  for (size_t e = 0; e < m.members(); ++e)
    if (m.j[e] >= 0) t.emplace_back(pos[m.i[e]], pos[m.j[e]], 1.0), t.emplace_back(pos[m.j[e]], pos[m.i[e]], 1.0);
  SpMat A(n, n);
  A.setFromTriplets(t.begin(), t.end());
  FillProbe probe;
  probe.analyzePattern(A);
  return {probe.fill(), probe.flops()};
}

// nnz of the node-level factor of the node graph in the given order (symbolic only).
[[maybe_unused]] int64_t node_fill(const FrameModel& m, const std::vector<int64_t>& order) {
  return node_symbolic(m, order).fill;
}

const char* const kNoMetis =
    "ordering 'metis' needs METIS, and this build of granpack was made without it (the "
    "cmeel-metis wheel was not found at build time)";

#ifdef GRANPACK_HAVE_METIS
// METIS nested dissection (METIS_NodeND) of the disk graph: one vertex per disk, so a disk's
// DOFs stay together and METIS sees a graph nine times smaller than the DOF graph.
std::vector<int64_t> metis_nodes(const FrameModel& m) {
  const size_t n = m.n_nodes;
  std::vector<int64_t> start, nbr;
  adjacency(m, start, nbr);
  if (start.back() > std::numeric_limits<idx_t>::max() || n > static_cast<size_t>(std::numeric_limits<idx_t>::max()))
    throw std::invalid_argument("frame too large for METIS's 32-bit indices");
  std::vector<idx_t> xadj(start.begin(), start.end()), adjncy(nbr.begin(), nbr.end());
  std::vector<idx_t> perm(n), iperm(n);
  idx_t nv = static_cast<idx_t>(n), options[METIS_NOPTIONS];
  METIS_SetDefaultOptions(options);
  options[METIS_OPTION_NUMBERING] = 0;
  if (n > 0 && METIS_NodeND(&nv, xadj.data(), adjncy.data(), nullptr, options, perm.data(), iperm.data()) != METIS_OK)
    throw std::runtime_error("METIS_NodeND failed on the disk graph");
  return std::vector<int64_t>(perm.begin(), perm.end());  // perm[new] = old
}
#endif

}  // namespace

namespace {
std::vector<int64_t> order_of(const FrameModel& m, Ordering how) {
  const size_t n = m.n_nodes;
  std::vector<int64_t> order;
  if (how == Ordering::Auto) {
#ifdef GRANPACK_HAVE_METIS
    // Measured (bench/results/frame-orderings.md): disk-amd is best on tree-like (frictional)
    // networks, where METIS fills more and costs more; on dense ones (node factor > 10 entries
    // per disk) METIS cuts the factor's flops by a fifth, worth its ordering time from 10^4 on.
    std::vector<int64_t> a = order_of(m, Ordering::DiskAmd);
    const NodeSymbolic sa = node_symbolic(m, a);
    if (sa.fill <= 10 * static_cast<int64_t>(n)) return a;
    std::vector<int64_t> b = metis_nodes(m);
    return node_symbolic(m, b).flops < sa.flops ? b : a;
#else
    // without METIS: the less fill of disk-amd and nd, predicted on the node graph
    std::vector<int64_t> a = order_of(m, Ordering::DiskAmd), b = order_of(m, Ordering::NestedDissection);
    return node_fill(m, a) <= node_fill(m, b) ? a : b;
#endif
  }
  if (how == Ordering::Metis || how == Ordering::MetisDof) {
#ifdef GRANPACK_HAVE_METIS
    if (how == Ordering::Metis) return metis_nodes(m);
#else
    throw std::invalid_argument(kNoMetis);
#endif
  }
  if (how == Ordering::NestedDissection) {
    std::vector<int64_t> start, nbr, nodes(n);
    adjacency(m, start, nbr);
    std::iota(nodes.begin(), nodes.end(), 0);
    std::vector<int> side(n, 0);
    order.reserve(n);
    dissect(m, start, nbr, nodes, side, order);
    return order;
  }
  if (how == Ordering::DiskAmd) {
    std::vector<std::pair<int64_t, int64_t>> edges;
    edges.reserve(m.members());
    for (size_t e = 0; e < m.members(); ++e)
      if (m.j[e] >= 0) edges.emplace_back(m.i[e], m.j[e]);
    order = amd_order(n, edges);
    return order;
  }
  order.resize(n);
  std::iota(order.begin(), order.end(), 0);
  return order;
}
}  // namespace

std::vector<int64_t> order_nodes(const FrameModel& m, Ordering how) {
  check_model(m, false);
  return order_of(m, how);
}

#ifdef GRANPACK_HAVE_METIS
namespace {
// Eigen's MetisOrdering on the DOF graph, timed (SimplicialLDLT calls it inside analyzePattern).
thread_local double tl_metis_seconds = 0.0;
struct TimedMetis {
  using PermutationType = Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int>;
  template <class M>
  void operator()(const M& a, PermutationType& p) {
    const auto t0 = Clock::now();
    Eigen::MetisOrdering<int>()(a, p);
    tl_metis_seconds = since(t0);
  }
};
}  // namespace
#endif

struct Frame::Impl {
  std::vector<int64_t> pos;   // node -> position in the solver's order
  SpMat Kp;                   // stiffness in solver order (full symmetric)
  Eigen::VectorXd scale;      // D^-1/2, or ones
  Eigen::SimplicialLDLT<SpMat, Eigen::Lower, Eigen::NaturalOrdering<int>> natural;
  Eigen::SimplicialLDLT<SpMat, Eigen::Lower, Eigen::AMDOrdering<int>> amd;
  bool use_amd = false;
#ifdef GRANPACK_HAVE_METIS
  Eigen::SimplicialLDLT<SpMat, Eigen::Lower, TimedMetis> metis_dof;
#endif
  bool use_metis_dof = false;
  Eigen::VectorXd solve1(const Eigen::VectorXd& b) const {
#ifdef GRANPACK_HAVE_METIS
    if (use_metis_dof) return scale.cwiseProduct(Eigen::VectorXd(metis_dof.solve(scale.cwiseProduct(b))));
#endif
    Eigen::VectorXd y = use_amd ? Eigen::VectorXd(amd.solve(scale.cwiseProduct(b)))
                                : Eigen::VectorXd(natural.solve(scale.cwiseProduct(b)));
    return scale.cwiseProduct(y);
  }
  template <class F>
  auto with_factor(F&& f) const {  // f(L) on the factor in use
#ifdef GRANPACK_HAVE_METIS
    if (use_metis_dof) return f(metis_dof.matrixL().nestedExpression());
#endif
    return use_amd ? f(amd.matrixL().nestedExpression()) : f(natural.matrixL().nestedExpression());
  }
};

Frame::~Frame() = default;

Eigen::SparseMatrix<double> Frame::stiffness() const {
  const int d = dof_per_node();
  std::vector<Eigen::Index> natural(static_cast<size_t>(dofs()));  // solver dof -> natural dof
  for (size_t k = 0; k < model_.n_nodes; ++k)
    for (int p = 0; p < d; ++p) natural[impl_->pos[k] * d + p] = static_cast<Eigen::Index>(k) * d + p;
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(static_cast<size_t>(impl_->Kp.nonZeros()));
  for (Eigen::Index c = 0; c < impl_->Kp.outerSize(); ++c)
    for (SpMat::InnerIterator it(impl_->Kp, c); it; ++it)
      t.emplace_back(natural[it.row()], natural[it.col()], it.value());
  SpMat K(dofs(), dofs());
  K.setFromTriplets(t.begin(), t.end());
  return K;
}

Eigen::SparseMatrix<double, Eigen::RowMajor, int> Frame::upper_stiffness() const {
  bool natural = true;  // (factor = false assembles in natural order: no copy needed then)
  for (size_t k = 0; k < model_.n_nodes && natural; ++k) natural = impl_->pos[k] == static_cast<int64_t>(k);
  const SpMat renumbered = natural ? SpMat() : stiffness();
  const SpMat& K = natural ? impl_->Kp : renumbered;  // column-major, symmetric: column c's
  Eigen::SparseMatrix<double, Eigen::RowMajor, int> U(K.rows(), K.cols());  // entries below the
                                                                            // diagonal = row c's above
  std::vector<int> count(static_cast<size_t>(K.outerSize()), 0);
  for (Eigen::Index c = 0; c < K.outerSize(); ++c)
    for (SpMat::InnerIterator it(K, c); it; ++it) count[c] += it.row() >= c;
  U.reserve(count);
  for (Eigen::Index c = 0; c < K.outerSize(); ++c)
    for (SpMat::InnerIterator it(K, c); it; ++it)
      if (it.row() >= c) U.insert(c, it.row()) = it.value();
  U.makeCompressed();
  return U;
}

Eigen::Index Frame::dofs() const { return static_cast<Eigen::Index>(model_.n_nodes) * dof_per_node(); }

int64_t Frame::factor_nonzeros() const {
  if (!model_.factor) return 0;
  return impl_->with_factor([](const SpMat& L) { return static_cast<int64_t>(L.nonZeros()); });
}

double Frame::factor_flops() const {
  if (!model_.factor) return 0.0;
  return impl_->with_factor([](const SpMat& L) {
    double fl = 0.0;
    for (Eigen::Index k = 0; k < L.outerSize(); ++k) {
      const double c = static_cast<double>(L.col(k).nonZeros());  // LDLT: no diagonal stored
      fl += c * (c + 1.0) + c;
    }
    return fl;
  });
}

Frame::Frame(FrameModel model, const KeepGoing& keep_going) : model_(std::move(model)), impl_(new Impl) {
  const FrameModel& m = model_;
  check_model(m, true);
  auto poll = [&] {
    if (keep_going && !keep_going()) throw Interrupted();
  };
  const std::vector<int64_t> loose = unsupported(m);
  if (!loose.empty())
    throw std::domain_error("disks not connected to any support through contacts: " + list_ids(loose) +
                            " (rattlers or a gap tolerance too small); the stiffness matrix "
                            "would be singular");
  const int d = dof_per_node();
  const Eigen::Index ndof = dofs();
  auto t0 = Clock::now();
  impl_->use_amd = m.ordering == Ordering::Amd;
  impl_->use_metis_dof = m.ordering == Ordering::MetisDof;
  const std::vector<int64_t> order = order_of(m, m.ordering);
  poll();
  impl_->pos.assign(m.n_nodes, 0);
  for (size_t k = 0; k < order.size(); ++k) impl_->pos[order[k]] = static_cast<int64_t>(k);
  const double t_order = since(t0);
  this->t_order = t_order;
  t0 = Clock::now();
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(m.members() * (m.truss ? 16 : 36) / 1 + 16);
  for (size_t e = 0; e < m.members(); ++e) {
    const MemberBlocks b = member_blocks(m, e);
    const int64_t pi = impl_->pos[m.i[e]] * d;
    for (int p = 0; p < d; ++p)
      for (int q = 0; q < d; ++q) t.emplace_back(pi + p, pi + q, b.k11[p * d + q]);
    if (m.j[e] < 0) continue;
    const int64_t pj = impl_->pos[m.j[e]] * d;
    for (int p = 0; p < d; ++p)
      for (int q = 0; q < d; ++q) {
        t.emplace_back(pi + p, pj + q, b.k12[p * d + q]);
        t.emplace_back(pj + q, pi + p, b.k12[p * d + q]);
        t.emplace_back(pj + p, pj + q, b.k22[p * d + q]);
      }
  }
  SpMat& Kp = impl_->Kp;
  Kp.resize(ndof, ndof);
  Kp.setFromTriplets(t.begin(), t.end());
  std::vector<Eigen::Triplet<double>>().swap(t);
  Kp.makeCompressed();
  Eigen::VectorXd diag = Kp.diagonal();
  for (Eigen::Index k = 0; k < ndof; ++k)
    if (!(diag[k] > 0.0)) {
      const int64_t node = order[k / d];
      throw std::domain_error("disk " + std::to_string(node) + " has no stiffness in its " +
                              (k % d == 2 ? "rotation" : (k % d == 0 ? "x displacement" : "y displacement")) +
                              ": the frame is singular (likely a disk held only by members in one direction)");
    }
  norm_inf_ = 0.0;
  {
    Eigen::VectorXd rows = Eigen::VectorXd::Zero(ndof);
    for (Eigen::Index c = 0; c < Kp.outerSize(); ++c)
      for (SpMat::InnerIterator it(Kp, c); it; ++it) rows[it.row()] += std::fabs(it.value());
    norm_inf_ = rows.maxCoeff();
  }
  if (!std::isfinite(norm_inf_))
    throw std::domain_error("the stiffness matrix overflows double precision (||K||_inf = " + fmt(norm_inf_) + ")");
  poll();
  impl_->scale = m.scaling ? Eigen::VectorXd(diag.cwiseSqrt().cwiseInverse()) : Eigen::VectorXd::Ones(ndof);
  if (!m.factor) {  // assembled for an outside solver, which reports its own pivots
    t_assemble = since(t0);
    pivot_ratio_ = std::numeric_limits<double>::quiet_NaN();
    return;
  }
  SpMat Ks = m.scaling ? SpMat(impl_->scale.asDiagonal() * Kp * impl_->scale.asDiagonal()) : Kp;
  t_assemble = since(t0);
  t0 = Clock::now();
  Eigen::VectorXd D;
  Eigen::VectorXd diag_f(ndof);  // diagonal of the factored (permuted) matrix
  Eigen::VectorXi to_old;        // factor position -> solver dof
  auto factor = [&](auto& solver) {
    solver.analyzePattern(Ks);
    t_analyse = t_order + since(t0);
    poll();
    t0 = Clock::now();
    solver.factorize(Ks);
    t_factor = since(t0);
    if (solver.info() != Eigen::Success) throw std::domain_error(kMechanism);
    D = solver.vectorD();
    if (solver.permutationPinv().size() == ndof) to_old = solver.permutationPinv().indices();
    else to_old.setLinSpaced(ndof, 0, static_cast<int>(ndof - 1));  // NaturalOrdering: none
    const Eigen::VectorXd kd = Ks.diagonal();
    for (Eigen::Index k = 0; k < ndof; ++k) diag_f[k] = kd[to_old[k]];
  };
#ifdef GRANPACK_HAVE_METIS
  if (impl_->use_metis_dof) {  // its ordering runs inside analyzePattern
    factor(impl_->metis_dof);
    this->t_order = tl_metis_seconds;
  } else
#endif
  if (impl_->use_amd) factor(impl_->amd);
  else factor(impl_->natural);
  pivot_ratio_ = 0.0;
  for (Eigen::Index k = 0; k < ndof; ++k) {
    const int64_t node = order[to_old[k] / d];
    if (!(D[k] > 0.0))
      throw std::domain_error("the stiffness matrix is not positive definite (pivot " + fmt(D[k]) +
                              " at disk " + std::to_string(node) + "): the frame is singular, likely a mechanism");
    const double ratio = diag_f[k] / D[k];
    if (ratio > pivot_ratio_) pivot_ratio_ = ratio, worst_node_ = node;
  }
  if (pivot_ratio_ > 1e12)
    throw std::domain_error("the stiffness matrix is numerically singular: pivot ratio " +
                            fmt(pivot_ratio_) + " at disk " + std::to_string(worst_node_) +
                            " (likely a mechanism or a near-tangent contact chain)");
}

Eigen::MatrixXd Frame::solve(const Eigen::MatrixXd& f, std::vector<SolveReport>* reports,
                             const KeepGoing& keep_going) const {
  if (!model_.factor) throw std::logic_error("Frame::solve: this frame was assembled without a factor");
  const int d = dof_per_node();
  const Eigen::Index ndof = dofs();
  if (f.rows() != ndof)
    throw std::invalid_argument("load vector has " + std::to_string(f.rows()) + " rows, the frame " +
                                std::to_string(ndof) + " degrees of freedom");
  for (Eigen::Index c = 0; c < f.cols(); ++c)
    for (Eigen::Index k = 0; k < ndof; ++k)
      if (!std::isfinite(f(k, c)))
        throw std::invalid_argument("load vector: entry " + std::to_string(k) + " of case " +
                                    std::to_string(c) + " is " + fmt(f(k, c)));
  auto poll = [&] {
    if (keep_going && !keep_going()) throw Interrupted();
  };
  Eigen::MatrixXd u(ndof, f.cols());
  if (reports) reports->assign(static_cast<size_t>(f.cols()), {});
  for (Eigen::Index c = 0; c < f.cols(); ++c) {
    Eigen::VectorXd b(ndof);
    for (size_t k = 0; k < model_.n_nodes; ++k)
      for (int p = 0; p < d; ++p) b[impl_->pos[k] * d + p] = f(static_cast<Eigen::Index>(k) * d + p, c);
    poll();
    Eigen::VectorXd x = impl_->solve1(b);
    auto measure = [&](const Eigen::VectorXd& xx, double& res, double& bwd) {
      // long double: ||K|| ||u|| may overflow double while the ratio is fine
      const long double rn = residual(impl_->Kp, xx, b).lpNorm<Eigen::Infinity>(), bn = b.lpNorm<Eigen::Infinity>();
      res = static_cast<double>(bn > 0 ? rn / bn : rn);
      const long double den = static_cast<long double>(norm_inf_) * xx.lpNorm<Eigen::Infinity>() + bn;
      bwd = static_cast<double>(den > 0 ? rn / den : 0.0L);
      if (!xx.allFinite()) res = bwd = std::numeric_limits<double>::quiet_NaN();
    };
    SolveReport rep;
    measure(x, rep.residual_unrefined, rep.backward_error_unrefined);
    for (int it = 0; it < model_.refine; ++it) {
      poll();
      x += impl_->solve1(residual(impl_->Kp, x, b));
    }
    measure(x, rep.residual, rep.backward_error);
    if (reports) (*reports)[static_cast<size_t>(c)] = rep;
    for (size_t k = 0; k < model_.n_nodes; ++k)
      for (int p = 0; p < d; ++p) u(static_cast<Eigen::Index>(k) * d + p, c) = x[impl_->pos[k] * d + p];
  }
  return u;
}

Frame::Iterative Frame::solve_cg(const Eigen::VectorXd& f, double tol, int max_iter,
                                 bool incomplete_cholesky) const {
  const int d = dof_per_node();
  if (f.size() != dofs() || !f.allFinite())
    throw std::invalid_argument("solve_cg: the load vector must be finite with one entry per degree of freedom");
  if (!(tol > 0.0) || !std::isfinite(tol) || max_iter < 1)
    throw std::invalid_argument("solve_cg: tol must be positive and finite, max_iter >= 1");
  Eigen::VectorXd b(dofs());
  for (size_t k = 0; k < model_.n_nodes; ++k)
    for (int p = 0; p < d; ++p) b[impl_->pos[k] * d + p] = f[static_cast<Eigen::Index>(k) * d + p];
  Eigen::VectorXd x;
  Iterative out;
  auto run = [&](auto& cg) {
    cg.setTolerance(tol);
    cg.setMaxIterations(max_iter);
    cg.compute(impl_->Kp);
    x = cg.solve(b);
    out.iterations = static_cast<int>(cg.iterations());
    out.reported_error = cg.error();
  };
  if (incomplete_cholesky) {
    Eigen::ConjugateGradient<SpMat, Eigen::Lower | Eigen::Upper, Eigen::IncompleteCholesky<double>> cg;
    run(cg);
  } else {
    Eigen::ConjugateGradient<SpMat, Eigen::Lower | Eigen::Upper, Eigen::DiagonalPreconditioner<double>> cg;
    run(cg);
  }
  out.u.resize(dofs());
  for (size_t k = 0; k < model_.n_nodes; ++k)
    for (int p = 0; p < d; ++p) out.u[static_cast<Eigen::Index>(k) * d + p] = x[impl_->pos[k] * d + p];
  return out;
}

MemberForces Frame::forces(const Eigen::VectorXd& u) const {
  const FrameModel& m = model_;
  const int d = dof_per_node();
  const Eigen::Index nm = static_cast<Eigen::Index>(m.members());
  if (u.size() != dofs())
    throw std::invalid_argument("displacement vector has " + std::to_string(u.size()) + " entries, the frame " +
                                std::to_string(dofs()) + " degrees of freedom");
  MemberForces out;
  out.N.resize(nm), out.V.resize(nm), out.M_i.resize(nm), out.M_j.resize(nm);
  out.reactions = Eigen::MatrixXd::Zero(nm, 3);
  for (Eigen::Index e = 0; e < nm; ++e) {
    const double c = m.nx[e], s = m.ny[e], l = m.length[e], K = m.K[e];
    const double Lt = m.axial_only[e] ? 0.0 : m.L_t[e];
    double g[6] = {0, 0, 0, 0, 0, 0};  // global displacements (u, v, theta) at i and j
    for (int p = 0; p < d; ++p) g[p] = u[m.i[e] * d + p];
    if (m.j[e] >= 0)
      for (int p = 0; p < d; ++p) g[3 + p] = u[m.j[e] * d + p];
    const double u1 = c * g[0] + s * g[1], v1 = -s * g[0] + c * g[1], t1 = g[2];
    const double u2 = c * g[3] + s * g[4], v2 = -s * g[3] + c * g[4], t2 = g[5];
    const double N = K * (u2 - u1);
    const double V = Lt * (-(v1 - v2) - l / 2 * (t1 + t2));  // local y force at end j
    const double Mi = Lt * (l / 2 * (v1 - v2) + l * l / 3 * t1 + l * l / 6 * t2);
    const double Mj = Lt * (l / 2 * (v1 - v2) + l * l / 6 * t1 + l * l / 3 * t2);
    out.N[e] = N, out.V[e] = V, out.M_i[e] = Mi, out.M_j[e] = Mj;
    if (m.j[e] < 0) {  // the support's force on the member end, in global axes
      out.reactions(e, 0) = c * N - s * V;
      out.reactions(e, 1) = s * N + c * V;
      out.reactions(e, 2) = Mj;
    }
  }
  return out;
}

}  // namespace granpack
