// Thin binding of contact detection.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "arrays.hpp"
#include "granpack/contacts.hpp"

namespace py = pybind11;
using namespace granpack_bind;

namespace {

py::tuple find_contacts(const In<double>& centres, const In<double>& radii, double width, bool walls,
                        double rel_tol, bool periodic) {
  if (centres.size() != 2 * radii.size()) throw std::invalid_argument("centres must be (N, 2) for N radii");
  granpack::ContactList c;
  {
    py::gil_scoped_release release;
    c = granpack::find_contacts(centres.data(), radii.data(), static_cast<size_t>(radii.size()), width,
                                walls, rel_tol, periodic);
  }
  return py::make_tuple(to_numpy(c.i), to_numpy(c.j), to_numpy(c.nx), to_numpy(c.ny), to_numpy(c.gap));
}

}  // namespace

void bind_contacts(py::module_& m) {
  m.def("find_contacts", &find_contacts, py::arg("centres"), py::arg("radii"), py::arg("width"),
        py::arg("walls"), py::arg("rel_tol"), py::arg("periodic") = false, "Contacts of a packing: (i, j, nx, ny, gap).");
}
