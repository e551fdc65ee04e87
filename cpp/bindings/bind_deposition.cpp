// Thin binding of the deposition engine: NumPy arrays in and out (outputs handed over without a
// copy), GIL released while it runs, Ctrl-C checked every few thousand disks.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "arrays.hpp"
#include "granpack/deposition.hpp"

namespace py = pybind11;
using namespace granpack_bind;

namespace {

py::tuple deposit(const In<double>& radii, const In<double>& x_drop, double width, double theta,
                  double cohesion, double gs, bool walls, const In<double>& onto_radii,
                  const In<double>& onto_centers, const In<int8_t>& onto_stop,
                  const In<int64_t>& onto_supports, const py::object& progress, bool periodic) {
  if (radii.size() != x_drop.size())
    throw std::invalid_argument("radii and x_drop must have the same length");
  const granpack::PackingArrays onto = packing_arrays(onto_centers, onto_radii, onto_stop, onto_supports);
  const granpack::DepositionParams params{width, theta, cohesion, gs, walls, periodic};
  ProgressHook hook(progress);
  granpack::DepositionResult res;
  {
    py::gil_scoped_release release;
    res = granpack::deposit(params, radii.data(), x_drop.data(), static_cast<size_t>(radii.size()),
                            onto, std::ref(hook));
  }
  hook.check();
  granpack::PackingArrays& a = res.arrays;
  const auto n = static_cast<py::ssize_t>(a.size());
  return py::make_tuple(adopt(std::move(a.centres), {n, 2}), adopt(std::move(a.radii), {n}),
                        adopt(std::move(a.stop), {n}), adopt(std::move(a.supports), {n, 2}),
                        res.completed);
}

}  // namespace

void bind_deposition(py::module_& m) {
  m.attr("FLOOR") = granpack::kFloor;
  m.attr("LEFT_WALL") = granpack::kLeftWall;
  m.attr("RIGHT_WALL") = granpack::kRightWall;
  m.attr("NO_SUPPORT") = granpack::kNoSupport;
  m.attr("CONTACT_TOLERANCE") = granpack::kTouchRel;
  m.attr("CONTACT_ULPS") = granpack::kTouchUlps;
  m.attr("LENGTH_MIN") = granpack::kLengthMin;
  m.attr("LENGTH_MAX") = granpack::kLengthMax;
  m.attr("RESOLUTION") = granpack::kResolution;
  m.def("deposit", &deposit, py::arg("radii"), py::arg("x_drop"), py::arg("width"),
        py::arg("theta"), py::arg("cohesion"), py::arg("gs"), py::arg("walls"),
        py::arg("onto_radii"), py::arg("onto_centers"), py::arg("onto_stop"),
        py::arg("onto_supports"), py::arg("progress") = py::none(), py::arg("periodic") = false,
        "Deposit disks in order onto the given disks; returns (centers, radii, stop codes, "
        "supports, completed).");
}
