// SPDX-License-Identifier: Apache-2.0
#include "rarm/experimental/rebase.h"

#include <algorithm>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "rarm/video.h"
#include "util/check.h"

namespace rarm {
namespace {

class ChangeRebasing final : public FrameTransform {
 public:
  struct Target final : Demonstration {
    Image first;  // the demonstration's first frame
  };

  class Episode final : public FrameTransform::Episode {
   public:
    explicit Episode(const Target& reference) : reference_(reference) {}

    void start(const FrameView& first_frame) override {
      validate_frame(first_frame);
      first_ = first_frame;
      first_pixels_ = image_of(first_frame).rgb;
      // The reference's first frame at the episode's size.
      const Image& reference = reference_.first;
      cv::Mat from(reference.height, reference.width, CV_8UC3, const_cast<uint8_t*>(reference.rgb.data()));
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
    target->first = image_of(frames.front());
    return target;
  }

  std::unique_ptr<FrameTransform::Episode> open(const Demonstration& demonstration) const override {
    return std::make_unique<Episode>(dynamic_cast<const Target&>(demonstration));
  }
};

}  // namespace

std::shared_ptr<const FrameTransform> change_rebasing() { return std::make_shared<const ChangeRebasing>(); }

}  // namespace rarm
