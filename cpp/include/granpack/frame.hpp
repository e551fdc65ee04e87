// Frame (contact network) analysis, SPEC section 5: every contact becomes an Euler-Bernoulli
// beam member with Hertz-Mindlin stiffness; sparse assembly, SimplicialLDLT, member forces.
#pragma once
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace granpack {

// Long calls poll a hook at safe points (between phases, refinement steps, load cases); a hook
// returning false stops the call with Interrupted (the binding turns it into KeyboardInterrupt).
using KeepGoing = std::function<bool()>;
struct Interrupted : std::runtime_error {
  Interrupted() : std::runtime_error("frame analysis interrupted") {}
};

constexpr int kMaxRefine = 10;  // refinement steps per solve: a second already adds nothing

// Hertz contact radius and the normal/tangential stiffness of a contact pressed by force P.
struct ContactStiffness {
  double a, K, L_t;
};
// Throws std::invalid_argument for G, P, r_eff not positive and finite or nu outside (-1, 0.5],
// std::domain_error naming the product that over- or underflows.
ContactStiffness hertz_mindlin(double G, double nu, double P, double r_eff);

// Auto: disk-graph AMD or nested dissection, whichever the symbolic analysis of the disk graph
// says fills less. Natural: the disks in the order given (an order computed elsewhere).
// Metis: METIS_NodeND on the disk graph (a disk's DOFs kept together); MetisDof: Eigen's
// MetisOrdering on the DOF graph. Both only where the build found METIS (metis_available()).
enum class Ordering { Amd, DiskAmd, NestedDissection, Auto, Natural, Metis, MetisDof };
bool metis_available();

struct FrameModel {
  // Nodes are disks 0..n_nodes-1 at (x, y). Members join node i to node j, or (j < 0) node i
  // to a fixed support; (nx, ny) is the unit vector from i towards j / the support point.
  size_t n_nodes = 0;
  std::vector<double> x, y;
  std::vector<int64_t> i, j;
  std::vector<double> nx, ny, length, K, L_t;
  std::vector<uint8_t> axial_only;  // truss members, or wall supports free to slide
  bool truss = false;               // 2 DOF per node instead of 3
  Ordering ordering = Ordering::Auto;
  bool scaling = false;  // factor D^-1/2 K D^-1/2 (D = diag K): measured, no gain here
  int refine = 1;       // steps of iterative refinement per solve
  // false: assemble only, in the disks' own order, for a solver outside the core (Python's
  // frame.analyze(solver="pardiso")): solve() and the factor's statistics are then unavailable
  bool factor = true;
  size_t members() const { return i.size(); }
};

// Throws std::invalid_argument naming the field and the index if the model is malformed:
// arrays of different lengths, non-finite positions, members joining unknown nodes or a node to
// itself, non-unit directions, lengths or stiffnesses not positive and finite, refine outside
// [0, kMaxRefine]. Every entry point below calls it (stiffness: with_stiffness).
void check_model(const FrameModel& m, bool with_stiffness);

// Member end forces of one load case, in member axes (x from i to j): N axial (tension
// positive), V shear at end j, M_i and M_j end moments (counter-clockwise positive).
struct MemberForces {
  Eigen::VectorXd N, V, M_i, M_j;
  Eigen::MatrixXd reactions;  // per member: global (Fx, Fy, M) the support exerts; 0 for disk pairs
};

struct SolveReport {
  double residual = 0.0;        // ||K u - f||_inf / ||f||_inf
  double backward_error = 0.0;  // ||K u - f||_inf / (||K||_inf ||u||_inf + ||f||_inf)
  double residual_unrefined = 0.0, backward_error_unrefined = 0.0;
};

class Frame {
 public:
  // Checks that every node reaches a support, assembles and factors (throws std::domain_error
  // naming the disks or the pivot if the frame is singular; see pivot_ratio()).
  explicit Frame(FrameModel model, const KeepGoing& keep_going = {});
  ~Frame();
  Frame(const Frame&) = delete;
  Frame& operator=(const Frame&) = delete;

  int dof_per_node() const { return model_.truss ? 2 : 3; }
  Eigen::Index dofs() const;
  // Displacements for each column of f (dofs() x cases, node-major: u, v[, theta] per node).
  // f must be finite (std::invalid_argument otherwise).
  Eigen::MatrixXd solve(const Eigen::MatrixXd& f, std::vector<SolveReport>* reports = nullptr,
                        const KeepGoing& keep_going = {}) const;
  MemberForces forces(const Eigen::VectorXd& u) const;
  // For comparison only: Eigen's preconditioned conjugate gradient on the same matrix
  // (Jacobi, or incomplete Cholesky). Its reported error is its own estimate; recompute the
  // true residual before believing it.
  struct Iterative {
    Eigen::VectorXd u;
    int iterations;
    double reported_error;
  };
  Iterative solve_cg(const Eigen::VectorXd& f, double tol, int max_iter, bool incomplete_cholesky) const;

  Eigen::SparseMatrix<double> stiffness() const;  // assembled matrix, natural node order
  // Its upper triangle in natural order, row-major (what a symmetric solver such as MKL
  // PARDISO takes): the lower triangle of the column-major matrix read row for column.
  Eigen::SparseMatrix<double, Eigen::RowMajor, int> upper_stiffness() const;
  bool factored() const { return model_.factor; }
  double pivot_ratio() const { return pivot_ratio_; }   // max K_kk / D_kk of the factored matrix
  int64_t worst_pivot_node() const { return worst_node_; }
  int64_t factor_nonzeros() const;
  double norm_inf() const { return norm_inf_; }
  // Seconds spent in: assembly, ordering + symbolic analysis, numeric factorisation.
  double t_assemble = 0.0, t_analyse = 0.0, t_factor = 0.0;
  double t_order = 0.0;  // the ordering alone (part of t_analyse)
  // Floating-point operations of the numeric factorisation, counted from the column counts of
  // L: sum over columns of c (c + 1) multiply-adds (c = off-diagonal nonzeros) + c divisions.
  double factor_flops() const;

 private:
  struct Impl;
  FrameModel model_;
  std::unique_ptr<Impl> impl_;
  double pivot_ratio_ = 0.0, norm_inf_ = 0.0;
  int64_t worst_node_ = -1;
};

// Nodes that cannot reach a support through members (union-find); empty if all can.
std::vector<int64_t> unsupported_nodes(const FrameModel& m);
// Truss: removes, recursively, nodes with fewer than two non-collinear members; returns the
// removed nodes (their members are dropped from m; node numbering is kept).
std::vector<int64_t> prune_truss(FrameModel& m);
// Fill-reducing node orders (new position -> node): AMD on the node graph, geometric nested
// dissection on the node positions (AMD inside subdomains of under 64 nodes), or the better.
std::vector<int64_t> order_nodes(const FrameModel& m, Ordering how);

}  // namespace granpack
