#include "granpack/grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace granpack {

namespace {
constexpr int kMaxLevels = 60;
}

DiskGrid::DiskGrid(double r_big, double x_lo, double x_hi, const double* radii, size_t n)
    : r_big_(r_big), x_lo_(x_lo), x_hi_(x_hi), octave_level_(kMaxLevels), expected_(n) {
  std::vector<size_t> count(kMaxLevels, 0);
  for (size_t i = 0; i < n; ++i)
    if (radii[i] > 0.0) ++count[octave_of(radii[i])];
  // A level spans at least two octaves (radii within a factor 4: measured faster than one octave
  // per level, since every level costs each query its own index arithmetic and columns), and an
  // octave with under 5 % of the disks joins the larger octave above it as well (the level keeps
  // the larger radius bound, which is still an upper bound for its disks).
  const double sparse = 0.05 * static_cast<double>(n);
  int first = 0;  // the level's largest octave
  for (int k = 0; k < kMaxLevels; ++k) {
    const bool join = k > 0 && (static_cast<double>(count[k]) < sparse || k - first < 2);
    octave_level_[k] = join ? octave_level_[k - 1] : k;
    if (!join) first = k;
  }
  // Cells at least as large as the area per disk of their level (the packed area estimated at a
  // solid fraction of 0.8): a sparse level of small disks would otherwise be mostly empty cells,
  // costing memory and scan time.
  std::vector<size_t> in_level(kMaxLevels, 0);
  double solid = 0.0;
  for (size_t i = 0; i < n; ++i) solid += 3.141592653589793 * radii[i] * radii[i];
  for (int k = 0; k < kMaxLevels; ++k) in_level[octave_level_[k]] += count[k];
  cell_area_.assign(kMaxLevels, 0.0);
  for (int k = 0; k < kMaxLevels; ++k)
    if (in_level[k] > 0) cell_area_[k] = solid / 0.8 / static_cast<double>(in_level[k]);
}

int DiskGrid::octave_of(double r) const {
  // Octave k holds r in (r_big / 2^(k+1), r_big / 2^k]; ilogb is the exact floor(log2).
  const double q = r_big_ / r;
  if (!(q >= 1.0)) return 0;
  return std::min(std::ilogb(q), kMaxLevels - 1);
}

int DiskGrid::level_of(double r) const { return octave_level_[octave_of(r)]; }

void DiskGrid::insert(int32_t id, double x, double y, double r, int32_t image) {
  const int k = level_of(r);
  if (static_cast<int>(levels_.size()) <= k) {
    const int old = static_cast<int>(levels_.size());
    levels_.resize(k + 1);
    for (int j = old; j <= k; ++j) {
      GridLevel& L = levels_[j];
      // A small margin keeps r <= r_bound despite rounding in the octave assignment.
      L.r_bound = std::ldexp(r_big_, -j) * (1.0 + 1e-12);
      L.h = std::max(2.0 * L.r_bound, cell_area_.empty() ? 0.0 : std::sqrt(cell_area_[j]));
      L.inv_h = 1.0 / L.h;
    }
  }
  GridLevel& L = levels_[k];
  if (L.count == 0 && L.cols.empty() && L.by_col.empty()) {
    L.col0 = L.col_of(x_lo_);
    const double span = std::max(0.0, (x_hi_ - x_lo_) * L.inv_h) + 1.0;
    L.sparse = span > 4.0 * static_cast<double>(expected_) + 4096.0;
    if (!L.sparse) L.cols.assign(static_cast<size_t>(L.col_of(x_hi_) - L.col0 + 1), {});
  }
  const int64_t c = L.col_of(x);
  GridColumn* col;
  if (L.sparse) {
    col = &L.by_col[c];
  } else {
    // Walls off: disks can roll out of the hinted extent; grow the column range (amortised).
    if (c < L.col0) {
      const int64_t grow = std::max<int64_t>(L.col0 - c, static_cast<int64_t>(L.cols.size()));
      L.cols.insert(L.cols.begin(), static_cast<size_t>(grow), {});
      L.col0 -= grow;
    } else if (c >= L.col0 + static_cast<int64_t>(L.cols.size())) {
      const int64_t need = c - L.col0 + 1;
      L.cols.resize(static_cast<size_t>(std::max<int64_t>(need, 2 * static_cast<int64_t>(L.cols.size()))));
    }
    col = &L.cols[static_cast<size_t>(c - L.col0)];
  }
  const int64_t row = L.row_of(y);
  // Grow the column's row range to hold `row` (doubling, either way), within the budget.
  const size_t budget = 16 * (std::max(expected_, inserted_) + 1) + (size_t{1} << 22);
  auto charge = [&](size_t add) {
    if (row_cells_ + add > budget)
      throw std::length_error("disks spread over too many empty grid cells in height");
    row_cells_ += add;
  };
  if (col->empty()) {
    charge(1);
    col->row0 = row;
    col->start.assign(2, 0);
  } else if (row < col->row0) {
    const int64_t size = col->row_end() - col->row0;
    const int64_t new0 = std::max<int64_t>(0, std::min(row, col->row0 - size));
    charge(static_cast<size_t>(col->row0 - new0));
    col->start.insert(col->start.begin(), static_cast<size_t>(col->row0 - new0), 0u);  // empty rows
    col->row0 = new0;
  } else if (row >= col->row_end()) {
    charge(static_cast<size_t>(row + 1 - col->row_end()));
    col->start.resize(static_cast<size_t>(row + 2 - col->row0), static_cast<uint32_t>(col->items.size()));
  }
  ++inserted_;
  // Into its row, after the disks of that row no higher than it (the column stays sorted by y,
  // since rows are monotone in y); a new disk is mostly near the column's top, so few move.
  const size_t kr = static_cast<size_t>(row - col->row0);
  size_t pos = col->start[kr + 1];
  while (pos > col->start[kr] && col->items[pos - 1].y > y) --pos;
  col->items.insert(col->items.begin() + static_cast<std::ptrdiff_t>(pos), GridItem{x, y, r, id, image});
  moved_ += col->items.size() - 1 - pos;
  for (size_t j = kr + 1; j < col->start.size(); ++j) ++col->start[j];
  col->top = std::max(col->top, y + r);
  L.r_min = L.count == 0 ? r : std::min(L.r_min, r);
  ++L.count;
}

void DiskGrid::insert_all(const double* centres, const double* radii, size_t n) {
  size_t k = 0;
  for (; k < n; ++k) {
    insert(static_cast<int32_t>(k), centres[2 * k], centres[2 * k + 1], radii[k]);
    if (moved_ > 16 * k + 4096) break;
  }
  if (k == n) return;
  clear();
  std::vector<int32_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = static_cast<int32_t>(i);
  std::stable_sort(order.begin(), order.end(),
                   [&](int32_t a, int32_t b) { return centres[2 * a + 1] < centres[2 * b + 1]; });
  for (const int32_t i : order) insert(i, centres[2 * i], centres[2 * i + 1], radii[i]);
}

void DiskGrid::clear() {
  row_cells_ = inserted_ = moved_ = 0;
  std::vector<GridLevel>().swap(levels_);
}

}  // namespace granpack
