// SPDX-License-Identifier: Apache-2.0
// Frames from numpy: FrameViews of the caller's uint8 arrays, never copies.
#pragma once

#include <pybind11/pybind11.h>

#include <vector>

#include "rarm/frame.h"

namespace rarm::python {

/// FrameViews into numpy arrays, together with a reference to each array, so that the views stay valid
/// while the GIL is released. Create and destroy it with the GIL held.
struct BorrowedFrames {
  std::vector<pybind11::object> owners;
  std::vector<FrameView> views;
};

/// One frame: an H×W×3 uint8 array whose rows may be padded (any row stride ≥ 3·W) but whose pixels are
/// packed (3 bytes apart, channels 1 byte apart). Anything else throws rarm::Error(kShape) saying why.
BorrowedFrames borrow_frame(pybind11::handle frame, bool bgr);

/// Many frames: an N×H×W×3 uint8 array or an iterable of H×W×3 arrays. Errors name the frame's index.
BorrowedFrames borrow_frames(pybind11::handle frames, bool bgr);

}  // namespace rarm::python
