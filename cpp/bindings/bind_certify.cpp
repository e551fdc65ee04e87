// Thin binding of the certificate's solves (granpack/certify.hpp, feasibility.hpp) and of
// the disks' own slack LPs (granpack/local_check.hpp), GIL released.
#include <exception>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "arrays.hpp"
#include "granpack/certify.hpp"
#include "granpack/feasibility.hpp"
#include "granpack/local_check.hpp"

namespace py = pybind11;
using namespace granpack_bind;

namespace {

py::tuple place_on_supports(const In<double>& centres, const In<double>& radii, double width,
                            bool walls, const In<int64_t>& ci, const In<int64_t>& cj,
                            const In<double>& N, double max_move) {
  const auto n = static_cast<size_t>(radii.size());
  if (static_cast<size_t>(centres.size()) != 2 * n) throw std::invalid_argument("centres must be (N, 2)");
  if (ci.size() != cj.size() || ci.size() != N.size())
    throw std::invalid_argument("ci, cj and N must have the same length");
  std::vector<double> c = to_vector(centres);
  granpack::PlaceReport rep;
  {
    py::gil_scoped_release release;
    rep = granpack::place_on_supports(c.data(), radii.data(), n, width, walls, ci.data(), cj.data(),
                                      N.data(), static_cast<size_t>(ci.size()), max_move);
  }
  py::dict report;
  report["touching"] = rep.touching;
  report["fallback"] = rep.fallback;
  report["failed"] = rep.failed;
  report["max_move"] = rep.max_move;
  return py::make_tuple(adopt(std::move(c), {static_cast<py::ssize_t>(n), 2}), report);
}

py::tuple close_gaps(const In<double>& centres, const In<double>& radii, double width,
                     const In<int64_t>& ci, const In<int64_t>& cj, int max_iter,
                     double damping) {
  const auto n = static_cast<size_t>(radii.size());
  if (static_cast<size_t>(centres.size()) != 2 * n) throw std::invalid_argument("centres must be (N, 2)");
  if (ci.size() != cj.size()) throw std::invalid_argument("ci and cj must have the same length");
  std::vector<double> c = to_vector(centres);
  granpack::CloseReport rep;
  std::vector<double> push(static_cast<size_t>(ci.size()));
  {
    py::gil_scoped_release release;
    rep = granpack::close_gaps(c.data(), radii.data(), n, width, ci.data(), cj.data(),
                               static_cast<size_t>(ci.size()), max_iter, damping, push.data());
  }
  return py::make_tuple(adopt(std::move(c), {static_cast<py::ssize_t>(n), 2}), rep.worst_gap,
                        rep.iterations, to_numpy(push));
}

py::tuple project_forces(const In<double>& radii, const In<double>& weight, const In<double>& loads,
                         bool rotation_free, double mu, double cohesion, const In<int64_t>& ci,
                         const In<int64_t>& cj, const In<double>& nx, const In<double>& ny,
                         const In<double>& N0, const In<double>& T0, int max_iter, double tol,
                         bool far) {
  const auto n = static_cast<size_t>(radii.size());
  const auto m = static_cast<size_t>(ci.size());
  if (static_cast<size_t>(weight.size()) != n || static_cast<size_t>(loads.size()) != 3 * n)
    throw std::invalid_argument("weight must be (N,) and loads (N, 3)");
  if (static_cast<size_t>(cj.size()) != m || static_cast<size_t>(nx.size()) != m ||
      static_cast<size_t>(ny.size()) != m || static_cast<size_t>(N0.size()) != m ||
      static_cast<size_t>(T0.size()) != m)
    throw std::invalid_argument("contact arrays must have the same length");
  std::vector<double> N = to_vector(N0), T = to_vector(T0);
  granpack::ProjectReport rep;
  {
    py::gil_scoped_release release;
    rep = granpack::project_forces(radii.data(), weight.data(), n, loads.data(), rotation_free, mu,
                                   cohesion, ci.data(), cj.data(), nx.data(), ny.data(), m,
                                   N.data(), T.data(), max_iter, tol, far);
  }
  return py::make_tuple(to_numpy(N), to_numpy(T), rep.worst, rep.iterations);
}

py::tuple find_feasible(const In<int64_t>& indptr, const In<int64_t>& indices,
                        const In<double>& values, int64_t rows, const In<double>& b,
                        const In<double>& lo, const In<double>& hi, int max_iter, double tol,
                        double relax, int patience, int memory, const py::object& accept,
                        int first_offer, int block) {
  const auto cols = static_cast<size_t>(lo.size());
  if (rows < 0 || static_cast<size_t>(b.size()) != static_cast<size_t>(rows))
    throw std::invalid_argument("b must have one entry per row");
  if (static_cast<size_t>(hi.size()) != cols || static_cast<size_t>(indptr.size()) != cols + 1)
    throw std::invalid_argument("lo, hi and indptr must match the columns");
  if (indices.size() != values.size() || indptr.data()[cols] != indices.size())
    throw std::invalid_argument("indices and values must hold indptr[-1] entries");
  std::vector<double> x(cols);
  std::exception_ptr raised;  // what the Python offer raised, re-thrown with the GIL held
  const py::object none = py::none();
  ProgressHook hook(none);
  granpack::FeasibilityReport rep;
  std::function<bool(const double*, double)> offer;
  if (!accept.is_none())
    offer = [&](const double* point, double residual) {
      py::gil_scoped_acquire gil;
      try {
        py::array_t<double> a(static_cast<py::ssize_t>(cols));
        std::copy(point, point + cols, a.mutable_data());
        return accept(a, residual).cast<bool>();
      } catch (...) {
        raised = std::current_exception();
        return true;
      }
    };
  {
    py::gil_scoped_release release;
    rep = granpack::find_feasible(static_cast<size_t>(rows), cols, indptr.data(), indices.data(),
                                  values.data(), b.data(), lo.data(), hi.data(), x.data(),
                                  max_iter, tol, relax, patience, memory,
                                  [&hook] { return !hook(0); }, offer, first_offer, block);
  }
  if (raised) std::rethrow_exception(raised);
  hook.check();
  static const char* names[] = {"converged", "stalled", "max_iter", "interrupted", "singular",
                                "accepted"};
  py::dict report;
  report["status"] = names[static_cast<int>(rep.status)];
  report["iterations"] = rep.iterations;
  report["accelerated"] = rep.accelerated;
  report["residual"] = rep.residual;
  report["history"] = to_numpy(rep.history);
  report["factor_s"] = rep.factor_seconds;
  report["iterate_s"] = rep.iterate_seconds;
  return py::make_tuple(to_numpy(x), report);
}

py::tuple local_slack(const In<int64_t>& indptr, const In<int64_t>& indices, const In<double>& values,
                      int64_t rows, const In<double>& b, const In<double>& hi, int block) {
  const auto cols = static_cast<size_t>(indptr.size() - 1);
  if (indptr.size() < 1 || rows < 0 || b.size() != rows || static_cast<size_t>(hi.size()) != cols ||
      indices.size() != values.size() || indptr.data()[cols] != indices.size())
    throw std::invalid_argument("local_slack: inconsistent matrix, b or hi");
  granpack::LocalSlack out;
  {
    py::gil_scoped_release release;
    out = granpack::local_slack(static_cast<size_t>(rows), cols, indptr.data(), indices.data(),
                                values.data(), b.data(), hi.data(), block);
  }
  return py::make_tuple(to_numpy(out.optimum), to_numpy(out.signed_slack), to_numpy(out.x),
                        out.undecided);
}

}  // namespace

void bind_certify(py::module_& m) {
  m.def("local_slack", &local_slack, py::arg("indptr"), py::arg("indices"), py::arg("values"),
        py::arg("rows"), py::arg("b"), py::arg("hi"), py::arg("block"),
        "Each disk's own least slack (granpack/local_check.hpp): returns (optimum per disk, "
        "signed slack per row, x on each column's first and second disk, undecided).");
  m.def("find_feasible", &find_feasible, py::arg("indptr"), py::arg("indices"), py::arg("values"),
        py::arg("rows"), py::arg("b"), py::arg("lo"), py::arg("hi"), py::arg("max_iter"),
        py::arg("tol"), py::arg("relax"), py::arg("patience"), py::arg("memory") = 0,
        py::arg("accept") = py::none(), py::arg("first_offer") = 25, py::arg("block") = 1,
        "Douglas-Rachford splitting for a point of {A x = b, lo <= x <= hi} "
        "(granpack/feasibility.hpp): returns (x, report).");
  m.def("place_on_supports", &place_on_supports, py::arg("centres"), py::arg("radii"),
        py::arg("width"), py::arg("walls"), py::arg("ci"), py::arg("cj"), py::arg("N"),
        py::arg("max_move") = 0.05,
        "Put every disk exactly on its load-bearing supports, lowest first: returns (centres, "
        "report).");
  m.def("close_gaps", &close_gaps, py::arg("centres"), py::arg("radii"), py::arg("width"),
        py::arg("ci"), py::arg("cj"), py::arg("max_iter") = 8, py::arg("damping") = 1e-10,
        "Close the listed contacts' gaps with the least motion: returns (centres, worst gap, "
        "iterations, push per contact).");
  m.def("project_forces", &project_forces, py::arg("radii"), py::arg("weight"), py::arg("loads"),
        py::arg("rotation_free"), py::arg("mu"), py::arg("cohesion"), py::arg("ci"), py::arg("cj"),
        py::arg("nx"), py::arg("ny"), py::arg("N"), py::arg("T"), py::arg("max_iter") = 8,
        py::arg("tol") = 1e-12, py::arg("far") = false,
        "Correct contact forces onto equilibrium inside their cones: returns (N, T, worst "
        "residual over weight, iterations); far: from a point far off (larger steps).");
}
