// SPDX-License-Identifier: Apache-2.0
// FrameView: a borrowed, non-owning view of one 8-bit, 3-channel video frame.
#pragma once

#include <cstddef>
#include <cstdint>

namespace rarm {

/// Channel order of the pixels. The model expects RGB; BGR (OpenCV's order) is converted, never guessed.
enum class PixelFormat { kRGB, kBGR };

/// `height` rows of `width` pixels, 3 bytes each, rows `row_stride` bytes apart (≥ 3·width).
/// The pixels are only read during the call that receives the view.
struct FrameView {
  const uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  size_t row_stride = 0;  ///< bytes between rows; 0 means tightly packed (3·width)
  PixelFormat format = PixelFormat::kRGB;
};

/// Throws rarm::Error(kArgument) naming what is wrong (null data, empty, stride too small).
void validate_frame(const FrameView& frame);

}  // namespace rarm
