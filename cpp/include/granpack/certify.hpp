// Turning an approximate rest into a proof of stability (SPEC 7.1, 7.2): close the gaps of the
// contacts that carry load (so that the touching rule sees them), then correct approximate
// contact forces onto exact equilibrium while keeping them in their Coulomb cones.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace granpack {

struct PlaceReport {
  int64_t touching = 0;  // contacts closed by construction (two per disk at most)
  int64_t fallback = 0;  // disks placed at the nearest free point (no force partner fitted)
  int64_t failed = 0;    // disks left where they were (no free point found near them)
  double max_move = 0.0; // largest move over the disk's radius
};

// Puts every disk exactly on its supports, lowest first (ties by index): a disk goes to the
// nearest point where it touches the two placed partners (disks, the floor, walls; j < 0:
// kFloor, kLeftWall, kRightWall) whose contact forces N sum largest, without overlapping any
// placed disk and no farther than max_move of its radius; else touching one; else where it is;
// else at the nearest free point. The contacts' gaps, from approximate rest, become exact zeros
// or openings, so that the touching rule of SPEC 4 sees the load-bearing network.
PlaceReport place_on_supports(double* centres, const double* radii, size_t n, double width,
                              bool walls, const int64_t* ci, const int64_t* cj, const double* N,
                              size_t m, double max_move);

struct CloseReport {
  int iterations = 0;
  double worst_gap = 0.0;  // largest |gap| over (r_i + r_j) (a boundary: r_i) after it
};

// Moves the centres (2N, in place) as little as possible so that every listed contact (i, j;
// j < 0: kFloor, kLeftWall, kRightWall) has gap 0: minimum-norm Gauss-Newton steps
// dx = J^T (J J^T)^-1 (-g), J J^T factorised by Eigen's SimplicialLDLT. Where the listed
// contacts cannot all close (a closed loop of them that does not fit), the gaps left say so;
// `damping` (added to the diagonal of J J^T, whose entries are O(1)) keeps such a loop from
// throwing its disks far. push (m, may be null) receives each contact's multiplier, the
// distance it moved its two disks apart in all (negative: it pulled them together).
CloseReport close_gaps(double* centres, const double* radii, size_t n, double width,
                       const int64_t* ci, const int64_t* cj, size_t m, int max_iter,
                       double damping, double* push);

struct ProjectReport {
  int iterations = 0;
  double worst = 0.0;  // largest equilibrium residual over the disk's weight after it
};

// Corrects the forces (N, T per contact, in place) onto exact equilibrium with `loads` (3N: Fx,
// Fy, M per disk; the moment row over the radius), each contact's force a combination of its
// cone edges a, b >= 0 (N = a + b, T = mu (a - b) + tau, |tau| <= C) changed in proportion to
// its own size (affine scaling: a force at zero stays at zero), the changes clipped into the
// cone and repeated until every residual is below `tol` of the disk's weight. `far`: the
// forces may be far from equilibrium (larger moves per step, fewer steps, less local).
ProjectReport project_forces(const double* radii, const double* weight, size_t n,
                             const double* loads, bool rotation_free, double mu, double cohesion,
                             const int64_t* ci, const int64_t* cj, const double* nx,
                             const double* ny, size_t m, double* N, double* T, int max_iter,
                             double tol, bool far = false);

}  // namespace granpack
