// Thin binding of the measurements that loop over disks or contacts.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <stdexcept>

#include "arrays.hpp"
#include "granpack/measure.hpp"

namespace py = pybind11;
using namespace granpack_bind;

namespace {

py::tuple first_hits(const In<double>& across, const In<double>& along, const In<double>& radii,
                     double sign, double lo, double h, int64_t n_rays) {
  if (across.size() != radii.size() || along.size() != radii.size())
    throw std::invalid_argument("across, along and radii must have one entry per disk");
  granpack::RayHits hits;
  {
    py::gil_scoped_release release;
    hits = granpack::first_hits(across.data(), along.data(), radii.data(),
                                static_cast<size_t>(radii.size()), sign, lo, h, n_rays);
  }
  const auto rays = static_cast<py::ssize_t>(hits.hit.size());
  return py::make_tuple(adopt(std::move(hits.hit), {rays}), adopt(std::move(hits.reach), {rays}));
}

py::array_t<bool> rattlers(int64_t n, const In<int64_t>& i, const In<int64_t>& j) {
  if (n < 0) throw std::invalid_argument("n must be >= 0");
  if (i.size() != j.size()) throw std::invalid_argument("i and j must have one entry per contact");
  std::vector<uint8_t> gone;
  {
    py::gil_scoped_release release;
    gone = granpack::rattlers(static_cast<size_t>(n), i.data(), j.data(), static_cast<size_t>(i.size()));
  }
  py::array_t<bool> out(static_cast<py::ssize_t>(gone.size()));
  std::copy(gone.begin(), gone.end(), out.mutable_data());
  return out;
}

}  // namespace

void bind_measure(py::module_& m) {
  m.def("first_hits", &first_hits, py::arg("across"), py::arg("along"), py::arg("radii"), py::arg("sign"),
        py::arg("lo"), py::arg("h"), py::arg("n_rays"),
        "The first disk each ray meets and its reach: (hit, reach).");
  m.def("rattlers", &rattlers, py::arg("n"), py::arg("i"), py::arg("j"),
        "Rattler flags of a contact network (j < 0: a boundary).");
}
