// SPDX-License-Identifier: Apache-2.0
// The internals behind the public Model and Reference, for the library, its tests and its benchmarks; the
// public headers declare no accessor, only this friend.
#pragma once

#include "model/model_impl.h"
#include "rarm/model.h"
#include "rarm/reference.h"

namespace rarm::detail {

struct ReferenceImpl;

struct ImplAccess {
  static const ModelImpl& of(const Model& model) noexcept { return *model.impl_; }
  static const ReferenceImpl& of(const Reference& reference) noexcept { return *reference.impl_; }
};

inline const ModelImpl& impl_of(const Model& model) noexcept { return ImplAccess::of(model); }
inline const ReferenceImpl& impl_of(const Reference& reference) noexcept { return ImplAccess::of(reference); }

}  // namespace rarm::detail
