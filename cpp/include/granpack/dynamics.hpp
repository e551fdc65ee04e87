// Rigid-body contact dynamics for settling (SPEC 7.2): Moreau-Jean time stepping of rigid disks
// under gravity, each step's contact impulses found by nonlinear (projected) Gauss-Seidel on the
// Signorini and Coulomb conditions. Units: g = 1, a disk's mass is its weight Gs pi r^2.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace granpack {

struct DynamicsParams {
  double width = 1.0;
  double theta = 0.0;     // friction angle on every contact (floor and walls too)
  double cohesion = 0.0;  // |T| <= N tan(theta) + cohesion
  double gs = 1.0;
  bool walls = true;
  bool rotation_free = true;  // false: the paper's block, which slides but never turns
  double dt = 0.0;            // time step; <= 0: kStepFraction sqrt(r_mean / g)
  int max_sweeps = 50;        // Gauss-Seidel sweeps per step at most
  double sweep_tol = 1e-6;    // a step's sweeps end when no impulse changes by more than this
                              // fraction of the lighter disk's weight times dt
  double overlap_relax = 0.2;  // an overlap is pushed out at this fraction of its depth per
                               // step (a full push throws disks apart while far from rest)
  bool quench = false;         // every step starts from rest: a quasi-static descent
  double skin = 0.25;         // candidate pairs: gap <= skin (r_i + r_j) when the list is built
};

// What a run carries from one call to the next: the disks' motion and the last step's impulses
// (a warm start: a packing at rest keeps the forces that hold it).
struct DynamicsState {
  std::vector<double> centres;  // 2N
  std::vector<double> vel;      // 3N: vx, vy, omega
  std::vector<int64_t> ci, cj;  // contacts with an impulse: disk, partner (disk or kFloor ...)
  std::vector<double> pn, pt;   // their normal and tangential impulses of the last step
};

struct DynamicsReport {
  int64_t steps = 0;        // steps taken in this call
  double vmax = 0.0;        // largest disk speed (|v| + r |omega|) over sqrt(g r) after the last step
  double kinetic = 0.0;     // kinetic energy after the last step over (total weight * r_mean)
  double imbalance = 0.0;   // sum over disks of |weight + contact forces| (the last step's
                            // impulses over dt) over the total weight: how far from static
  bool at_rest = false;     // vmax <= rest_speed after two steps in a row
  bool completed = true;    // false: progress() asked to stop
  int64_t sweeps = 0;       // Gauss-Seidel sweeps in this call
  int64_t rebuilds = 0;     // candidate-list rebuilds in this call
};

// The default time step over sqrt(r_mean / g): a disk moving at sqrt(g r) goes a fifth of its
// radius per step, which the gap term of each contact keeps exact to second order.
constexpr double kStepFraction = 0.2;

// Advances the disks up to max_steps steps (stopping after two steps in a row that leave every
// disk slower than rest_speed sqrt(g r_i)). progress(steps) is called every few steps; false stops.
DynamicsReport run_dynamics(const DynamicsParams& params, const double* radii, size_t n,
                            DynamicsState& state, int64_t max_steps, double rest_speed,
                            const std::function<bool(size_t)>& progress = {});

}  // namespace granpack
