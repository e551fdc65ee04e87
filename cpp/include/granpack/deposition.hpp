// Sequential deposition of disks (SPEC section 3): each disk falls, rests, slides and stops by
// the paper's rule, every event found analytically; placed disks never move.
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include "granpack/geometry.hpp"
#include "granpack/grid.hpp"

namespace granpack {

enum class Stop : int8_t { Floor = 0, Wall = 1, Perched = 2, Cradled = 3 };

// Support ids that are not disks.
constexpr int64_t kFloor = -1;
constexpr int64_t kLeftWall = -2;
constexpr int64_t kRightWall = -3;
constexpr int64_t kNoSupport = -4;

// Events closer than this (relative to the scene's length scale) happen "at the same point".
constexpr double kTieTolerance = 1e-12;

struct DepositionParams {
  double width = 1.0;
  double theta = 0.0;     // inter-particle friction angle, radians, in [0, pi/2)
  double cohesion = 0.0;  // force per contact, >= 0
  double gs = 1.0;        // specific gravity, > 0
  bool walls = true;
};

struct Placement {
  Vec2 centre;
  Stop stop = Stop::Floor;
  int64_t support[2] = {kNoSupport, kNoSupport};
};

class Deposition {
 public:
  // r_big: the largest radius this deposition will hold (sizes the spatial index).
  // x_lo..x_hi: where disks are expected (the box, or the drop range when walls are off).
  // radii (optional): the radii to come, to shape the spatial index.
  Deposition(const DepositionParams& params, double r_big, double x_lo, double x_hi,
             const std::vector<double>& radii = {});

  // Adds an already placed disk (continuing onto an existing packing); no checks.
  void add_placed(double r, const Placement& p);
  // Drops one disk of radius r at abscissa x_drop and places it; returns where it stopped.
  const Placement& drop(double r, double x_drop);

  size_t size() const { return r_.size(); }
  double radius(size_t i) const { return r_[i]; }
  const Placement& placement(size_t i) const { return placed_[i]; }

 private:
  struct Candidate {
    double key;   // height (fall) or slide angle
    int rank;     // floor 0 < wall 1 < disk 2 < equator 3
    int64_t id;
  };
  Candidate fall(double r, Vec2& pos, int64_t exclude, double tau) const;
  Candidate slide(double r, Vec2 pos, int64_t on, double a0, double tau, double& a_event) const;
  bool stable_on(double r, double a) const;
  Vec2 centre(int64_t i) const { return {disks_[i].x, disks_[i].y}; }
  struct Disk {
    double x, y, r;
  };

  DepositionParams p_;
  double tan_theta_;
  DiskGrid grid_;
  std::vector<Disk> disks_;  // packed copy of the geometry for the hot loops
  std::vector<double> r_;
  std::vector<Placement> placed_;
  double top_ = 0.0;  // highest disk top so far
  mutable std::vector<Candidate> fall_buf_, slide_buf_;  // reused: no allocation per event
};

// Deposits disks in order. onto_* (may be empty) are disks already in place. progress(k) is
// called every few thousand disks with the count placed so far; returning false stops early
// (the result then holds the disks placed so far).
struct DepositionResult {
  std::vector<Placement> placements;  // onto disks first, then the new ones
  bool completed = true;
};
DepositionResult deposit(const DepositionParams& params, const std::vector<double>& radii,
                         const std::vector<double>& x_drop, const std::vector<double>& onto_radii,
                         const std::vector<Placement>& onto,
                         const std::function<bool(size_t)>& progress = {});

}  // namespace granpack
