// SPDX-License-Identifier: Apache-2.0
// Optional convenience for OpenCV users: a FrameView of a cv::Mat. Include only where OpenCV is available.
#pragma once

#include <opencv2/core/mat.hpp>

#include "rarm/error.h"
#include "rarm/frame.h"

namespace rarm {

/// A view of an 8-bit, 3-channel cv::Mat, BGR as OpenCV decodes images unless `format` says otherwise.
inline FrameView frame_view(const cv::Mat& image, PixelFormat format = PixelFormat::kBGR) {
  if (image.type() != CV_8UC3) {
    throw Error(ErrorCode::kArgument, "frame_view needs an 8-bit 3-channel cv::Mat (CV_8UC3)");
  }
  return FrameView{image.data, image.cols, image.rows, image.step[0], format};
}

}  // namespace rarm
