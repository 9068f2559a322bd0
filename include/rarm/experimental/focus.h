// SPDX-License-Identifier: Apache-2.0
// Focus on the demonstration's work area (beyond the paper): every frame, the reference's and the rollout's,
// is cropped to the square of the view in which the demonstration moves before the model sees it. The model
// resizes whatever it gets to its input size, so the arm and the objects it handles take more of its patches
// than when the whole frame, table and walls included, is shrunk to that size.
#pragma once

#include "rarm/frame.h"
#include "rarm/frame_transform.h"
#include "rarm/experimental/view_align.h"
#include "rarm/reference.h"

namespace rarm {

/// The least side of a focus window, as a share of the frame's side: the tightest crop that the shipped
/// model saw in training (its random resized crops keep 55 % of the frame's area or more, 0.74 of its side),
/// rounded up to 96 pixels of 128.
constexpr double kMinFocusSide = 0.75;

/// A square of the view, in units of the frame's width and height (0…1 across it), so that one window fits
/// frames of every size and aspect alike; the whole frame by default.
struct FocusWindow {
  double left = 0;
  double top = 0;
  double side = 1;

  bool whole_frame() const noexcept { return left == 0 && top == 0 && side == 1; }
  bool operator==(const FocusWindow& other) const noexcept {
    return left == other.left && top == other.top && side == other.side;
  }

  /// The part of `frame` inside the window, as a view of the same pixels (nothing is copied).
  FrameView crop(const FrameView& frame) const;
};

/// The smallest square holding every pixel that moves in the demonstration (the complement of `view`'s still
/// view), grown to kMinFocusSide of the frame if smaller, centred on that region and moved inside the frame.
/// The whole frame when nothing moves.
FocusWindow focus_window(const ViewTemplate& view);

/// Focus as a frame transform (ReferenceOptions::transforms): the reference's frames and every episode's are
/// cropped to the demonstration's focus_window. Put it after the transforms that map rollouts to the reference.
std::shared_ptr<const FrameTransform> focus();

/// The part of every frame the model sees: the whole frame unless the reference was made with `focus()`.
FocusWindow reference_focus(const Reference& reference) noexcept;

}  // namespace rarm
