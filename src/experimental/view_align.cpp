// SPDX-License-Identifier: Apache-2.0
#include "rarm/experimental/view_align.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "rarm/session.h"
#include "util/check.h"

namespace rarm {
namespace {

constexpr int kPyramidLevels = 3;  // 128, 64 and 32 pixels: the coarse levels catch moves of several pixels
// Below this standard deviation of grey levels (1 level of 255) a frame has nothing to correlate.
constexpr double kMinGreyDeviation = 1.0 / 255.0;

cv::Mat as_mat(const FrameView& f) {
  const size_t stride = f.row_stride ? f.row_stride : static_cast<size_t>(f.width) * 3;
  return cv::Mat(f.height, f.width, CV_8UC3, const_cast<uint8_t*>(f.data), stride);
}

cv::Mat as_mat(const AlignmentImage& image) {
  return cv::Mat(kAlignmentSize, kAlignmentSize, CV_32F, const_cast<float*>(image.grey().data()));
}

cv::Mat as_mat(const std::vector<uint8_t>& mask) {
  return cv::Mat(kAlignmentSize, kAlignmentSize, CV_8U, const_cast<uint8_t*>(mask.data()));
}

// Zero-mean normalised correlation of two images of one size over the pixels where `mask` is set; 0 where either
// has no spread there.
double correlation(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  cv::Scalar mean_a, dev_a, mean_b, dev_b;
  cv::meanStdDev(a, mean_a, dev_a, mask);
  cv::meanStdDev(b, mean_b, dev_b, mask);
  if (dev_a[0] < kMinGreyDeviation || dev_b[0] < kMinGreyDeviation) return 0.0;
  cv::Mat product;
  cv::multiply(a - mean_a[0], b - mean_b[0], product);
  return cv::mean(product, mask)[0] / (dev_a[0] * dev_b[0]);
}

void check_contrast(const AlignmentImage& image, const std::vector<uint8_t>& still, const char* name) {
  cv::Scalar mean, deviation;
  cv::meanStdDev(as_mat(image), mean, deviation, as_mat(still));
  RARM_CHECK(deviation[0] >= kMinGreyDeviation, ErrorCode::kArgument, "view alignment: ", name,
             " has no contrast where the demonstration keeps still (grey-level standard deviation ",
             deviation[0] * 255, " of 255 < 1), so no view can be matched to it");
}

// The map from normalised coordinates (0…1 across the frame) to the pixel coordinates of a `width` × `height`
// image, pixel centres at integers.
cv::Matx33d to_pixels(double width, double height) { return {width, 0, -0.5, 0, height, -0.5, 0, 0, 1}; }

// ECC on a pyramid, the rollout as the template and the reference, masked to its still view, as the image to
// warp (OpenCV masks only that one): the map from the reference's to the rollout's working coordinates.
cv::Matx33d search(const cv::Mat& reference, const cv::Mat& still, const cv::Mat& rollout) {
  std::vector<cv::Mat> refs{reference}, masks{still}, rolls{rollout};
  for (int l = 1; l < kPyramidLevels; ++l) {
    refs.emplace_back();
    rolls.emplace_back();
    masks.emplace_back();
    cv::pyrDown(refs[l - 1], refs[l]);
    cv::pyrDown(rolls[l - 1], rolls[l]);
    cv::resize(masks[l - 1], masks[l], refs[l].size(), 0, 0, cv::INTER_NEAREST);
  }
  cv::Matx33d map = cv::Matx33d::eye();  // rollout → reference
  // ECC stops once an iteration changes the correlation by less than 1e-5: on 32 of the validation split's first
  // frames, clean and warped, that ends within 0.1 pixel of where 1e-6 ends, in a median 33 ms against 81.
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-5);
  for (int l = kPyramidLevels - 1; l >= 0; --l) {
    const double scale = std::ldexp(1.0, -l);
    const cv::Matx33d down(scale, 0, 0, 0, scale, 0, 0, 0, 1);
    cv::Mat level_map(down * map * down.inv());
    level_map.convertTo(level_map, CV_32F);
    cv::findTransformECC(rolls[l], refs[l], level_map, cv::MOTION_HOMOGRAPHY, criteria, masks[l], 3);
    level_map.convertTo(level_map, CV_64F);
    map = down.inv() * cv::Matx33d(level_map) * down;
  }
  return map.inv();
}

}  // namespace

AlignmentImage::AlignmentImage(const FrameView& frame) {
  validate_frame(frame);
  cv::Mat grey, resized;
  cv::cvtColor(as_mat(frame), grey, frame.format == PixelFormat::kRGB ? cv::COLOR_RGB2GRAY : cv::COLOR_BGR2GRAY);
  const bool grows = frame.width < kAlignmentSize || frame.height < kAlignmentSize;
  cv::resize(grey, resized, cv::Size(kAlignmentSize, kAlignmentSize), 0, 0,
             grows ? cv::INTER_LINEAR : cv::INTER_AREA);
  grey_.resize(static_cast<size_t>(kAlignmentSize) * kAlignmentSize);
  resized.convertTo(as_mat(*this), CV_32F, 1.0 / 255.0);
}

namespace {

const FrameView& first_of(const std::vector<FrameView>& frames) {
  RARM_CHECK(!frames.empty(), ErrorCode::kArgument, "view alignment: a demonstration needs at least one frame");
  return frames.front();
}

}  // namespace

ViewTemplate::ViewTemplate(const std::vector<FrameView>& frames) : first_(first_of(frames)) {
  cv::Mat lowest = as_mat(first_).clone(), highest = lowest.clone();
  for (size_t f = 1; f < frames.size(); ++f) {
    const AlignmentImage image(frames[f]);
    cv::min(lowest, as_mat(image), lowest);
    cv::max(highest, as_mat(image), highest);
  }
  cv::Mat moving = (highest - lowest) > kStillTolerance;
  cv::dilate(moving, moving, cv::Mat::ones(5, 5, CV_8U));
  still_.resize(static_cast<size_t>(kAlignmentSize) * kAlignmentSize);
  const cv::Mat still = (moving == 0) / 255;  // 255 → 1
  still.copyTo(as_mat(still_));
  still_share_ = cv::mean(still)[0];
}

void ViewTemplate::check_alignable() const {
  RARM_CHECK(still_share_ >= kMinStillShare, ErrorCode::kArgument, "view alignment: only ", 100 * still_share_,
             " % of the reference's view stays still through it (at least ", 100 * kMinStillShare,
             " % is needed), so there is no fixed scene to align rollouts to");
  check_contrast(first_, still_, "the reference's first frame");
}

ViewAlignment::ViewAlignment(const AlignmentImage& rollout, const ViewTemplate& reference,
                             const char* rollout_name) {
  reference.check_alignable();
  check_contrast(rollout, reference.still(), rollout_name);
  const cv::Mat ref = as_mat(reference.first_frame()), still = as_mat(reference.still()), roll = as_mat(rollout);
  before_ = after_ = correlation(ref, roll, still);
  cv::Matx33d map;
  try {
    map = search(ref, still, roll);
  } catch (const cv::Exception& e) {
    if (e.code != cv::Error::StsNoConv) fail(ErrorCode::kInternal, "view alignment: ", e.what());
    return;  // no map found: the view stays as it is
  }
  for (double v : map.val) {
    if (!std::isfinite(v)) return;
  }
  cv::Mat seen;
  cv::warpPerspective(roll, seen, map, roll.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REPLICATE);
  after_ = correlation(ref, seen, still);
  if (after_ - before_ < kMinAlignmentGain) return;
  moves_ = true;
  const cv::Matx33d pixels = to_pixels(kAlignmentSize, kAlignmentSize);
  const cv::Matx33d normalised = pixels.inv() * map * pixels;
  for (int i = 0; i < 9; ++i) homography_[i] = normalised.val[i] / normalised.val[8];
}

FrameView ViewAlignment::apply(const FrameView& frame, std::vector<uint8_t>& out) const {
  validate_frame(frame);
  if (!moves_) return frame;
  const size_t packed = static_cast<size_t>(frame.width) * 3;
  out.resize(packed * frame.height);
  const cv::Matx33d pixels = to_pixels(frame.width, frame.height);
  const cv::Matx33d map = pixels * cv::Matx33d(homography_.data()) * pixels.inv();
  // Bilinear sampling written out rather than cv::warpPerspective, which allocates on every call: a session's
  // push allocates nothing once warm. Points outside the frame take the nearest edge pixel's value.
  const size_t stride = frame.row_stride ? frame.row_stride : packed;
  const double right = frame.width - 1, bottom = frame.height - 1;
  for (int y = 0; y < frame.height; ++y) {
    uint8_t* row = out.data() + static_cast<size_t>(y) * packed;
    for (int x = 0; x < frame.width; ++x) {
      const double w = map(2, 0) * x + map(2, 1) * y + map(2, 2);
      const double sx = std::clamp((map(0, 0) * x + map(0, 1) * y + map(0, 2)) / w, 0.0, right);
      const double sy = std::clamp((map(1, 0) * x + map(1, 1) * y + map(1, 2)) / w, 0.0, bottom);
      const int x0 = static_cast<int>(sx), y0 = static_cast<int>(sy);
      const int x1 = std::min(x0 + 1, frame.width - 1), y1 = std::min(y0 + 1, frame.height - 1);
      const double fx = sx - x0, fy = sy - y0;
      const uint8_t* top = frame.data + static_cast<size_t>(y0) * stride;
      const uint8_t* low = frame.data + static_cast<size_t>(y1) * stride;
      for (int c = 0; c < 3; ++c) {
        const double upper = (1 - fx) * top[3 * x0 + c] + fx * top[3 * x1 + c];
        const double lower = (1 - fx) * low[3 * x0 + c] + fx * low[3 * x1 + c];
        row[3 * x + c] = static_cast<uint8_t>(std::lround((1 - fy) * upper + fy * lower));
      }
    }
  }
  return FrameView{out.data(), frame.width, frame.height, 0, frame.format};
}

namespace {

class ViewAlignmentTransform final : public FrameTransform {
 public:
  struct Target final : Demonstration {
    explicit Target(const std::vector<FrameView>& frames) : view(frames) {}
    ViewTemplate view;
  };

  class Episode final : public FrameTransform::Episode {
   public:
    explicit Episode(const ViewTemplate& reference) : reference_(reference) {}
    void start(const FrameView& first_frame) override {
      alignment_.emplace(AlignmentImage(first_frame), reference_, "the episode's first frame");
    }
    FrameView apply(const FrameView& frame, std::vector<uint8_t>& buffer) const override {
      return alignment_->apply(frame, buffer);
    }
    const ViewAlignment* alignment() const { return alignment_ ? &*alignment_ : nullptr; }

   private:
    const ViewTemplate& reference_;  // the Demonstration outlives its episodes
    std::optional<ViewAlignment> alignment_;
  };

  const char* name() const override { return "view alignment"; }

  std::shared_ptr<const Demonstration> prepare(const std::vector<FrameView>& frames) const override {
    auto target = std::make_shared<Target>(frames);
    target->view.check_alignable();
    return target;
  }

  std::unique_ptr<FrameTransform::Episode> open(const Demonstration& demonstration) const override {
    return std::make_unique<Episode>(dynamic_cast<const Target&>(demonstration).view);
  }
};

}  // namespace

std::shared_ptr<const FrameTransform> view_alignment() { return std::make_shared<const ViewAlignmentTransform>(); }

const ViewTemplate* reference_view(const Reference& reference) noexcept {
  for (const PreparedTransform& p : reference.transforms()) {
    if (const auto* target = dynamic_cast<const ViewAlignmentTransform::Target*>(p.demonstration.get())) {
      return &target->view;
    }
  }
  return nullptr;
}

const ViewAlignment* view_alignment_of(const RewardSession& session) {
  if (!session.reference_ptr()) return nullptr;
  for (size_t i = 0; i < session.reference().transforms().size(); ++i) {
    if (const auto* episode = dynamic_cast<const ViewAlignmentTransform::Episode*>(session.transform_state(i))) {
      return episode->alignment();
    }
  }
  return nullptr;
}

}  // namespace rarm
