// SPDX-License-Identifier: Apache-2.0
// Results as numpy arrays (read-only views of data a Python object owns, or arrays that take over a vector),
// and float arrays taken as arguments.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <utility>
#include <vector>

namespace rarm::python {

/// A read-only array over `values`, which `owner` keeps alive (and unchanged) for as long as the array lives.
template <typename T>
pybind11::array_t<T> readonly_view(const std::vector<T>& values, std::vector<pybind11::ssize_t> shape,
                                   pybind11::handle owner) {
  pybind11::array_t<T> array(std::move(shape), values.data(), owner);
  array.attr("setflags")(pybind11::arg("write") = false);
  return array;
}

/// An array that owns `values` from now on (no copy).
template <typename T>
pybind11::array_t<T> take_as_array(std::vector<T>&& values, std::vector<pybind11::ssize_t> shape) {
  auto owned = std::make_unique<std::vector<T>>(std::move(values));
  const T* data = owned->data();
  pybind11::capsule owner(owned.get(), [](void* p) { delete static_cast<std::vector<T>*>(p); });
  owned.release();
  return pybind11::array_t<T>(std::move(shape), data, owner);
}

/// A float32 array argument, converted (copied) when its dtype or layout differs.
using FloatArray = pybind11::array_t<float, pybind11::array::c_style | pybind11::array::forcecast>;

inline std::vector<float> to_vector(const FloatArray& array) {
  return std::vector<float>(array.data(), array.data() + array.size());
}

}  // namespace rarm::python
