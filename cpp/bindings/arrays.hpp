// NumPy <-> std::vector helpers shared by the binding files.
#pragma once
#include <pybind11/numpy.h>

#include <algorithm>
#include <vector>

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

}  // namespace granpack_bind
