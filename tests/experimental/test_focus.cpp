// SPDX-License-Identifier: Apache-2.0
// Focus on the demonstration's work area (rarm/experimental/focus.h): the window around what moves, its least side, a
// demonstration that keeps still, cropping frames of any size and stride, and a focused reference and session
// scoring exactly as an unfocused pair given the frames cropped by hand.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "model_comparator.h"
#include "rarm/error.h"
#include "rarm/experimental/focus.h"
#include "rarm/reference.h"
#include "rarm/session.h"
#include "rarm/video.h"
#include "rarm/experimental/colour_match.h"
#include "rarm/experimental/view_align.h"

namespace rarm {
namespace {

constexpr int kSize = kAlignmentSize;  // the still view's grid: window bounds are exact in its pixels

// A textured, still background with a bright square of `square` pixels whose top-left corner is at (x, y).
Image scene(int x, int y, int square = 8) {
  Image image{kSize, kSize, std::vector<uint8_t>(kSize * kSize * 3)};
  for (int r = 0; r < kSize; ++r) {
    for (int c = 0; c < kSize; ++c) {
      const bool inside = c >= x && c < x + square && r >= y && r < y + square;
      uint8_t* p = &image.rgb[(r * kSize + c) * 3];
      p[0] = inside ? 250 : static_cast<uint8_t>(110 + 40 * std::sin(c / 3.0) + 30 * std::cos(r / 5.0));
      p[1] = inside ? 240 : static_cast<uint8_t>(120 + 40 * std::cos((c + r) / 4.0));
      p[2] = inside ? 30 : static_cast<uint8_t>(100 + 50 * std::sin(c / 7.0 - r / 3.0));
    }
  }
  return image;
}

// The square moving right by `step` pixels a frame from (x, y), `count` frames.
std::vector<Image> slide(int x, int y, int step, int count = 16) {
  std::vector<Image> frames;
  for (int t = 0; t < count; ++t) frames.push_back(scene(x + step * t, y));
  return frames;
}

std::vector<FrameView> views(const std::vector<Image>& frames) {
  std::vector<FrameView> out;
  for (const Image& frame : frames) out.push_back(frame.view());
  return out;
}

FocusWindow window_of(const std::vector<Image>& frames) { return focus_window(ViewTemplate(views(frames))); }

// A copy of the pixels inside `window`, as a caller would crop them.
Image cropped_copy(const Image& image, const FocusWindow& window) {
  const FrameView part = window.crop(image.view());
  Image out{part.width, part.height, std::vector<uint8_t>(static_cast<size_t>(part.width) * part.height * 3)};
  for (int r = 0; r < part.height; ++r) {
    std::copy_n(part.data + r * part.row_stride, part.width * 3, out.rgb.data() + r * part.width * 3);
  }
  return out;
}

std::vector<Image> cropped_copies(const std::vector<Image>& frames, const FocusWindow& window) {
  std::vector<Image> out;
  for (const Image& frame : frames) out.push_back(cropped_copy(frame, window));
  return out;
}

TEST(FocusWindow, IsTheLeastSquareAroundASmallMovingRegion) {
  // The square covers columns 40…79 and rows 50…57 over the slide; the still view leaves 2 pixels around
  // what moves, so the moving region is columns 38…81, rows 48…59: 44 × 12, centred at (60, 54).
  const FocusWindow window = window_of(slide(40, 50, 2, 17));
  EXPECT_DOUBLE_EQ(window.side, 96.0 / kSize);
  EXPECT_DOUBLE_EQ(window.left, 12.0 / kSize);  // (38 + 81 + 1 − 96) / 2
  EXPECT_DOUBLE_EQ(window.top, 6.0 / kSize);    // (48 + 59 + 1 − 96) / 2
  EXPECT_FALSE(window.whole_frame());
}

TEST(FocusWindow, HoldsAWideRegionAndStaysInsideTheFrame) {
  // The square slides from column 4 to 116 at rows 4…11: the moving region is columns 2…125 and rows 2…13,
  // so the window is 124 pixels on a side, level with the region's left edge and moved down into the frame.
  const FocusWindow window = window_of(slide(4, 4, 7, 17));
  EXPECT_DOUBLE_EQ(window.side, 124.0 / kSize);
  EXPECT_DOUBLE_EQ(window.left, 2.0 / kSize);
  EXPECT_DOUBLE_EQ(window.top, 0.0);
}

TEST(FocusWindow, IsTheWholeFrameWhereNothingMovesOrEverythingDoes) {
  EXPECT_TRUE(window_of(std::vector<Image>(8, scene(40, 40))).whole_frame());
  std::vector<Image> flashing;
  for (int t = 0; t < 8; ++t) {
    Image frame = scene(40, 40);
    for (uint8_t& v : frame.rgb) v = static_cast<uint8_t>(v / 2 + 20 * t);
    flashing.push_back(frame);
  }
  EXPECT_TRUE(window_of(flashing).whole_frame());
}

TEST(FocusWindow, CropsFramesOfAnySizeAndStrideWithoutCopying) {
  const FocusWindow window{0.25, 0.5, 0.5};
  // 200 × 100 pixels, rows padded to 620 bytes, in OpenCV's channel order.
  std::vector<uint8_t> pixels(620 * 100);
  const FrameView frame{pixels.data(), 200, 100, 620, PixelFormat::kBGR};
  const FrameView part = window.crop(frame);
  EXPECT_EQ(part.data, pixels.data() + 50 * 620 + 50 * 3);
  EXPECT_EQ(part.width, 100);
  EXPECT_EQ(part.height, 50);
  EXPECT_EQ(part.row_stride, 620u);
  EXPECT_EQ(part.format, PixelFormat::kBGR);
  // A window reaching past the frame is moved back inside it; the whole frame is the frame itself.
  const FrameView edge = FocusWindow{0.9, 0.9, 0.5}.crop(FrameView{pixels.data(), 200, 100, 0, PixelFormat::kRGB});
  EXPECT_EQ(edge.data, pixels.data() + 50 * 600 + 100 * 3);
  EXPECT_EQ(edge.row_stride, 600u);
  EXPECT_EQ(FocusWindow{}.crop(frame).data, frame.data);
  EXPECT_EQ(FocusWindow{}.crop(frame).row_stride, 620u);
  EXPECT_THROW(window.crop(FrameView{nullptr, 200, 100, 0, PixelFormat::kRGB}), Error);
}

std::vector<Step> push_each(RewardSession& session, const std::vector<Image>& frames) {
  std::vector<Step> steps;
  for (const FrameView& frame : views(frames)) steps.push_back(session.push(frame));
  return steps;
}

void expect_same_steps(const std::vector<Step>& got, const std::vector<Step>& expected) {
  ASSERT_EQ(got.size(), expected.size());
  for (size_t t = 0; t < got.size(); ++t) {
    EXPECT_EQ(got[t].scores, expected[t].scores) << "frame " << t;
    EXPECT_EQ(got[t].progress, expected[t].progress) << "frame " << t;
  }
}

class FocusedSessionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = Model::load(std::string(RARM_TEST_DATA_DIR) + "/tiny_model.safetensors");
    demonstration_ = slide(40, 50, 2, 17);
    rollout_ = slide(44, 52, 2, 17);
    ReferenceOptions focusing;
    focusing.transforms = {focus()};
    focused_ = Reference::from_frames(model_, views(demonstration_), focusing);
    window_ = reference_focus(*focused_);
    cropped_demonstration_ = cropped_copies(demonstration_, window_);
    by_hand_ = Reference::from_frames(model_, views(cropped_demonstration_));
    options_.keep_scores = true;
  }

  std::shared_ptr<const Model> model_;
  std::vector<Image> demonstration_, rollout_, cropped_demonstration_;
  std::shared_ptr<const Reference> focused_, by_hand_;
  FocusWindow window_;
  SessionOptions options_;
};

TEST_F(FocusedSessionTest, ScoresAsTheFramesCroppedByHand) {
  EXPECT_TRUE(window_ == window_of(demonstration_));
  EXPECT_FALSE(window_.whole_frame());
  EXPECT_TRUE(reference_focus(*Reference::from_frames(model_, views(demonstration_))).whole_frame());
  EXPECT_EQ(focused_->self_scores(), by_hand_->self_scores());

  RewardSession reference_crop(by_hand_, options_);
  const std::vector<Step> expected = push_each(reference_crop, cropped_copies(rollout_, window_));
  RewardSession one_by_one(focused_, options_), all(focused_, options_);
  expect_same_steps(push_each(one_by_one, rollout_), expected);
  expect_same_steps(all.push_all(views(rollout_)), expected);

  // Vectorised, beside a session of an unfocused reference. Tokens carry no frame to crop: refused.
  const auto unfocused = Reference::from_frames(model_, views(demonstration_));
  RewardSession batched(focused_, options_), plain(unfocused, options_), plain_alone(unfocused, options_),
      encoded(focused_, options_);
  ThreadPool pool(1);
  std::vector<Step> from_batch, from_plain;
  for (const Image& frame : rollout_) {
    const auto steps = RewardSession::push_batch({&batched, &plain}, {frame.view(), frame.view()}, pool);
    from_batch.push_back(steps[0]);
    from_plain.push_back(steps[1]);
  }
  expect_same_steps(from_batch, expected);
  expect_same_steps(from_plain, push_each(plain_alone, rollout_));
  EXPECT_THROW(encoded.push_encoded(model_->encode_frame(window_.crop(rollout_[0].view()), pool)), Error);
}

// rarm eval's model comparator encodes each rollout frame cropped to each reference's window.
TEST_F(FocusedSessionTest, EvalScoresTheCroppedFrames) {
  const eval::NamedComparator model = eval::model_comparator("model", model_);
  eval::ScoringOptions focusing;
  focusing.focus = true;
  const std::vector<Image> other = slide(20, 80, 3, 17);  // a second reference with another window
  const auto scorer = model.calibrate({&demonstration_, &other}, focusing);
  const auto plain_scorer = model.calibrate({&demonstration_}, {});
  const std::vector<std::vector<Step>> got = scorer->score_each(rollout_);
  expect_same_steps(got[0], model.calibrate({&cropped_demonstration_}, {})->score(cropped_copies(rollout_, window_)));
  const FocusWindow other_window = window_of(other);
  ASSERT_FALSE(other_window == window_);
  const std::vector<Image> other_cropped = cropped_copies(other, other_window);
  expect_same_steps(got[1], model.calibrate({&other_cropped}, {})->score(cropped_copies(rollout_, other_window)));
  // Not cropping changes the scores.
  const std::vector<Step> uncropped = plain_scorer->score(rollout_);
  bool differs = false;
  for (size_t t = 0; t < uncropped.size(); ++t) differs = differs || uncropped[t].scores != got[0][t].scores;
  EXPECT_TRUE(differs);
}

}  // namespace
}  // namespace rarm
