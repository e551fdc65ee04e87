// Spatial index for a growing set of disks: one uniform grid per radius octave, so that a query
// around a small disk never scans a cell sized for the largest one and a big disk never sits in
// thousands of small cells. Each cell is an intrusive singly linked list of disk ids; each grid
// column keeps the highest disk top in it, so a fall can start near the surface.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace granpack {

struct GridLevel {
  double r_bound = 0.0;  // every disk in this level has radius <= r_bound
  double r_min = 0.0;    // and >= r_min (the smallest inserted so far)
  double h = 0.0;        // cell size (>= 2 r_bound)
  double inv_h = 0.0;
  int64_t col0 = 0;                          // grid column index of cols[0]
  std::vector<std::vector<int32_t>> cols;    // cols[c][row] = head disk id, or -1
  std::vector<double> top;                   // per column, max(y + r); -inf when empty
  int64_t count = 0;

  int64_t col_of(double x) const { return floor_int(x * inv_h); }
  int64_t row_of(double y) const { return floor_int(std::max(y, 0.0) * inv_h); }
  // floor() without a libm call (inlined; exact for the magnitudes of grid indices).
  static int64_t floor_int(double v) {
    const int64_t i = static_cast<int64_t>(v);
    return i - (v < static_cast<double>(i));
  }
  // Clamp a column range to the columns that exist; false if nothing is left.
  bool clamp_cols(int64_t& lo, int64_t& hi) const {
    lo = std::max(lo, col0);
    hi = std::min(hi, col0 + static_cast<int64_t>(cols.size()) - 1);
    return lo <= hi;
  }
};

class DiskGrid {
 public:
  // r_big: the largest radius that will ever be inserted; x_lo..x_hi: expected extent (hint).
  // radii[0..n) (optional): the radii to come; octaves holding few of them share the next larger
  // octave's grid, since scanning a sparse grid of small cells costs more than it saves.
  DiskGrid(double r_big, double x_lo, double x_hi, const double* radii = nullptr, size_t n = 0);

  void insert(int32_t id, double x, double y, double r);
  // Frees all memory (the grid is empty afterwards).
  void clear();
  void reserve(size_t n) { next_.reserve(n); }
  int32_t next(int32_t id) const { return next_[id]; }
  const std::vector<GridLevel>& levels() const { return levels_; }

  // Calls f(id) for every disk whose circle may meet the box [xlo, xhi] x [ylo, yhi]
  // (a superset: disks whose centres lie within the box grown by their level's radius bound).
  template <class F>
  void visit_box(double xlo, double xhi, double ylo, double yhi, F&& f) const {
    for (const GridLevel& L : levels_) {
      if (L.count == 0) continue;
      int64_t c_lo = L.col_of(xlo - L.r_bound), c_hi = L.col_of(xhi + L.r_bound);
      if (!L.clamp_cols(c_lo, c_hi)) continue;
      const int64_t r_lo = L.row_of(ylo - L.r_bound), r_hi = L.row_of(yhi + L.r_bound);
      for (int64_t c = c_lo; c <= c_hi; ++c) {
        const std::vector<int32_t>& col = L.cols[c - L.col0];
        const int64_t top_row = std::min<int64_t>(r_hi, static_cast<int64_t>(col.size()) - 1);
        for (int64_t row = std::max<int64_t>(r_lo, 0); row <= top_row; ++row)
          for (int32_t id = col[row]; id >= 0; id = next_[id]) f(id);
      }
    }
  }

 private:
  int octave_of(double r) const;
  int level_of(double r) const;
  double r_big_;
  std::vector<int> octave_level_;  // octave -> level index (merged sparse octaves)
  std::vector<double> cell_area_;  // per level: the area per disk expected, or 0
  double x_lo_, x_hi_;
  std::vector<GridLevel> levels_;
  std::vector<int32_t> next_;
};

}  // namespace granpack
