// Each disk on its own (SPEC 7.1): the slack LP restricted to one disk's equations, with every
// force on it free within its cone. It is a relaxation of the whole LP (the other disks'
// equations are dropped), so a disk that cannot balance on its own proves the packing unstable,
// and the sum of the disks' own least slacks is a lower bound on the whole LP's optimum.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace granpack {

struct LocalSlack {
  std::vector<double> optimum;  // per disk: its least sum |s| (in the units of b)
  std::vector<double> signed_slack;  // per row: s+ - s- at that optimum
  std::vector<double> x;        // per column and side: the forces on the column's first disk
                                // (x[c]) and on its second (x[cols + c]; 0 if it has none)
  int64_t undecided = 0;        // disks whose small LP failed (a singular basis): optimum NaN
};

// A: rows x cols in compressed-column form, rows in consecutive groups of `block` per disk.
// Each disk's problem: min sum_r |s_r| over its rows, A_d x_d + s = b_d, 0 <= x_d <= hi (hi may
// be +inf), where x_d are the columns with an entry in the disk's rows (a column touching two
// disks enters each with its own copy). Solved by a dense bounded-variable simplex with
// Bland's rule, started from the slack basis.
LocalSlack local_slack(size_t rows, size_t cols, const int64_t* indptr, const int64_t* indices,
                       const double* values, const double* b, const double* hi, int block);

}  // namespace granpack
