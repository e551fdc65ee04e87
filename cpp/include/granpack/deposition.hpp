// Sequential deposition of disks (SPEC section 3): each disk falls, rests, slides and stops by
// the paper's rule, every event found analytically; placed disks never move.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <utility>
#include <vector>

#include "granpack/geometry.hpp"
#include "granpack/grid.hpp"
#include "granpack/limits.hpp"

namespace granpack {

enum class Stop : int8_t { Floor = 0, Wall = 1, Perched = 2, Cradled = 3 };

// Support ids that are not disks.
constexpr int64_t kFloor = -1;
constexpr int64_t kLeftWall = -2;
constexpr int64_t kRightWall = -3;
constexpr int64_t kNoSupport = -4;

struct DepositionParams {
  double width = 1.0;
  double theta = 0.0;     // inter-particle friction angle, radians, in [0, pi/2)
  double cohesion = 0.0;  // force per contact, >= 0
  double gs = 1.0;        // specific gravity, > 0
  bool walls = true;
  // Periodic in x with period width (walls off): centres are kept in [0, width), and a disk
  // near a seam is held in the spatial index by its images too (SPEC 7, periodic boxes).
  bool periodic = false;
};

// A periodic box's scene scale (ties, the resolution limit): every image the engine computes
// with lies within 2.5 widths of the origin.
constexpr double kPeriodicExtent = 3.0;

struct Placement {
  Vec2 centre;
  Stop stop = Stop::Floor;
  int64_t support[2] = {kNoSupport, kNoSupport};
};

// A packing's arrays, laid out as NumPy receives them (row-major pairs).
struct PackingArrays {
  std::vector<double> centres;    // 2N: x0, y0, x1, y1, ...
  std::vector<double> radii;      // N
  std::vector<int8_t> stop;       // N, a Stop code
  std::vector<int64_t> supports;  // 2N, disk ids or kFloor / kLeftWall / kRightWall / kNoSupport
  size_t size() const { return radii.size(); }
};

class Deposition {
 public:
  // r_big: the largest radius this deposition will hold (sizes the spatial index).
  // x_lo..x_hi: where disks are expected (the box, or the drop range when walls are off).
  // radii, n (optional): the radii to come, to shape the spatial index.
  Deposition(const DepositionParams& params, double r_big, double x_lo, double x_hi,
             const double* radii = nullptr, size_t n = 0);

  // Adds an already placed disk (continuing onto an existing packing); no checks.
  void add_placed(double r, const Placement& p);
  // Adds the disks of a packing, in its order, into an empty Deposition (no checks).
  void add_placed(const PackingArrays& onto);
  // Drops one disk of radius r at abscissa x_drop and places it; returns where it stopped.
  // y_start (settling, SPEC 7.2): the fall starts at this height instead of above everything.
  Placement drop(double r, double x_drop, double y_start = std::numeric_limits<double>::infinity());
  // Settling: the one-contact test of SPEC 3.3 with this friction angle and cohesion from now on.
  void set_one_contact_rule(double theta, double cohesion);

  size_t size() const { return disks_.size(); }
  // The scene scale while a disk of radius r dropped at x is placed: an upper bound on what it
  // can reach (the placed disks' scene_extent, its drop, plus its own size). Ties and the
  // resolution limit are measured against it.
  double scale_for(double r, double x) const { return std::max(extent_, std::fabs(x) + r) + r; }
  // Room for n disks in all, so that growing never holds two copies of an array.
  void reserve(size_t n);
  // Hands over the arrays (the Deposition is empty afterwards).
  PackingArrays release();

 private:
  struct Candidate {
    double key;         // height (fall) or slide angle
    int32_t rank;       // floor 0 < wall 1 < disk 2 < equator 3
    int32_t image;      // periodic: the image of disk id met (its centre shifted image widths)
    int64_t id;
    Candidate(double k, int32_t r, int64_t i, int32_t im = 0) : key(k), rank(r), image(im), id(i) {}
  };  // 24 bytes, as before the image: the candidate buffers stay as small
  struct Disk {
    double x, y, r;
  };
  Candidate fall(double r, Vec2& pos, int64_t exclude, double tau) const;
  Candidate slide(double r, Vec2 pos, int64_t on, int on_image, double a0, double tau,
                  double& a_event) const;
  bool stable_on(double r, double u, double v) const;
  // The centre of disk i's image `image` widths to the right (0: the disk itself).
  Vec2 centre(int64_t i, int image = 0) const {
    return {image == 0 ? disks_[i].x : disks_[i].x + image * p_.width, disks_[i].y};
  }
  // Periodic: moves a centre that has left [0, width) back by one period, and the image of
  // the disk it rests on with it.
  void wrap(Vec2& pos, int& on_image) const;
  void insert_images(int32_t id, double x, double y, double r);

  DepositionParams p_;
  double tan_theta_;
  DiskGrid grid_;
  std::vector<Disk> disks_;  // the geometry, packed for the hot loops
  std::vector<int8_t> stop_;
  std::vector<int64_t> supports_;
  double top_ = 0.0;  // highest disk top so far
  double extent_;     // scene_extent of the placed disks (the width, with walls)
  double ghost_ = 0.0;  // periodic: disks within this of a seam are held by their images too
  mutable std::vector<Candidate> fall_buf_, slide_buf_;  // reused: no allocation per event
  mutable std::vector<std::pair<int64_t, const GridColumn*>> held_;
  mutable std::vector<DiskGrid::Visited> visited_;       // cells a slide's sub-arcs covered
};

// Deposits n disks in order onto `onto` (may be empty). progress(k) is called every few
// thousand disks with the count placed so far; returning false stops early (the result then
// holds the disks placed so far and completed = false).
struct DepositionResult {
  PackingArrays arrays;  // onto disks first, then the new ones
  bool completed = true;
};
DepositionResult deposit(const DepositionParams& params, const double* radii,
                         const double* x_drop, size_t n, const PackingArrays& onto,
                         const std::function<bool(size_t)>& progress = {});

}  // namespace granpack
