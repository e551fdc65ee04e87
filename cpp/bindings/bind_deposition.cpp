// Thin binding of the deposition engine: NumPy arrays in and out (outputs handed over without a
// copy), GIL released while it runs, Ctrl-C checked every few thousand disks.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "granpack/deposition.hpp"

namespace py = pybind11;

namespace {

template <class T>
using In = py::array_t<T, py::array::c_style | py::array::forcecast>;

template <class T>
std::vector<T> copy_of(const In<T>& a) {
  return {a.data(), a.data() + a.size()};
}

// A NumPy array that owns a moved-in std::vector.
template <class T>
py::array_t<T> adopt(std::vector<T>&& v, std::vector<py::ssize_t> shape) {
  auto* owned = new std::vector<T>(std::move(v));
  py::capsule free_it(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(shape, owned->data(), free_it);
}

py::tuple deposit(const In<double>& radii, const In<double>& x_drop, double width, double theta,
                  double cohesion, double gs, bool walls, const In<double>& onto_radii,
                  const In<double>& onto_centers, const In<int8_t>& onto_stop,
                  const In<int64_t>& onto_supports, const py::object& progress) {
  if (radii.size() != x_drop.size())
    throw std::invalid_argument("radii and x_drop must have the same length");
  granpack::PackingArrays onto;
  onto.radii = copy_of(onto_radii);
  onto.centres = copy_of(onto_centers);
  onto.stop = copy_of(onto_stop);
  onto.supports = copy_of(onto_supports);
  const granpack::DepositionParams params{width, theta, cohesion, gs, walls};
  bool interrupted = false;
  auto hook = [&](size_t done) {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) {
      interrupted = true;
      return false;
    }
    if (!progress.is_none()) progress(done);
    return true;
  };
  granpack::DepositionResult res;
  {
    py::gil_scoped_release release;
    res = granpack::deposit(params, radii.data(), x_drop.data(), static_cast<size_t>(radii.size()),
                            onto, hook);
  }
  if (interrupted) throw py::error_already_set();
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
  m.attr("TIE_TOLERANCE") = granpack::kTieTolerance;
  m.def("deposit", &deposit, py::arg("radii"), py::arg("x_drop"), py::arg("width"),
        py::arg("theta"), py::arg("cohesion"), py::arg("gs"), py::arg("walls"),
        py::arg("onto_radii"), py::arg("onto_centers"), py::arg("onto_stop"),
        py::arg("onto_supports"), py::arg("progress") = py::none(),
        "Deposit disks in order onto the given disks; returns (centers, radii, stop codes, "
        "supports, completed).");
}
