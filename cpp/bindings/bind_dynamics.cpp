// Thin binding of the contact dynamics: NumPy in and out, GIL released, Ctrl-C checked about
// every 0.2 s.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "arrays.hpp"
#include "granpack/dynamics.hpp"

namespace py = pybind11;
using namespace granpack_bind;

namespace {

granpack::DynamicsParams params_of(double width, double theta, double cohesion, double gs,
                                   bool walls, bool rotation_free, double dt, int max_sweeps,
                                   double sweep_tol, double skin, double relax = 0.2,
                                   bool quench = false) {
  granpack::DynamicsParams p;
  p.width = width, p.theta = theta, p.cohesion = cohesion, p.gs = gs, p.walls = walls;
  p.rotation_free = rotation_free, p.dt = dt, p.max_sweeps = max_sweeps;
  p.sweep_tol = sweep_tol, p.skin = skin, p.overlap_relax = relax, p.quench = quench;
  return p;
}

// run_dynamics(...) -> (centres, velocities, ci, cj, pn, pt, report dict)
py::tuple run_dynamics(const In<double>& centres, const In<double>& vel, const In<double>& radii,
                       const In<int64_t>& ci, const In<int64_t>& cj, const In<double>& pn,
                       const In<double>& pt, double width, double theta, double cohesion,
                       double gs, bool walls, bool rotation_free, double dt, int max_sweeps,
                       double sweep_tol, double skin, int64_t max_steps, double rest_speed,
                       const py::object& progress, double relax, bool quench) {
  const auto n = static_cast<size_t>(radii.size());
  if (static_cast<size_t>(centres.size()) != 2 * n || static_cast<size_t>(vel.size()) != 3 * n)
    throw std::invalid_argument("centres must be (N, 2) and velocities (N, 3) for N radii");
  granpack::DynamicsState st;
  st.centres = to_vector(centres);
  st.vel = to_vector(vel);
  st.ci = to_vector(ci), st.cj = to_vector(cj), st.pn = to_vector(pn), st.pt = to_vector(pt);
  const auto p = params_of(width, theta, cohesion, gs, walls, rotation_free, dt, max_sweeps,
                           sweep_tol, skin, relax, quench);
  ProgressHook hook(progress);
  granpack::DynamicsReport rep;
  {
    py::gil_scoped_release release;
    rep = granpack::run_dynamics(p, radii.data(), n, st, max_steps, rest_speed, std::ref(hook));
  }
  hook.check();
  py::dict r;
  r["steps"] = rep.steps, r["vmax"] = rep.vmax, r["kinetic"] = rep.kinetic;
  r["imbalance"] = rep.imbalance, r["at_rest"] = rep.at_rest, r["sweeps"] = rep.sweeps;
  r["rebuilds"] = rep.rebuilds;
  const auto nn = static_cast<py::ssize_t>(n);
  return py::make_tuple(adopt(std::move(st.centres), {nn, 2}), adopt(std::move(st.vel), {nn, 3}),
                        to_numpy(st.ci), to_numpy(st.cj), to_numpy(st.pn), to_numpy(st.pt), r);
}

}  // namespace

void bind_dynamics(py::module_& m) {
  m.def("run_dynamics", &run_dynamics, py::arg("centres"), py::arg("velocities"), py::arg("radii"),
        py::arg("ci"), py::arg("cj"), py::arg("pn"), py::arg("pt"), py::arg("width"),
        py::arg("theta"), py::arg("cohesion"), py::arg("gs"), py::arg("walls"),
        py::arg("rotation_free"), py::arg("dt"), py::arg("max_sweeps"), py::arg("sweep_tol"),
        py::arg("skin"), py::arg("max_steps"), py::arg("rest_speed"),
        py::arg("progress") = py::none(), py::arg("relax") = 0.2, py::arg("quench") = false,
        "Moreau-Jean contact dynamics (granpack/dynamics.hpp): returns (centres, velocities, "
        "ci, cj, pn, pt, report).");
}
