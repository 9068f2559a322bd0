// SPDX-License-Identifier: Apache-2.0
#include "rarm/experimental/focus.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <memory>
#include <vector>

namespace rarm {
namespace {

// The first pixel and the number of pixels of [start, start + length) (fractions) on an axis of `size` pixels,
// at least one pixel and inside the axis.
std::pair<int, int> pixel_span(double start, double length, int size) {
  const int count = std::clamp(static_cast<int>(std::lround(length * size)), 1, size);
  const int first = std::clamp(static_cast<int>(std::lround(start * size)), 0, size - count);
  return {first, count};
}

}  // namespace

FrameView FocusWindow::crop(const FrameView& frame) const {
  if (whole_frame()) return frame;
  validate_frame(frame);
  const size_t stride = frame.row_stride ? frame.row_stride : static_cast<size_t>(frame.width) * 3;
  const auto [x, width] = pixel_span(left, side, frame.width);
  const auto [y, height] = pixel_span(top, side, frame.height);
  FrameView out = frame;
  out.data = frame.data + static_cast<size_t>(y) * stride + static_cast<size_t>(x) * 3;
  out.width = width;
  out.height = height;
  out.row_stride = stride;
  return out;
}

FocusWindow focus_window(const ViewTemplate& view) {
  const std::vector<uint8_t>& still = view.still();
  int x0 = kAlignmentSize, x1 = -1, y0 = kAlignmentSize, y1 = -1;  // the moving region's bounds, inclusive
  for (int y = 0; y < kAlignmentSize; ++y) {
    for (int x = 0; x < kAlignmentSize; ++x) {
      if (still[static_cast<size_t>(y) * kAlignmentSize + x]) continue;
      x0 = std::min(x0, x);
      x1 = std::max(x1, x);
      y0 = std::min(y0, y);
      y1 = std::max(y1, y);
    }
  }
  if (x1 < 0) return {};
  const int least = static_cast<int>(std::ceil(kMinFocusSide * kAlignmentSize));
  const int side = std::max({x1 - x0 + 1, y1 - y0 + 1, least});
  // Centred on the region, in whole pixels of the grid the still view was found on.
  auto start = [&](int lo, int hi) { return std::clamp((lo + hi + 1 - side) / 2, 0, kAlignmentSize - side); };
  return {static_cast<double>(start(x0, x1)) / kAlignmentSize, static_cast<double>(start(y0, y1)) / kAlignmentSize,
          static_cast<double>(side) / kAlignmentSize};
}

namespace {

class Focus final : public FrameTransform {
 public:
  struct Target final : Demonstration {
    FocusWindow window;
    FrameView demonstration_frame(const FrameView& frame, std::vector<uint8_t>&) const override {
      return window.crop(frame);
    }
  };

  class Episode final : public FrameTransform::Episode {
   public:
    explicit Episode(const FocusWindow& window) : window_(window) {}
    void start(const FrameView&) override {}
    FrameView apply(const FrameView& frame, std::vector<uint8_t>&) const override { return window_.crop(frame); }

   private:
    const FocusWindow& window_;  // the Demonstration outlives its episodes
  };

  const char* name() const override { return "focus"; }

  std::shared_ptr<const Demonstration> prepare(const std::vector<FrameView>& frames) const override {
    auto target = std::make_shared<Target>();
    target->window = focus_window(ViewTemplate(frames));
    return target;
  }

  std::unique_ptr<FrameTransform::Episode> open(const Demonstration& demonstration) const override {
    return std::make_unique<Episode>(dynamic_cast<const Target&>(demonstration).window);
  }
};

}  // namespace

std::shared_ptr<const FrameTransform> focus() { return std::make_shared<const Focus>(); }

FocusWindow reference_focus(const Reference& reference) noexcept {
  for (const PreparedTransform& p : reference.transforms()) {
    if (const auto* target = dynamic_cast<const Focus::Target*>(p.demonstration.get())) return target->window;
  }
  return {};
}

}  // namespace rarm
