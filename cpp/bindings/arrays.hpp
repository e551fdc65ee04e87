// NumPy <-> std::vector helpers shared by the binding files.
#pragma once
#include <pybind11/numpy.h>

#include <algorithm>
#include <cstddef>
#include <functional>
#include <vector>

#include "granpack/deposition.hpp"

namespace granpack_bind {

namespace py = pybind11;

// An input array converted (only if needed) to C order and the given dtype.
template <class T>
using In = py::array_t<T, py::array::c_style | py::array::forcecast>;

template <class T>
std::vector<T> to_vector(const In<T>& a) {
  return {a.data(), a.data() + a.size()};
}

template <class T>
py::array_t<T> to_numpy(const std::vector<T>& v) {
  py::array_t<T> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

// A NumPy array that owns a moved-in std::vector (no copy).
template <class T>
py::array_t<T> adopt(std::vector<T>&& v, std::vector<py::ssize_t> shape) {
  auto* owned = new std::vector<T>(std::move(v));
  py::capsule free_it(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(shape, owned->data(), free_it);
}

// A packing handed in from Python (centres (N, 2), radii, stop codes, supports (N, 2)), copied
// into the engine's layout; the engine checks the values itself.
inline granpack::PackingArrays packing_arrays(const In<double>& centers, const In<double>& radii,
                                              const In<int8_t>& stop, const In<int64_t>& supports) {
  granpack::PackingArrays p;
  p.centres = to_vector(centers);
  p.radii = to_vector(radii);
  p.stop = to_vector(stop);
  p.supports = to_vector(supports);
  return p;
}

// The progress hook of a long call that runs with the GIL released: it takes the GIL to see
// Ctrl-C (then the call stops, and the caller rethrows with check()) and to report progress.
class ProgressHook {
 public:
  explicit ProgressHook(const py::object& progress) : progress_(progress) {}
  bool operator()(std::size_t done) {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) {
      interrupted_ = true;
      return false;
    }
    if (!progress_.is_none()) progress_(done);
    return true;
  }
  void check() const {  // with the GIL held, after the call
    if (interrupted_) throw py::error_already_set();
  }

 private:
  const py::object& progress_;
  bool interrupted_ = false;
};

}  // namespace granpack_bind
