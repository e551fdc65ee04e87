// Spatial index for a growing set of disks: one uniform grid per two radius octaves, so that a query
// around a small disk never scans a cell sized for the largest one and a big disk never sits in
// thousands of small cells. Each grid column holds its disks contiguously, sorted by height (so a
// fall scans one array from the surface down and stops at the first disk too low to matter), with
// an offset per row cell for box queries, and keeps the highest disk top in it.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <unordered_map>
#include <vector>

namespace granpack {

// A disk as the grid holds it: its geometry beside its id, so a scan touches no other array.
struct GridItem {
  double x, y, r;
  int32_t id;
  int32_t image = 0;  // periodic boxes: this copy lies image periods to the right of the disk
};

struct GridColumn {
  // items: the column's disks in order of height y. Row cells from the column's lowest disk up
  // (so that small disks resting high on big ones do not fill the column from the floor): the
  // disks of row row0 + k are items[start[k] .. start[k + 1]); start has one entry per row + 1.
  int64_t row0 = 0;
  std::vector<uint32_t> start;
  std::vector<GridItem> items;
  int64_t row_end() const { return row0 + static_cast<int64_t>(start.size()) - 1; }
  bool empty() const { return start.empty(); }
  // First item of row `row` (row0 <= row <= row_end()).
  size_t at_row(int64_t row) const { return start[static_cast<size_t>(row - row0)]; }
  double top = -std::numeric_limits<double>::infinity();  // max(y + r) in the column
};

struct GridLevel {
  double r_bound = 0.0;  // every disk in this level has radius <= r_bound
  double r_min = 0.0;    // and >= r_min (the smallest inserted so far)
  double h = 0.0;        // cell size (>= 2 r_bound)
  double inv_h = 0.0;
  // Columns: a dense array from col0, or -- when the extent holds far more columns than there
  // are disks (a very wide box, drops far apart on an open floor) -- a hash map, so memory
  // stays proportional to the disks.
  bool sparse = false;
  int64_t col0 = 0;
  std::vector<GridColumn> cols;
  std::unordered_map<int64_t, GridColumn> by_col;
  int64_t count = 0;

  int64_t col_of(double x) const { return floor_int(x * inv_h); }
  int64_t row_of(double y) const { return floor_int(std::max(y, 0.0) * inv_h); }
  // floor() without a libm call (inlined; exact for the magnitudes of grid indices). Clamped to
  // +-2^62 (NaN to the low end) so that the conversion is always defined; callers check their
  // inputs, so no real cell index comes near it.
  static int64_t floor_int(double v) {
    constexpr double kBig = 4611686018427387904.0;  // 2^62
    if (!(std::fabs(v) < kBig)) return v > 0.0 ? static_cast<int64_t>(kBig) : -static_cast<int64_t>(kBig);
    const int64_t i = static_cast<int64_t>(v);
    return i - (v < static_cast<double>(i));
  }
  // Narrow a column range to the columns that can exist; false if nothing is left.
  bool clamp_cols(int64_t& lo, int64_t& hi) const {
    if (sparse) return lo <= hi;
    lo = std::max(lo, col0);
    hi = std::min(hi, col0 + static_cast<int64_t>(cols.size()) - 1);
    return lo <= hi;
  }
  // A sparse level whose column range is wider than the columns it holds: walk the held ones
  // instead of looking up every index of the range (a big disk, or a long slide, over a few
  // small disks far apart).
  bool sparse_range(int64_t lo, int64_t hi) const {
    return sparse && hi - lo >= static_cast<int64_t>(by_col.size());
  }
  // The column, or nullptr if it holds nothing yet.
  const GridColumn* column(int64_t c) const {
    if (!sparse) {
      const int64_t k = c - col0;
      return k >= 0 && k < static_cast<int64_t>(cols.size()) ? &cols[static_cast<size_t>(k)] : nullptr;
    }
    const auto it = by_col.find(c);
    return it == by_col.end() ? nullptr : &it->second;
  }
};

class DiskGrid {
 public:
  // r_big: the largest radius that will ever be inserted; x_lo..x_hi: expected extent (hint).
  // radii[0..n) (optional): the radii to come; octaves holding few of them share the next larger
  // octave's grid, since scanning a sparse grid of small cells costs more than it saves.
  DiskGrid(double r_big, double x_lo, double x_hi, const double* radii = nullptr, size_t n = 0);

  void insert(int32_t id, double x, double y, double r, int32_t image = 0);
  // Inserts disks 0..n-1 (centres interleaved x, y) into an empty grid: in the given order while
  // that is cheap (a packing listed as it was deposited), else -- a shuffled list would move
  // O(column) disks per insert -- cleared and inserted again in order of height.
  void insert_all(const double* centres, const double* radii, size_t n);
  // Frees all memory (the grid is empty afterwards).
  void clear();
  const std::vector<GridLevel>& levels() const { return levels_; }

  // Calls f(id) for every disk whose circle may meet the box [xlo, xhi] x [ylo, yhi]
  // (a superset: disks whose centres lie within the box grown by their level's radius bound).
  template <class F>
  void visit_box(double xlo, double xhi, double ylo, double yhi, F&& f) const {
    visit_items(xlo, xhi, ylo, yhi, [&f](const GridItem& it) { f(it.id); });
  }
  // The same, calling f(item) with the disk's geometry.
  template <class F>
  void visit_items(double xlo, double xhi, double ylo, double yhi, F&& f) const {
    for (const GridLevel& L : levels_) {
      if (L.count == 0) continue;
      int64_t c_lo = L.col_of(xlo - L.r_bound), c_hi = L.col_of(xhi + L.r_bound);
      if (!L.clamp_cols(c_lo, c_hi)) continue;
      const int64_t r_lo = L.row_of(ylo - L.r_bound), r_hi = L.row_of(yhi + L.r_bound);
      if (L.sparse_range(c_lo, c_hi)) {  // walk the held columns, not the whole range
        for (const auto& kv : L.by_col)
          if (kv.first >= c_lo && kv.first <= c_hi) visit_rows(kv.second, r_lo, r_hi, f);
        continue;
      }
      for (int64_t c = c_lo; c <= c_hi; ++c) {
        const GridColumn* col = L.column(c);
        if (col) visit_rows(*col, r_lo, r_hi, f);
      }
    }
  }

  // The cells a query visited in one level (none at first).
  struct Visited {
    int64_t c_lo = 1, c_hi = 0, r_lo = 1, r_hi = 0;
  };
  // visit_items for a box that contains the previous box given with the same `seen` (one entry
  // per level, cleared for a new query): f only for the disks in cells that the earlier boxes
  // did not cover, so each disk is visited once while the box grows; then records this box.
  template <class F>
  void visit_growing(double xlo, double xhi, double ylo, double yhi, std::vector<Visited>& seen,
                     F&& f) const {
    if (seen.size() < levels_.size()) seen.resize(levels_.size());
    for (size_t j = 0; j < levels_.size(); ++j) {
      const GridLevel& L = levels_[j];
      if (L.count == 0) continue;
      int64_t c_lo = L.col_of(xlo - L.r_bound), c_hi = L.col_of(xhi + L.r_bound);
      if (!L.clamp_cols(c_lo, c_hi)) continue;
      const int64_t r_lo = L.row_of(ylo - L.r_bound), r_hi = L.row_of(yhi + L.r_bound);
      const Visited v = seen[j];
      auto column = [&](int64_t c, const GridColumn& col) {
        if (c >= v.c_lo && c <= v.c_hi) {  // its rows v.r_lo .. v.r_hi are done
          visit_rows(col, r_lo, std::min(r_hi, v.r_lo - 1), f);
          visit_rows(col, std::max(r_lo, v.r_hi + 1), r_hi, f);
        } else {
          visit_rows(col, r_lo, r_hi, f);
        }
      };
      if (L.sparse_range(c_lo, c_hi)) {
        for (const auto& kv : L.by_col)
          if (kv.first >= c_lo && kv.first <= c_hi) column(kv.first, kv.second);
      } else {
        for (int64_t c = c_lo; c <= c_hi; ++c) {
          const GridColumn* col = L.column(c);
          if (col) column(c, *col);
        }
      }
      seen[j] = {c_lo, c_hi, r_lo, r_hi};
    }
  }

 private:
  template <class F>
  void visit_rows(const GridColumn& col, int64_t r_lo, int64_t r_hi, F& f) const {
    if (col.empty()) return;
    const int64_t top_row = std::min<int64_t>(r_hi, col.row_end() - 1);
    const int64_t low_row = std::max<int64_t>(r_lo, col.row0);
    if (low_row > top_row) return;
    const GridItem* it = col.items.data();
    for (size_t k = col.at_row(low_row), end = col.at_row(top_row + 1); k < end; ++k) f(it[k]);
  }
  int octave_of(double r) const;
  int level_of(double r) const;
  double r_big_;
  double x_lo_, x_hi_;
  std::vector<int> octave_level_;  // octave -> level index (merged sparse octaves)
  size_t expected_ = 0;            // disks expected in all (for the dense/sparse choice)
  std::vector<double> cell_area_;  // per level: the area per disk expected, or 0
  std::vector<GridLevel> levels_;
  // Row cells allocated in all columns. A pile fills about one cell per disk; disks scattered
  // over a height of millions of cells (a hand-made packing) would fill memory instead, so past
  // a budget insert() throws std::length_error and the caller does without the grid.
  size_t row_cells_ = 0, inserted_ = 0;
  size_t moved_ = 0;  // disks moved up a column by inserts below them
};

}  // namespace granpack
