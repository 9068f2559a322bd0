// SPDX-License-Identifier: Apache-2.0
// View alignment (rarm/experimental/view_align.h): a known perspective map is found and undone, an unmoved view and a
// rollout that starts otherwise where the demonstration moves are left alone, channel order and row strides,
// the errors, the session's use of it and `rarm eval`'s aligned comparator.
#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "transformed_comparator.h"
#include "model_comparator.h"
#include "rarm/error.h"
#include "rarm/reference.h"
#include "rarm/session.h"
#include "rarm/experimental/view_align.h"
#include "rarm/experimental/colour_match.h"
#include "rarm/experimental/focus.h"

namespace rarm {
namespace {

constexpr int kWidth = 64, kHeight = 48;
using Homography = std::array<double, 9>;

// A texture of stripes a few pixels wide, as a scene's edges are (a move decorrelates it, and ECC has a slope
// to climb), with a bright square whose left edge is at `square_left`.
Image textured(int square_left) {
  Image image{kWidth, kHeight, std::vector<uint8_t>(kWidth * kHeight * 3)};
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const bool square = x >= square_left && x < square_left + 8 && y >= 20 && y < 28;
      uint8_t* p = &image.rgb[(y * kWidth + x) * 3];
      p[0] = square ? 240 : static_cast<uint8_t>(128 + 50 * std::sin(x / 2.0) + 40 * std::cos(y / 6.0));
      p[1] = square ? 230 : static_cast<uint8_t>(128 + 50 * std::sin((x + y) / 2.5) + 30 * std::cos(x / 7.0));
      p[2] = square ? 40 : static_cast<uint8_t>(100 + 50 * std::cos(x / 3.0 - y / 2.2));
    }
  }
  return image;
}

std::array<double, 2> map_point(const Homography& h, double x, double y) {
  const double w = h[6] * x + h[7] * y + h[8];
  return {(h[0] * x + h[1] * y + h[2]) / w, (h[3] * x + h[4] * y + h[5]) / w};
}

// A camera moved so that what the reference sees at normalised point q, it sees at `to_rollout`(q): the
// rollout's pixel at p shows the reference's at to_rollout⁻¹(p), sampled bilinearly, edges repeated.
Image seen_through(const Image& image, const Homography& inverse) {
  Image out{image.width, image.height, std::vector<uint8_t>(image.rgb.size())};
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const auto q = map_point(inverse, (x + 0.5) / image.width, (y + 0.5) / image.height);
      const double sx = std::clamp(q[0] * image.width - 0.5, 0.0, image.width - 1.0);
      const double sy = std::clamp(q[1] * image.height - 0.5, 0.0, image.height - 1.0);
      const int x0 = static_cast<int>(sx), y0 = static_cast<int>(sy);
      const int x1 = std::min(x0 + 1, image.width - 1), y1 = std::min(y0 + 1, image.height - 1);
      const double fx = sx - x0, fy = sy - y0;
      for (int c = 0; c < 3; ++c) {
        const auto at = [&](int px, int py) { return image.rgb[(py * image.width + px) * 3 + c]; };
        const double v = (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x1, y0)) +
                         fy * ((1 - fx) * at(x0, y1) + fx * at(x1, y1));
        out.rgb[(y * image.width + x) * 3 + c] = static_cast<uint8_t>(std::lround(v));
      }
    }
  }
  return out;
}

// A small perspective move of the camera (corners move by up to 5 % of the frame), and its inverse.
const Homography kMove = {1.03, 0.02, -0.035, -0.015, 0.98, 0.03, 0.03, -0.02, 1.0};
Homography inverse(const Homography& h) {
  const double a = h[0], b = h[1], c = h[2], d = h[3], e = h[4], f = h[5], g = h[6], i = h[7], k = h[8];
  return {e * k - f * i, c * i - b * k, b * f - c * e, f * g - d * k, a * k - c * g,
          c * d - a * f, d * i - e * g, b * g - a * i, a * e - b * d};
}

double mean_difference(const Image& a, const std::vector<uint8_t>& b, int margin) {
  double sum = 0;
  int n = 0;
  for (int y = margin; y < a.height - margin; ++y) {
    for (int x = margin; x < a.width - margin; ++x) {
      for (int c = 0; c < 3; ++c) {
        const size_t i = (static_cast<size_t>(y) * a.width + x) * 3 + c;
        sum += std::abs(static_cast<int>(a.rgb[i]) - static_cast<int>(b[i]));
        ++n;
      }
    }
  }
  return sum / n;
}

TEST(ViewAlignment, FindsAndUndoesAMovedCamera) {
  const Image reference = textured(20);
  const Image moved = seen_through(reference, inverse(kMove));
  const ViewAlignment alignment(AlignmentImage(moved.view()), ViewTemplate({reference.view()}), "the rollout");
  ASSERT_TRUE(alignment.moves());
  EXPECT_GE(alignment.correlation_after() - alignment.correlation_before(), kMinAlignmentGain);
  for (const auto& corner : {std::array<double, 2>{0.1, 0.1}, {0.9, 0.1}, {0.9, 0.9}, {0.1, 0.9}, {0.5, 0.5}}) {
    const auto found = map_point(alignment.homography(), corner[0], corner[1]);
    const auto truth = map_point(kMove, corner[0], corner[1]);
    EXPECT_NEAR(found[0], truth[0], 0.01) << "at " << corner[0] << ", " << corner[1];
    EXPECT_NEAR(found[1], truth[1], 0.01) << "at " << corner[0] << ", " << corner[1];
  }
  std::vector<uint8_t> out;
  const FrameView aligned = alignment.apply(moved.view(), out);
  EXPECT_EQ(aligned.data, out.data());
  EXPECT_EQ(aligned.width, kWidth);
  EXPECT_EQ(aligned.height, kHeight);
  // Inside the part both cameras see, the aligned frame is the reference's, up to resampling.
  EXPECT_LT(mean_difference(reference, out, 6), 4.0);
  EXPECT_GT(mean_difference(reference, moved.rgb, 6), 12.0);
}

TEST(ViewAlignment, LeavesAnUnmovedViewAlone) {
  const Image reference = textured(20);
  const ViewAlignment same(AlignmentImage(reference.view()), ViewTemplate({reference.view()}), "the rollout");
  EXPECT_FALSE(same.moves());
  EXPECT_EQ(same.homography(), (Homography{1, 0, 0, 0, 1, 0, 0, 0, 1}));
  std::vector<uint8_t> out;
  EXPECT_EQ(same.apply(reference.view(), out).data, reference.rgb.data());
}

// Where the demonstration moves something (the square's path), a rollout may start otherwise: only the still view
// is compared, and over it nothing has moved.
TEST(ViewAlignment, ComparesOnlyWhatTheDemonstrationKeepsStill) {
  std::vector<Image> demonstration;
  for (int left = 4; left <= 48; left += 4) demonstration.push_back(textured(left));
  std::vector<FrameView> views;
  for (const Image& frame : demonstration) views.push_back(frame.view());
  const ViewTemplate view(views);
  EXPECT_GT(view.still_share(), 0.5);
  EXPECT_LT(view.still_share(), 0.9);
  EXPECT_EQ(view.still()[0], 1);  // a corner, far from the square's path
  EXPECT_EQ(view.still()[24 * kAlignmentSize / kHeight * kAlignmentSize + kAlignmentSize / 2], 0);  // on it
  const Image elsewhere = textured(30);
  const ViewAlignment alignment(AlignmentImage(elsewhere.view()), view, "the rollout");
  EXPECT_FALSE(alignment.moves());
  EXPECT_GT(alignment.correlation_before(), 0.999);
  // Over the whole frame the square's other place would decorrelate them.
  const ViewAlignment whole(AlignmentImage(elsewhere.view()), ViewTemplate({demonstration.front().view()}),
                            "the rollout");
  EXPECT_LT(whole.correlation_before(), 0.99);
}

TEST(ViewAlignment, RefusesADemonstrationThatNeverKeepsStill) {
  // The light rises over the demonstration: every pixel moves by more than the tolerance.
  std::vector<Image> brightening;
  for (int t = 0; t < 4; ++t) {
    Image frame = textured(20);
    for (uint8_t& v : frame.rgb) v = static_cast<uint8_t>(std::min(255, v / 2 + 20 * t));
    brightening.push_back(frame);
  }
  std::vector<FrameView> views;
  for (const Image& frame : brightening) views.push_back(frame.view());
  const ViewTemplate view(views);
  EXPECT_LT(view.still_share(), kMinStillShare);
  try {
    view.check_alignable();
    FAIL() << "a demonstration with nothing still was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("of the reference's view stays still through it"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ViewAlignment(AlignmentImage(brightening[0].view()), view, "the rollout"), Error);
  EXPECT_THROW(ViewTemplate(std::vector<FrameView>{}), Error);
}

TEST(ViewAlignment, KeepsChannelOrderAndReadsRowStrides) {
  const Image reference = textured(20);
  const Image moved = seen_through(reference, inverse(kMove));
  const ViewAlignment alignment(AlignmentImage(moved.view()), ViewTemplate({reference.view()}), "the rollout");
  ASSERT_TRUE(alignment.moves());
  std::vector<uint8_t> rgb_out;
  alignment.apply(moved.view(), rgb_out);

  // The same pixels with their bytes swapped come out swapped.
  std::vector<uint8_t> bgr = moved.rgb;
  for (size_t i = 0; i < bgr.size(); i += 3) std::swap(bgr[i], bgr[i + 2]);
  const FrameView bgr_view{bgr.data(), kWidth, kHeight, 0, PixelFormat::kBGR};
  EXPECT_EQ(AlignmentImage(bgr_view).grey(), AlignmentImage(moved.view()).grey());
  std::vector<uint8_t> bgr_out;
  const FrameView bgr_aligned = alignment.apply(bgr_view, bgr_out);
  EXPECT_EQ(bgr_aligned.format, PixelFormat::kBGR);
  for (size_t i = 0; i < bgr_out.size(); i += 3) std::swap(bgr_out[i], bgr_out[i + 2]);
  EXPECT_EQ(bgr_out, rgb_out);

  // Rows padded to 200 bytes: the padding is never read.
  const size_t stride = 200;
  std::vector<uint8_t> padded(stride * kHeight, 255);
  for (int y = 0; y < kHeight; ++y) {
    std::copy_n(moved.rgb.begin() + y * kWidth * 3, kWidth * 3, padded.begin() + y * stride);
  }
  const FrameView padded_view{padded.data(), kWidth, kHeight, stride, PixelFormat::kRGB};
  EXPECT_EQ(AlignmentImage(padded_view).grey(), AlignmentImage(moved.view()).grey());
  std::vector<uint8_t> padded_out;
  alignment.apply(padded_view, padded_out);
  EXPECT_EQ(padded_out, rgb_out);
}

TEST(ViewAlignment, NamesAFrameWithoutContrast) {
  const Image reference = textured(20);
  const Image flat{kWidth, kHeight, std::vector<uint8_t>(kWidth * kHeight * 3, 90)};
  try {
    ViewAlignment(AlignmentImage(flat.view()), ViewTemplate({reference.view()}), "the episode's first frame");
    FAIL() << "a flat rollout frame was aligned";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kArgument);
    EXPECT_NE(std::string(e.what()).find("view alignment: the episode's first frame has no contrast where the "
                                         "demonstration keeps still"), std::string::npos) << e.what();
  }
  try {
    ViewTemplate({flat.view()}).check_alignable();
    FAIL() << "a flat reference frame was accepted to align to";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the reference's first frame has no contrast"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(AlignmentImage(FrameView{nullptr, kWidth, kHeight, 0, PixelFormat::kRGB}), Error);
}

// The square sliding across the texture, 16 frames, and the same seen by the moved camera.
std::vector<Image> sliding(const Homography* camera_move) {
  std::vector<Image> frames;
  for (int t = 0; t < 16; ++t) {
    const Image frame = textured(4 + 3 * t);
    frames.push_back(camera_move ? seen_through(frame, inverse(*camera_move)) : frame);
  }
  return frames;
}

std::vector<FrameView> views(const std::vector<Image>& frames) {
  std::vector<FrameView> out;
  for (const Image& f : frames) out.push_back(f.view());
  return out;
}

// Sum over the scored steps of |score − the clean replay's score|, over every reference clip.
double score_distance(const std::vector<Step>& steps, const std::vector<Step>& clean) {
  double sum = 0;
  for (size_t t = 0; t < steps.size(); ++t) {
    for (size_t j = 0; j < steps[t].scores.size(); ++j) sum += std::abs(steps[t].scores[j] - clean[t].scores[j]);
  }
  return sum;
}

class AlignedSessionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = Model::load(std::string(RARM_TEST_DATA_DIR) + "/tiny_model.safetensors");
    clean_ = sliding(nullptr);
    moved_ = sliding(&kMove);
    reference_ = Reference::from_frames(model_, views(clean_));
    aligned_reference_ = with_transforms({view_alignment()});
    plain_.keep_scores = true;
  }
  std::shared_ptr<const Reference> with_transforms(std::vector<std::shared_ptr<const FrameTransform>> transforms) {
    ReferenceOptions options;
    options.transforms = std::move(transforms);
    return Reference::from_frames(model_, views(clean_), options);
  }
  std::vector<Step> push_each(RewardSession& session, const std::vector<Image>& frames) {
    std::vector<Step> steps;
    for (const FrameView& f : views(frames)) steps.push_back(session.push(f));
    return steps;
  }

  std::shared_ptr<const Model> model_;
  std::vector<Image> clean_, moved_;
  std::shared_ptr<const Reference> reference_, aligned_reference_;
  SessionOptions plain_;
};

// The reference replayed by the moved camera: aligned, it scores nearly as the reference itself does, however
// it is pushed; a reset lets the next episode's first frame set a new alignment.
TEST_F(AlignedSessionTest, AlignedReplayScoresAsTheReference) {
  RewardSession clean(reference_, plain_), unaligned(reference_, plain_), aligned(aligned_reference_, plain_);
  EXPECT_EQ(view_alignment_of(aligned), nullptr);
  const std::vector<Step> expected = push_each(clean, clean_);
  const std::vector<Step> with = push_each(aligned, moved_);
  ASSERT_NE(view_alignment_of(aligned), nullptr);
  EXPECT_TRUE(view_alignment_of(aligned)->moves());
  EXPECT_EQ(view_alignment_of(clean), nullptr);
  const double without = score_distance(push_each(unaligned, moved_), expected);
  EXPECT_GT(without, 0.0);
  // Not 0: resampling, and the edges the moved camera did not see, which repeat its edge pixels.
  EXPECT_LT(score_distance(with, expected), 0.5 * without);

  RewardSession all(aligned_reference_, plain_);
  EXPECT_EQ(score_distance(all.push_all(views(moved_)), with), 0.0);
  RewardSession batch_aligned(aligned_reference_, plain_), batch_plain(reference_, plain_);
  ThreadPool pool(1);
  std::vector<Step> from_aligned, from_plain;
  for (size_t t = 0; t < moved_.size(); ++t) {
    const auto steps = RewardSession::push_batch({&batch_aligned, &batch_plain},
                                                 {moved_[t].view(), clean_[t].view()}, pool);
    from_aligned.push_back(steps[0]);
    from_plain.push_back(steps[1]);
  }
  EXPECT_EQ(score_distance(from_aligned, with), 0.0);
  EXPECT_EQ(score_distance(from_plain, expected), 0.0);

  // The next episode is filmed by the reference's camera again: nothing is moved, so the scores are exact.
  aligned.reset();
  EXPECT_EQ(view_alignment_of(aligned), nullptr);
  EXPECT_EQ(score_distance(push_each(aligned, clean_), expected), 0.0);
  EXPECT_FALSE(view_alignment_of(aligned)->moves());
}

TEST_F(AlignedSessionTest, AligningAndColourMatchingTogether) {
  // The moved camera under other light: with both maps the replay scores nearly as the reference does.
  std::vector<Image> relit = moved_;
  for (Image& frame : relit) {
    for (uint8_t& v : frame.rgb) v = static_cast<uint8_t>(std::lround(0.8 * v + 20));
  }
  RewardSession clean(reference_, plain_), aligned_only(aligned_reference_, plain_),
      matched(with_transforms({view_alignment(), colour_matching()}), plain_);
  const std::vector<Step> expected = push_each(clean, clean_);
  const double one_map = score_distance(push_each(aligned_only, relit), expected);
  EXPECT_LT(score_distance(push_each(matched, relit), expected), 0.5 * one_map);
}

TEST_F(AlignedSessionTest, RefusesEncodedFramesAndNamesAFlatFirstFrame) {
  RewardSession session(aligned_reference_, plain_);
  const Image flat{kWidth, kHeight, std::vector<uint8_t>(kWidth * kHeight * 3, 90)};
  try {
    session.push(flat.view());
    FAIL() << "a flat first frame was aligned";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the episode's first frame has no contrast"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(session.frames_seen(), 0);
  RewardSession clean(reference_, plain_);
  EXPECT_EQ(score_distance(push_each(session, clean_), push_each(clean, clean_)), 0.0);

  ThreadPool pool(1);
  try {
    session.push_encoded(model_->encode_frame(clean_[0].view(), pool));
    FAIL() << "push_encoded accepted tokens in an aligning session";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame transforms cannot change"), std::string::npos) << e.what();
  }
}

// rarm eval's wrapper aligns each rollout to each reference before the inner comparator scores it.
TEST(AlignedComparator, ScoresTheAlignedFrames) {
  const auto model = Model::load(std::string(RARM_TEST_DATA_DIR) + "/tiny_model.safetensors");
  const std::vector<Image> clean = sliding(nullptr), moved = sliding(&kMove);
  const eval::NamedComparator plain = eval::model_comparator("model", model);
  const eval::NamedComparator aligning = eval::transformed_for_reference(plain, {view_alignment()});
  EXPECT_EQ(aligning.name, "model");
  const auto plain_scorer = plain.calibrate({&clean}, {});
  const auto aligning_scorer = aligning.calibrate({&clean}, {});

  std::vector<FrameView> clean_views;
  for (const Image& frame : clean) clean_views.push_back(frame.view());
  const ViewAlignment alignment(AlignmentImage(moved.front().view()), ViewTemplate(clean_views), "the rollout");
  ASSERT_TRUE(alignment.moves());
  std::vector<Image> by_hand = moved;
  std::vector<uint8_t> buffer;
  for (Image& frame : by_hand) {
    alignment.apply(frame.view(), buffer);
    frame.rgb = buffer;
  }
  const auto got = aligning_scorer->score(moved);
  const auto expected = plain_scorer->score(by_hand);
  EXPECT_EQ(score_distance(got, expected), 0.0);
  EXPECT_GT(score_distance(plain_scorer->score(moved), expected), 0.0);
}

}  // namespace
}  // namespace rarm
