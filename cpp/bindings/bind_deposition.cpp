// Thin binding of the deposition engine: NumPy arrays in and out, GIL released while it runs.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "granpack/deposition.hpp"

namespace py = pybind11;
using granpack::Placement;

namespace {

using Doubles = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Ints = py::array_t<int64_t, py::array::c_style | py::array::forcecast>;
using Codes = py::array_t<int8_t, py::array::c_style | py::array::forcecast>;

std::vector<double> to_vector(const Doubles& a) { return {a.data(), a.data() + a.size()}; }

py::tuple deposit(const Doubles& radii, const Doubles& x_drop, double width, double theta,
                  double cohesion, double gs, bool walls, const Doubles& onto_radii,
                  const Doubles& onto_centers, const Codes& onto_stop, const Ints& onto_supports,
                  const py::object& progress) {
  const size_t m = static_cast<size_t>(onto_radii.size());
  if (static_cast<size_t>(onto_centers.size()) != 2 * m || static_cast<size_t>(onto_stop.size()) != m ||
      static_cast<size_t>(onto_supports.size()) != 2 * m)
    throw std::invalid_argument("onto arrays have inconsistent lengths");
  std::vector<Placement> onto(m);
  for (size_t i = 0; i < m; ++i) {
    onto[i].centre = {onto_centers.data()[2 * i], onto_centers.data()[2 * i + 1]};
    onto[i].stop = static_cast<granpack::Stop>(onto_stop.data()[i]);
    onto[i].support[0] = onto_supports.data()[2 * i];
    onto[i].support[1] = onto_supports.data()[2 * i + 1];
  }
  const granpack::DepositionParams params{width, theta, cohesion, gs, walls};
  const std::vector<double> r = to_vector(radii), x = to_vector(x_drop), ro = to_vector(onto_radii);
  bool interrupted = false;
  // Called every few thousand disks: Ctrl-C and the caller's progress report.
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
    res = granpack::deposit(params, r, x, ro, onto, hook);
  }
  if (interrupted) throw py::error_already_set();
  const py::ssize_t n = static_cast<py::ssize_t>(res.placements.size());
  py::array_t<double> centers({n, py::ssize_t(2)});
  py::array_t<int8_t> stop(n);
  py::array_t<int64_t> supports({n, py::ssize_t(2)});
  auto c = centers.mutable_unchecked<2>();
  auto st = stop.mutable_unchecked<1>();
  auto sp = supports.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i) {
    const Placement& p = res.placements[static_cast<size_t>(i)];
    c(i, 0) = p.centre.x;
    c(i, 1) = p.centre.y;
    st(i) = static_cast<int8_t>(p.stop);
    sp(i, 0) = p.support[0];
    sp(i, 1) = p.support[1];
  }
  return py::make_tuple(centers, stop, supports, res.completed);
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
        "Deposit disks in order; returns (centers, stop codes, supports, completed).");
}
