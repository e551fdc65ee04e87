// Thin binding of the settling fall: NumPy in and out, GIL released, Ctrl-C checked every few
// thousand disks.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>

#include "arrays.hpp"
#include "granpack/settle.hpp"

namespace py = pybind11;
using namespace granpack_bind;

namespace {

// An optional per-disk direction (-1, 0, +1), one per disk of `order`; empty when None.
In<int8_t> directions(const char* name, const py::object& arg, py::ssize_t n) {
  In<int8_t> dirs;
  if (arg.is_none()) return dirs;
  const std::string nm(name);
  const auto raw = py::array::ensure(arg);
  if (!raw || raw.ndim() != 1 || raw.size() != n)
    throw std::invalid_argument(nm + " must be a 1-D array of the same length as order (" +
                                std::to_string(n) + ")");
  const char kind = raw.dtype().kind();
  if (kind != 'i' && kind != 'u' && kind != 'b')
    throw std::invalid_argument(nm + " must hold integers -1, 0 or +1, got dtype kind '" + kind + "'");
  // Range-checked before narrowing to int8, so that 257 is not read as 1.
  const In<int64_t> wide = In<int64_t>::ensure(raw);
  for (py::ssize_t q = 0; q < wide.size(); ++q)
    if (wide.data()[q] < -1 || wide.data()[q] > 1)
      throw std::invalid_argument(nm + "[" + std::to_string(q) + "] = " +
                                  std::to_string(wide.data()[q]) + " must be -1, 0 or +1");
  return In<int8_t>::ensure(raw);
}

py::tuple refall(const In<double>& centers, const In<double>& radii, const In<int8_t>& stop,
                 const In<int64_t>& supports, double width, double theta, double cohesion,
                 double gs, bool walls, const In<int64_t>& order, const In<uint8_t>& frictionless,
                 const py::object& progress, const py::object& slide,
                 const py::object& pivot, bool periodic) {
  if (order.size() != frictionless.size())
    throw std::invalid_argument("order and frictionless must have the same length");
  const In<int8_t> dirs = directions("slide", slide, order.size());
  const In<int8_t> turns = directions("pivot", pivot, order.size());
  granpack::PackingArrays p = packing_arrays(centers, radii, stop, supports);
  const granpack::DepositionParams params{width, theta, cohesion, gs, walls, periodic};
  ProgressHook hook(progress);
  granpack::RefallResult res;
  {
    py::gil_scoped_release release;
    res = granpack::refall(params, p, order.data(), static_cast<size_t>(order.size()),
                           frictionless.data(), std::ref(hook),
                           slide.is_none() ? nullptr : dirs.data(),
                           pivot.is_none() ? nullptr : turns.data());
  }
  hook.check();
  const auto n = static_cast<py::ssize_t>(p.size());
  return py::make_tuple(adopt(std::move(res.centres), {n, 2}), adopt(std::move(res.stop), {n}),
                        adopt(std::move(res.supports), {n, 2}));
}

}  // namespace

void bind_settle(py::module_& m) {
  m.def("refall", &refall, py::arg("centers"), py::arg("radii"), py::arg("stop"),
        py::arg("supports"), py::arg("width"), py::arg("theta"), py::arg("cohesion"),
        py::arg("gs"), py::arg("walls"), py::arg("order"), py::arg("frictionless"),
        py::arg("progress") = py::none(), py::arg("slide") = py::none(),
        py::arg("pivot") = py::none(), py::arg("periodic") = false,
        "Re-place the disks `order` in that order, each falling from its current centre with "
        "all others fixed; slide (-1, 0, +1 per disk of `order`, optional): a floor disk first "
        "slides along the floor that way; pivot (the same, optional): a disk pivots over its disk "
        "support on that side (granpack/settle.hpp); returns (centers, stop codes, "
        "supports).");
}
