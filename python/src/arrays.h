// SPDX-License-Identifier: Apache-2.0
// Results as numpy arrays: read-only views of data a Python object owns, or arrays that take over a vector.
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

}  // namespace rarm::python
