// SPDX-License-Identifier: Apache-2.0
// Change rebasing (rarm/experimental/rebase.h): a change of appearance that stays for the whole episode cancels
// out exactly, the reference's first frame is resized to the episode's, channel order and row strides are kept,
// and a session or `rarm eval` on rebased frames scores the overlaid rollout as the clean one.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "model_comparator.h"
#include "rarm/error.h"
#include "rarm/experimental/rebase.h"
#include "rarm/session.h"
#include "testutil/moving_square.h"
#include "transformed_comparator.h"

namespace rarm {
namespace {

using testing::kSide;
using testing::moving_square;

// A highlight over the top rows of every frame: +40 on every channel, never saturating the background.
std::vector<Image> highlighted(std::vector<Image> frames) {
  for (Image& frame : frames) {
    for (size_t i = 0; i < static_cast<size_t>(kSide) * 6 * 3; ++i) {
      frame.rgb[i] = static_cast<uint8_t>(frame.rgb[i] + 40);
    }
  }
  return frames;
}

std::vector<FrameView> views(const std::vector<Image>& frames) {
  std::vector<FrameView> out;
  for (const Image& frame : frames) out.push_back(frame.view());
  return out;
}

// `frames` through a change-rebasing episode matched to `reference`.
std::vector<std::vector<uint8_t>> rebased(const std::vector<Image>& reference, const std::vector<FrameView>& frames) {
  const auto transform = change_rebasing();
  const auto demonstration = transform->prepare(views(reference));
  auto episode = transform->open(*demonstration);
  episode->start(frames.front());
  std::vector<std::vector<uint8_t>> out;
  for (const FrameView& frame : frames) {
    std::vector<uint8_t> buffer;
    const FrameView view = episode->apply(frame, buffer);
    EXPECT_EQ(view.data, buffer.data());
    EXPECT_EQ(view.format, frame.format);
    out.push_back(buffer);
  }
  return out;
}

TEST(ChangeRebasing, AChangeThatStaysForTheEpisodeCancelsOut) {
  const std::vector<Image> clean = moving_square(), lit = highlighted(clean);
  const auto got = rebased(clean, views(lit));
  for (size_t t = 0; t < clean.size(); ++t) EXPECT_EQ(got[t], clean[t].rgb) << "frame " << t;
}

TEST(ChangeRebasing, WhatMovesIsAddedToTheReferencesFirstFrame) {
  // The reference's first frame is darker: what the episode shows is its change since its first frame.
  std::vector<Image> reference = moving_square();
  for (uint8_t& v : reference.front().rgb) v = static_cast<uint8_t>(v / 2);
  const std::vector<Image> rollout = moving_square();
  const auto got = rebased(reference, views(rollout));
  EXPECT_EQ(got.front(), reference.front().rgb);
  for (size_t i = 0; i < got[20].size(); ++i) {
    const int expected = reference.front().rgb[i] + rollout[20].rgb[i] - rollout.front().rgb[i];
    ASSERT_EQ(got[20][i], std::clamp(expected, 0, 255)) << "byte " << i;
  }
}

TEST(ChangeRebasing, KeepsChannelOrderAndRowStrideAndResizesTheReference) {
  const std::vector<Image> clean = moving_square(), lit = highlighted(clean);
  // The rollout as BGR rows padded by 5 bytes: the output is packed BGR, and still the clean frames.
  std::vector<std::vector<uint8_t>> padded;
  std::vector<FrameView> bgr;
  const size_t stride = kSide * 3 + 5;
  for (const Image& frame : lit) {
    std::vector<uint8_t>& rows = padded.emplace_back(stride * kSide, 7);
    for (int p = 0; p < kSide * kSide; ++p) {
      for (int c = 0; c < 3; ++c) rows[(p / kSide) * stride + (p % kSide) * 3 + c] = frame.rgb[p * 3 + 2 - c];
    }
  }
  for (const auto& rows : padded) bgr.push_back({rows.data(), kSide, kSide, stride, PixelFormat::kBGR});
  const auto got = rebased(clean, bgr);
  for (int p = 0; p < kSide * kSide; ++p) {
    for (int c = 0; c < 3; ++c) ASSERT_EQ(got[9][p * 3 + 2 - c], clean[9].rgb[p * 3 + c]) << "pixel " << p;
  }
  // A reference twice the size is resized to the episode's frames: a uniform frame stays uniform.
  const Image big{2 * kSide, 2 * kSide, std::vector<uint8_t>(4 * kSide * kSide * 3, 90)};
  const auto from_big = rebased({big}, views(clean));
  EXPECT_EQ(from_big.front(), std::vector<uint8_t>(kSide * kSide * 3, 90));
}

TEST(ChangeRebasing, RefusesAFrameOfAnotherSize) {
  const auto transform = change_rebasing();
  const std::vector<Image> clean = moving_square();
  auto episode = transform->open(*transform->prepare(views(clean)));
  episode->start(clean.front().view());
  const Image small{8, 8, std::vector<uint8_t>(8 * 8 * 3, 50)};
  std::vector<uint8_t> buffer;
  try {
    episode->apply(small.view(), buffer);
    FAIL() << "a frame of another size was rebased";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("change rebasing: the frame is 8x8 but the episode's first frame was 32x32"),
              std::string::npos) << e.what();
  }
  EXPECT_THROW(transform->prepare({}), Error);
}

TEST(ChangeRebasing, SessionsAndTheEvalScoreTheHighlightedRolloutAsTheCleanOne) {
  const auto model = Model::load(std::string(RARM_TEST_DATA_DIR) + "/tiny_model.safetensors");
  const std::vector<Image> clean = moving_square(), lit = highlighted(clean);
  ReferenceOptions rebasing;
  rebasing.transforms = {change_rebasing()};
  const auto plain_reference = Reference::from_frames(model, views(clean));
  const auto rebased_reference = Reference::from_frames(model, views(clean), rebasing);
  EXPECT_EQ(rebased_reference->self_scores(), plain_reference->self_scores());  // its own frames are unchanged
  SessionOptions options;
  options.keep_scores = true;
  RewardSession expected_session(plain_reference, options), lit_plain(plain_reference, options),
      lit_rebased(rebased_reference, options);
  const std::vector<Step> expected = expected_session.push_all(views(clean));
  const std::vector<Step> without = lit_plain.push_all(views(lit)), with = lit_rebased.push_all(views(lit));
  size_t differing = 0;
  for (size_t t = 0; t < expected.size(); ++t) {
    EXPECT_EQ(with[t].scores, expected[t].scores) << "frame " << t;
    differing += without[t].scores != expected[t].scores;
  }
  EXPECT_GT(differing, 0u) << "the highlight does not change the plain scores";

  const eval::NamedComparator plain = eval::model_comparator("model", model);
  const auto scorer = eval::transformed_for_reference(plain, {change_rebasing()}).calibrate({&clean}, {});
  const auto steps = scorer->score(lit);
  for (size_t t = 0; t < expected.size(); ++t) EXPECT_EQ(steps[t].scores, expected[t].scores) << "frame " << t;
}

}  // namespace
}  // namespace rarm
