// SPDX-License-Identifier: Apache-2.0
#include "model/preprocess.h"

#include <algorithm>
#include <cstdint>

#include <opencv2/imgproc.hpp>

#include "util/check.h"

namespace rarm {

void validate_frame(const FrameView& f) {
  RARM_CHECK(f.data != nullptr, ErrorCode::kArgument, "frame has no pixel data (null pointer)");
  RARM_CHECK(f.width > 0 && f.height > 0, ErrorCode::kArgument, "frame is ", f.width, "×",
             f.height, "; width and height must be positive");
  RARM_CHECK(f.row_stride == 0 || f.row_stride >= static_cast<size_t>(f.width) * 3,
             ErrorCode::kArgument, "frame row stride ", f.row_stride, " bytes is less than 3 × width ",
             f.width);
}

bool is_blank_frame(const FrameView& frame) {
  validate_frame(frame);
  const size_t stride = frame.row_stride ? frame.row_stride : static_cast<size_t>(frame.width) * 3;
  // Exact integer sums, per channel in pixel order (which channel is red does not matter here): 32-bit over
  // runs of pixels short enough for their squared levels (< 2^16 each), 64-bit over the frame.
  constexpr int kRun = 65535;
  uint64_t sum[3] = {}, squares[3] = {};
  for (int y = 0; y < frame.height; ++y) {
    const uint8_t* row = frame.data + static_cast<size_t>(y) * stride;
    for (int begin = 0; begin < frame.width; begin += kRun) {
      const int end = std::min(frame.width, begin + kRun);
      uint32_t run_sum[3] = {}, run_squares[3] = {};
      for (int x = begin; x < end; ++x) {
        for (int c = 0; c < 3; ++c) {
          const uint32_t level = row[3 * x + c];
          run_sum[c] += level;
          run_squares[c] += level * level;
        }
      }
      for (int c = 0; c < 3; ++c) sum[c] += run_sum[c], squares[c] += run_squares[c];
    }
  }
  const double n = static_cast<double>(frame.width) * frame.height;
  for (int c = 0; c < 3; ++c) {
    const double mean = static_cast<double>(sum[c]) / n;
    const double variance = static_cast<double>(squares[c]) / n - mean * mean;
    if (variance >= kBlankFrameDeviation * kBlankFrameDeviation) return false;
  }
  return true;
}

void validate_numbered_frame(const FrameView& frame, size_t index, const char* what) {
  try {
    validate_frame(frame);
  } catch (const Error& e) {
    throw Error(e.code(), str_cat(what, " ", index, ": ", e.message()));
  }
}

void preprocess_frame(const FrameView& frame, const ModelConfig& config, float* out) {
  validate_frame(frame);
  const size_t stride = frame.row_stride ? frame.row_stride : static_cast<size_t>(frame.width) * 3;
  const cv::Mat src(frame.height, frame.width, CV_8UC3, const_cast<uint8_t*>(frame.data), stride);
  const int S = config.image_size;
  const bool grows = frame.width < S || frame.height < S;
  thread_local cv::Mat resized;  // reused: same size every frame, so no allocation after the first
  cv::resize(src, resized, cv::Size(S, S), 0, 0, grows ? cv::INTER_LINEAR : cv::INTER_AREA);
  const int red = frame.format == PixelFormat::kRGB ? 0 : 2;  // which source channel holds red
  const size_t plane = static_cast<size_t>(S) * S;
  for (int y = 0; y < S; ++y) {
    const uint8_t* row = resized.ptr<uint8_t>(y);
    for (int x = 0; x < S; ++x) {
      for (int c = 0; c < 3; ++c) {
        const int src_channel = c == 1 ? 1 : (c == 0 ? red : 2 - red);
        const float v = static_cast<float>(row[3 * x + src_channel]) / 255.0f;
        out[c * plane + static_cast<size_t>(y) * S + x] =
            (v - config.image_mean[c]) / config.image_std[c];
      }
    }
  }
}

}  // namespace rarm
