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

// Contacts with gap <= touch_tolerance(r_i + r_j, scale, rel_tol) (disk pairs) or
// touch_tolerance(r_i, scale, rel_tol) (floor, walls), scale being the packing's scene_extent:
// the rule deposition's ties are kept within (limits.hpp), so with rel_tol = kTouchRel every
// support a disk recorded is a contact. Ordered by i, then boundaries (floor, left, right)
// before disks, then j. Inputs outside the numerical limits are std::invalid_argument.
// periodic: x has period width (centres in [0, width), radii below width / 4); a pair across
// the seam is found under the minimum image, its normal and gap from the nearest image of j.
ContactList find_contacts(const double* centres, const double* radii, size_t n, double width,
                          bool walls, double rel_tol, bool periodic = false);

}  // namespace granpack
