// Thin binding of the frame analysis: a factor-once, solve-many Frame object. The GIL is
// released while C++ works; Ctrl-C is polled at the core's safe points (see KeepGoing).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "arrays.hpp"
#include "granpack/frame.hpp"

namespace py = pybind11;
using namespace granpack_bind;
using granpack::Frame;
using granpack::FrameModel;

namespace {

// Polls Ctrl-C for the core; after an interrupt, rethrow() raises the pending KeyboardInterrupt.
struct SignalHook {
  bool interrupted = false;
  granpack::KeepGoing hook() {
    return [this] {
      py::gil_scoped_acquire gil;
      if (PyErr_CheckSignals() != 0) interrupted = true;
      return !interrupted;
    };
  }
};

template <class F>
auto interruptible(F&& work) {
  SignalHook s;
  try {
    py::gil_scoped_release release;
    return work(s.hook());
  } catch (const granpack::Interrupted&) {
    if (s.interrupted) throw py::error_already_set();
    throw;
  }
}

FrameModel model(int64_t n_nodes, const In<double>& x, const In<double>& y, const In<int64_t>& i,
                 const In<int64_t>& j, const In<double>& nx, const In<double>& ny,
                 const In<double>& length, const In<double>& K, const In<double>& L_t,
                 const In<uint8_t>& axial_only, bool truss, const std::string& ordering,
                 bool scaling, int64_t refine) {
  if (n_nodes < 0) throw std::invalid_argument("n_nodes must be >= 0, got " + std::to_string(n_nodes));
  if (refine < 0 || refine > granpack::kMaxRefine)
    throw std::invalid_argument("refine must be in [0, " + std::to_string(granpack::kMaxRefine) +
                                "], got " + std::to_string(refine));
  FrameModel m;
  m.n_nodes = static_cast<size_t>(n_nodes);
  m.x = to_vector(x), m.y = to_vector(y), m.i = to_vector(i), m.j = to_vector(j), m.nx = to_vector(nx), m.ny = to_vector(ny);
  m.length = to_vector(length), m.K = to_vector(K), m.L_t = to_vector(L_t), m.axial_only = to_vector(axial_only);
  m.truss = truss;
  if (ordering == "amd") m.ordering = granpack::Ordering::Amd;
  else if (ordering == "disk-amd") m.ordering = granpack::Ordering::DiskAmd;
  else if (ordering == "nd") m.ordering = granpack::Ordering::NestedDissection;
  else if (ordering == "auto") m.ordering = granpack::Ordering::Auto;
  else if (ordering == "natural") m.ordering = granpack::Ordering::Natural;
  else if (ordering == "metis") m.ordering = granpack::Ordering::Metis;
  else if (ordering == "metis-dof") m.ordering = granpack::Ordering::MetisDof;
  else throw std::invalid_argument("ordering must be 'auto', 'disk-amd', 'nd', 'amd' or 'natural', got '" + ordering + "'");
  m.scaling = scaling;
  m.refine = static_cast<int>(refine);
  return m;
}

py::dict reports_dict(const std::vector<granpack::SolveReport>& r) {
  std::vector<double> a, b, c, d;
  for (const auto& x : r) a.push_back(x.residual), b.push_back(x.backward_error),
      c.push_back(x.residual_unrefined), d.push_back(x.backward_error_unrefined);
  py::dict out;
  out["residual"] = a, out["backward_error"] = b;
  out["residual_unrefined"] = c, out["backward_error_unrefined"] = d;
  return out;
}

}  // namespace

void bind_frame(py::module_& m) {
  m.attr("HAVE_METIS") = granpack::metis_available();
  m.def("hertz_mindlin", [](double G, double nu, double P, double r) {
    const auto s = granpack::hertz_mindlin(G, nu, P, r);
    return py::make_tuple(s.a, s.K, s.L_t);
  });
  m.def("prune_truss", [](int64_t n, const In<double>& x, const In<double>& y, const In<int64_t>& i,
                          const In<int64_t>& j, const In<double>& nx, const In<double>& ny) {
    const size_t e = static_cast<size_t>(i.size());
    std::vector<double> zeros(e, 0.0);
    std::vector<uint8_t> ones(e, 1);
    if (n < 0) throw std::invalid_argument("n must be >= 0, got " + std::to_string(n));
    FrameModel fm;
    fm.n_nodes = static_cast<size_t>(n), fm.x = to_vector(x), fm.y = to_vector(y), fm.i = to_vector(i), fm.j = to_vector(j);
    fm.nx = to_vector(nx), fm.ny = to_vector(ny), fm.length = zeros, fm.K = zeros, fm.L_t = zeros;
    fm.axial_only = ones, fm.truss = true;
    // Members are identified by (i, j): return the removed nodes and the kept member mask.
    FrameModel before = fm;
    const std::vector<int64_t> gone = granpack::prune_truss(fm);
    std::vector<uint8_t> dead(fm.n_nodes, 0);
    for (int64_t g : gone) dead[g] = 1;
    std::vector<uint8_t> keep(e);
    for (size_t k = 0; k < e; ++k) keep[k] = !dead[before.i[k]] && (before.j[k] < 0 || !dead[before.j[k]]);
    return py::make_tuple(gone, keep);
  });
  py::class_<Frame>(m, "Frame")
      .def(py::init([](int64_t n, const In<double>& x, const In<double>& y, const In<int64_t>& i,
                       const In<int64_t>& j, const In<double>& nx, const In<double>& ny,
                       const In<double>& length, const In<double>& K, const In<double>& L_t,
                       const In<uint8_t>& axial_only, bool truss, const std::string& ordering,
                       bool scaling, int64_t refine, bool factor) {
             FrameModel fm = model(n, x, y, i, j, nx, ny, length, K, L_t, axial_only, truss,
                                   ordering, scaling, refine);
             fm.factor = factor;
             return interruptible([&](const granpack::KeepGoing& go) { return new Frame(std::move(fm), go); });
           }),
           py::arg("n_nodes"), py::arg("x"), py::arg("y"), py::arg("i"), py::arg("j"), py::arg("nx"),
           py::arg("ny"), py::arg("length"), py::arg("K"), py::arg("L_t"), py::arg("axial_only"),
           py::arg("truss"), py::arg("ordering"), py::arg("scaling"), py::arg("refine"),
           py::arg("factor") = true)
      .def_property_readonly("dofs", &Frame::dofs)
      .def_property_readonly("pivot_ratio", &Frame::pivot_ratio)
      .def_property_readonly("worst_pivot_disk", &Frame::worst_pivot_node)
      .def_property_readonly("factor_nonzeros", &Frame::factor_nonzeros)
      .def_property_readonly("norm_inf", &Frame::norm_inf)
      .def_property_readonly("factor_flops", &Frame::factor_flops)
      .def_property_readonly("order_time", [](const Frame& f) { return f.t_order; })
      .def_property_readonly("timings", [](const Frame& f) {
        py::dict d;
        d["assemble"] = f.t_assemble, d["analyse"] = f.t_analyse, d["factorise"] = f.t_factor;
        return d;
      })
      .def("solve", [](const Frame& f, const Eigen::MatrixXd& loads) {
        std::vector<granpack::SolveReport> rep;
        Eigen::MatrixXd u = interruptible([&](const granpack::KeepGoing& go) { return f.solve(loads, &rep, go); });
        return py::make_tuple(u, reports_dict(rep));
      }, "Displacements for each column of loads (dofs x cases).")
      .def("forces", [](const Frame& f, const Eigen::VectorXd& u) {
        granpack::MemberForces mf;
        {
          py::gil_scoped_release release;
          mf = f.forces(u);
        }
        py::dict d;
        d["N"] = mf.N, d["V"] = mf.V, d["M_i"] = mf.M_i, d["M_j"] = mf.M_j, d["reactions"] = mf.reactions;
        return d;
      })
      .def("solve_cg", [](const Frame& f, const Eigen::VectorXd& loads, double tol, int max_iter,
                          bool ichol) {
        Frame::Iterative it;
        {
          py::gil_scoped_release release;
          it = f.solve_cg(loads, tol, max_iter, ichol);
        }
        return py::make_tuple(it.u, it.iterations, it.reported_error);
      }, py::arg("loads"), py::arg("tol"), py::arg("max_iter"), py::arg("incomplete_cholesky"),
         "Preconditioned CG on the same matrix (for comparison): (u, iterations, reported error).")
      .def("upper_csr", [](const Frame& f) {
        // The upper triangle in natural order as CSR arrays (indptr, indices, data), for a
        // symmetric solver outside the core.
        Eigen::SparseMatrix<double, Eigen::RowMajor, int> U;
        {
          py::gil_scoped_release release;
          U = f.upper_stiffness();
        }
        const Eigen::Index rows = U.rows(), nnz = U.nonZeros();
        py::array_t<int32_t> indptr(rows + 1), indices(nnz);
        py::array_t<double> data(nnz);
        std::copy(U.outerIndexPtr(), U.outerIndexPtr() + rows + 1, indptr.mutable_data());
        std::copy(U.innerIndexPtr(), U.innerIndexPtr() + nnz, indices.mutable_data());
        std::copy(U.valuePtr(), U.valuePtr() + nnz, data.mutable_data());
        return py::make_tuple(indptr, indices, data);
      })
      .def_property_readonly("factored", &Frame::factored)
      .def("stiffness_coo", [](const Frame& f) {
        // The assembled matrix in natural order (node-major dofs), as COO triplets.
        const Eigen::SparseMatrix<double> K = f.stiffness();
        std::vector<int64_t> r, c;
        std::vector<double> v;
        for (Eigen::Index k = 0; k < K.outerSize(); ++k)
          for (Eigen::SparseMatrix<double>::InnerIterator it(K, k); it; ++it)
            r.push_back(it.row()), c.push_back(it.col()), v.push_back(it.value());
        return py::make_tuple(r, c, v);
      });
}
