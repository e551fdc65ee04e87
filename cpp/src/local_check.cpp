#include "granpack/local_check.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace granpack {

namespace {

constexpr int kMaxRows = 3;
constexpr double kCostTol = 1e-12;   // reduced costs (the costs are 0 and 1)
constexpr double kPivotTol = 1e-12;  // entries of B^-1 a that may pivot
constexpr int kMaxPivots = 1000;     // Bland's rule ends long before (a handful of columns)

// Solves M z = r for a k x k matrix (row-major, k <= 3) by partial pivoting; false if singular.
bool solve(int k, double M[kMaxRows][kMaxRows], double r[kMaxRows]) {
  for (int c = 0; c < k; ++c) {
    int p = c;
    for (int q = c + 1; q < k; ++q)
      if (std::fabs(M[q][c]) > std::fabs(M[p][c])) p = q;
    if (!(std::fabs(M[p][c]) > 1e-300)) return false;
    std::swap(M[p], M[c]);
    std::swap(r[p], r[c]);
    for (int q = c + 1; q < k; ++q) {
      const double f = M[q][c] / M[c][c];
      for (int e = c; e < k; ++e) M[q][e] -= f * M[c][e];
      r[q] -= f * r[c];
    }
  }
  for (int c = k - 1; c >= 0; --c) {
    for (int e = c + 1; e < k; ++e) r[c] -= M[c][e] * r[e];
    r[c] /= M[c][c];
  }
  return true;
}

struct Column {
  double a[kMaxRows];
  double hi;
  double cost;
};

// One disk: columns 0..k-1 its forces, then the slacks s+_r (k + 2r) and s-_r (k + 2r + 1).
// Returns the optimum (NaN if the basis went singular); value receives every column's value.
double disk_simplex(int d, const double* b, std::vector<Column>& col, std::vector<double>& value) {
  const size_t k = col.size();
  for (int r = 0; r < d; ++r) {
    Column plus{}, minus{};
    plus.a[r] = 1.0, minus.a[r] = -1.0;
    plus.hi = minus.hi = std::numeric_limits<double>::infinity();
    plus.cost = minus.cost = 1.0;
    col.push_back(plus), col.push_back(minus);
  }
  const size_t nv = col.size();
  value.assign(nv, 0.0);
  std::vector<char> at_upper(nv, 0);
  int basic[kMaxRows];
  for (int r = 0; r < d; ++r) {
    basic[r] = static_cast<int>(k) + 2 * r + (b[r] >= 0 ? 0 : 1);
    value[basic[r]] = std::fabs(b[r]);
  }
  for (int it = 0; it < kMaxPivots; ++it) {
    double Bt[kMaxRows][kMaxRows], y[kMaxRows];
    for (int r = 0; r < d; ++r) {
      for (int c = 0; c < d; ++c) Bt[r][c] = col[basic[r]].a[c];  // row r of B^T: column r of B
      y[r] = col[basic[r]].cost;
    }
    if (!solve(d, Bt, y)) return std::numeric_limits<double>::quiet_NaN();
    int enter = -1;
    for (size_t j = 0; j < nv && enter < 0; ++j) {
      bool is_basic = false;
      for (int r = 0; r < d; ++r) is_basic |= basic[r] == static_cast<int>(j);
      if (is_basic) continue;
      double dj = col[j].cost;
      for (int r = 0; r < d; ++r) dj -= y[r] * col[j].a[r];
      if ((!at_upper[j] && dj < -kCostTol) || (at_upper[j] && dj > kCostTol)) enter = static_cast<int>(j);
    }
    if (enter < 0) break;  // optimal
    double B[kMaxRows][kMaxRows], q[kMaxRows];
    for (int r = 0; r < d; ++r) {
      for (int c = 0; c < d; ++c) B[r][c] = col[basic[c]].a[r];
      q[r] = col[enter].a[r];
    }
    if (!solve(d, B, q)) return std::numeric_limits<double>::quiet_NaN();
    const double dir = at_upper[enter] ? -1.0 : 1.0;  // the entering column's move
    double t = col[enter].hi;                          // its own bound flip
    int leave = -1;
    bool leave_up = false;
    for (int r = 0; r < d; ++r) {
      const double rate = dir * q[r];  // x_B falls by rate per unit of t
      double tr = std::numeric_limits<double>::infinity();
      bool up = false;
      if (rate > kPivotTol) tr = value[basic[r]] / rate;
      else if (rate < -kPivotTol && std::isfinite(col[basic[r]].hi))
        tr = (col[basic[r]].hi - value[basic[r]]) / -rate, up = true;
      if (tr < t || (tr == t && leave >= 0 && basic[r] < basic[leave])) t = tr, leave = r, leave_up = up;
    }
    if (!std::isfinite(t)) return std::numeric_limits<double>::quiet_NaN();  // cannot happen: cost >= 0
    t = std::max(t, 0.0);
    for (int r = 0; r < d; ++r) value[basic[r]] -= t * dir * q[r];
    value[enter] += dir * t;
    if (leave < 0) {  // a bound flip
      at_upper[enter] = !at_upper[enter];
      value[enter] = at_upper[enter] ? col[enter].hi : 0.0;
      continue;
    }
    const int out = basic[leave];
    value[out] = leave_up ? col[out].hi : 0.0;
    at_upper[out] = leave_up;
    at_upper[enter] = 0;
    basic[leave] = enter;
  }
  double opt = 0.0;
  for (size_t j = k; j < nv; ++j) opt += value[j];
  return opt;
}

}  // namespace

LocalSlack local_slack(size_t rows, size_t cols, const int64_t* indptr, const int64_t* indices,
                       const double* values, const double* b, const double* hi, int block) {
  if (block < 1 || block > kMaxRows) throw std::invalid_argument("block must be 1, 2 or 3, got " + std::to_string(block));
  if (rows % static_cast<size_t>(block) != 0)
    throw std::invalid_argument("rows (" + std::to_string(rows) + ") is not a multiple of block");
  const size_t n = rows / static_cast<size_t>(block);
  // Each column's entries by disk: its first disk (side 0) and, if any, a second (side 1).
  std::vector<int64_t> count(n + 1, 0);
  std::vector<int64_t> first(cols, -1), second(cols, -1);
  for (size_t c = 0; c < cols; ++c)
    for (int64_t e = indptr[c]; e < indptr[c + 1]; ++e) {
      if (indices[e] < 0 || static_cast<size_t>(indices[e]) >= rows)
        throw std::invalid_argument("row index out of range in column " + std::to_string(c));
      const int64_t disk = indices[e] / block;
      if (first[c] < 0) first[c] = disk;
      else if (disk != first[c] && second[c] < 0) second[c] = disk;
      else if (disk != first[c] && disk != second[c])
        throw std::invalid_argument("column " + std::to_string(c) + " touches more than two disks");
    }
  for (size_t c = 0; c < cols; ++c) {
    if (first[c] >= 0) ++count[first[c] + 1];
    if (second[c] >= 0) ++count[second[c] + 1];
  }
  for (size_t d = 0; d < n; ++d) count[d + 1] += count[d];
  std::vector<int64_t> slot(count.begin(), count.end() - 1);
  std::vector<int64_t> entry_col(static_cast<size_t>(count[n])), entry_side(static_cast<size_t>(count[n]));
  for (size_t c = 0; c < cols; ++c) {
    if (first[c] >= 0) entry_col[slot[first[c]]] = static_cast<int64_t>(c), entry_side[slot[first[c]]++] = 0;
    if (second[c] >= 0) entry_col[slot[second[c]]] = static_cast<int64_t>(c), entry_side[slot[second[c]]++] = 1;
  }
  LocalSlack out;
  out.optimum.assign(n, 0.0);
  out.signed_slack.assign(rows, 0.0);
  out.x.assign(2 * cols, 0.0);
  std::vector<Column> col;
  std::vector<double> value;
  for (size_t d = 0; d < n; ++d) {
    col.clear();
    for (int64_t s = count[d]; s < count[d + 1]; ++s) {
      const int64_t c = entry_col[s];
      Column k{};
      for (int64_t e = indptr[c]; e < indptr[c + 1]; ++e)
        if (indices[e] / block == static_cast<int64_t>(d)) k.a[indices[e] % block] += values[e];
      k.hi = hi[c];
      k.cost = 0.0;
      col.push_back(k);
    }
    const size_t k = col.size();
    const double* bd = b + d * static_cast<size_t>(block);
    const double opt = disk_simplex(block, bd, col, value);
    out.optimum[d] = opt;
    if (std::isnan(opt)) {
      ++out.undecided;
      continue;
    }
    for (size_t s = 0; s < k; ++s) {
      const int64_t c = entry_col[count[d] + static_cast<int64_t>(s)];
      out.x[static_cast<size_t>(entry_side[count[d] + static_cast<int64_t>(s)]) * cols + static_cast<size_t>(c)] = value[s];
    }
    for (int r = 0; r < block; ++r)
      out.signed_slack[d * static_cast<size_t>(block) + static_cast<size_t>(r)] = value[k + 2 * r] - value[k + 2 * r + 1];
  }
  return out;
}

}  // namespace granpack
