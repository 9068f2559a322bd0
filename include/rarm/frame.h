// SPDX-License-Identifier: Apache-2.0
// FrameView: a borrowed, non-owning view of one 8-bit, 3-channel video frame.
#pragma once

#include <cstddef>
#include <cstdint>

namespace rarm {

/// Channel order of the pixels. The model expects RGB; BGR (OpenCV's order) is converted, never guessed.
enum class PixelFormat { kRGB, kBGR };

/// `height` rows of `width` pixels, 3 bytes each, rows `row_stride` bytes apart (≥ 3·width).
/// The pixels are only read during the call that receives the view. rarm cannot check that the view
/// describes memory it points to: that is the caller's job.
struct FrameView {
  const uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  size_t row_stride = 0;  ///< bytes between rows; 0 means tightly packed (3·width)
  PixelFormat format = PixelFormat::kRGB;
};

/// Throws rarm::Error(kArgument) naming what is wrong (null data, empty, stride too small).
void validate_frame(const FrameView& frame);

/// Below this standard deviation (in 0–255 levels) in each of R, G and B, a frame is blank.
constexpr double kBlankFrameDeviation = 1.0;

/// Whether the frame shows nothing: in each of its channels the standard deviation of the levels over the
/// whole frame, as given (before any crop, alignment or colour matching), is below kBlankFrameDeviation. A
/// covered, blinded, black or white camera gives such frames; a scene the model can match has edges. A
/// session never trusts a clip holding a blank frame (Step::blank). One pass over the pixels, no allocation.
/// Throws rarm::Error(kArgument) for an invalid frame.
bool is_blank_frame(const FrameView& frame);

}  // namespace rarm
