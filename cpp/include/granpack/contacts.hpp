// Contact detection on a finished packing (SPEC section 4): every touching disk pair and every
// disk-floor and disk-wall contact, found with the spatial index.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace granpack {

struct ContactList {
  std::vector<int64_t> i;     // a disk
  std::vector<int64_t> j;     // a later disk (j > i), or kFloor / kLeftWall / kRightWall
  std::vector<double> nx, ny; // unit normal from disk i towards j (or into the floor/wall)
  std::vector<double> gap;    // surface gap (negative: overlap)
  size_t size() const { return i.size(); }
};

// Contacts with gap <= rel_tol * (r_i + r_j) (disk pairs) or <= rel_tol * r_i (floor, walls),
// ordered by i, then boundaries (floor, left, right) before disks, then j.
ContactList find_contacts(const double* centres, const double* radii, size_t n, double width,
                          bool walls, double rel_tol);

}  // namespace granpack
