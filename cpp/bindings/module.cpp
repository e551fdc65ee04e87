// The private extension module granpack._core: one bind_<part> per part of the C++ core.
#include <pybind11/pybind11.h>

namespace py = pybind11;

void bind_deposition(py::module_& m);
void bind_contacts(py::module_& m);
void bind_frame(py::module_& m);
void bind_settle(py::module_& m);
void bind_dynamics(py::module_& m);
void bind_certify(py::module_& m);
void bind_measure(py::module_& m);

PYBIND11_MODULE(_core, m) {
  m.doc() = "granpack's compiled core (private: use the granpack package)";
  bind_deposition(m);
  bind_contacts(m);
  bind_frame(m);
  bind_settle(m);
  bind_dynamics(m);
  bind_certify(m);
  bind_measure(m);
}
