// SPDX-License-Identifier: Apache-2.0
#include "rarm/experimental/rebase.h"

#include <algorithm>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "util/check.h"

namespace rarm {
namespace {

// `frame` as one tightly packed RGB buffer.
std::vector<uint8_t> packed_rgb(const FrameView& frame) {
  validate_frame(frame);
  const size_t stride = frame.row_stride ? frame.row_stride : static_cast<size_t>(frame.width) * 3;
  std::vector<uint8_t> out(static_cast<size_t>(frame.width) * frame.height * 3);
  for (int y = 0; y < frame.height; ++y) {
    const uint8_t* in = frame.data + static_cast<size_t>(y) * stride;
    uint8_t* row = out.data() + static_cast<size_t>(y) * frame.width * 3;
    for (int x = 0; x < frame.width; ++x) {
      const bool bgr = frame.format == PixelFormat::kBGR;
      for (int c = 0; c < 3; ++c) row[3 * x + c] = in[3 * x + (bgr ? 2 - c : c)];
    }
  }
  return out;
}

class ChangeRebasing final : public FrameTransform {
 public:
  // The demonstration's first frame, RGB.
  struct Target final : Demonstration {
    int width = 0, height = 0;
    std::vector<uint8_t> first_rgb;
  };

  class Episode final : public FrameTransform::Episode {
   public:
    explicit Episode(const Target& reference) : reference_(reference) {}

    void start(const FrameView& first_frame) override {
      validate_frame(first_frame);
      first_ = first_frame;
      first_pixels_ = packed_rgb(first_frame);
      // The reference's first frame at the episode's size, in the episode's channel order.
      cv::Mat from(reference_.height, reference_.width, CV_8UC3, const_cast<uint8_t*>(reference_.first_rgb.data()));
      cv::Mat to;
      cv::resize(from, to, cv::Size(first_frame.width, first_frame.height), 0, 0, cv::INTER_AREA);
      // base = reference − episode's first frame, per byte in the episode frames' channel order.
      base_.resize(first_pixels_.size());
      const bool bgr = first_frame.format == PixelFormat::kBGR;
      for (size_t p = 0; p < first_pixels_.size(); p += 3) {
        for (int c = 0; c < 3; ++c) {
          const int rgb = bgr ? 2 - c : c;
          base_[p + c] = static_cast<int16_t>(to.data[p + rgb] - first_pixels_[p + rgb]);
        }
      }
    }

    FrameView apply(const FrameView& frame, std::vector<uint8_t>& buffer) const override {
      validate_frame(frame);
      RARM_CHECK(frame.width == first_.width && frame.height == first_.height, ErrorCode::kArgument,
                 "change rebasing: the frame is ", frame.width, "x", frame.height, " but the episode's first frame was ",
                 first_.width, "x", first_.height, "; it needs frames of one size");
      RARM_CHECK(frame.format == first_.format, ErrorCode::kArgument,
                 "change rebasing: the frame's channel order differs from the episode's first frame's");
      const size_t packed = static_cast<size_t>(frame.width) * 3;
      const size_t stride = frame.row_stride ? frame.row_stride : packed;
      buffer.resize(packed * frame.height);
      for (int y = 0; y < frame.height; ++y) {
        const uint8_t* in = frame.data + static_cast<size_t>(y) * stride;
        const int16_t* base = base_.data() + static_cast<size_t>(y) * packed;
        uint8_t* out = buffer.data() + static_cast<size_t>(y) * packed;
        for (size_t i = 0; i < packed; ++i) out[i] = static_cast<uint8_t>(std::clamp(in[i] + base[i], 0, 255));
      }
      return FrameView{buffer.data(), frame.width, frame.height, 0, frame.format};
    }

   private:
    const Target& reference_;  // the Demonstration outlives its episodes
    FrameView first_;          // size and format only: its pixels are copied
    std::vector<uint8_t> first_pixels_;
    std::vector<int16_t> base_;
  };

  const char* name() const override { return "change rebasing"; }

  std::shared_ptr<const Demonstration> prepare(const std::vector<FrameView>& frames) const override {
    RARM_CHECK(!frames.empty(), ErrorCode::kArgument, "change rebasing: the reference has no frames");
    auto target = std::make_shared<Target>();
    target->width = frames.front().width;
    target->height = frames.front().height;
    target->first_rgb = packed_rgb(frames.front());
    return target;
  }

  std::unique_ptr<FrameTransform::Episode> open(const Demonstration& demonstration) const override {
    return std::make_unique<Episode>(dynamic_cast<const Target&>(demonstration));
  }
};

}  // namespace

std::shared_ptr<const FrameTransform> change_rebasing() { return std::make_shared<const ChangeRebasing>(); }

}  // namespace rarm
