// SPDX-License-Identifier: Apache-2.0
// Overlay repair (rarm/experimental/overlay_repair.h): which pixels are an overlay, which are not, and a session
// that scores an overlaid rollout as the clean one where the overlay hides nothing the demonstration shows.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "rarm/error.h"
#include "rarm/experimental/overlay_repair.h"
#include "testutil/moving_square.h"

namespace rarm {
namespace {

using testing::kBackground;
using testing::kSide;
using testing::moving_square;

// `frames` with a block of `value` over rows [top, bottom) and columns [left, right): the square slides along
// rows 12-19, so a block above row 12 covers only what the demonstration always shows as background.
std::vector<Image> with_block(std::vector<Image> frames, int top, int bottom, int left, int right,
                              uint8_t value = 200) {
  for (Image& frame : frames) {
    for (int y = top; y < bottom; ++y) {
      for (int x = left; x < right; ++x) {
        for (int c = 0; c < 3; ++c) frame.rgb[(y * kSide + x) * 3 + c] = value;
      }
    }
  }
  return frames;
}

bool at(const std::vector<uint8_t>& mask, int y, int x) { return mask.at(static_cast<size_t>(y) * kSide + x) != 0; }

OverlayRepairOptions options(int grow, double min_area) {
  OverlayRepairOptions o;
  o.grow = grow;
  o.min_area = min_area;
  return o;
}

TEST(FindOverlay, FindsABlockUnlikeTheDemonstrationAndGrowsIt) {
  const std::vector<Image> demo = moving_square();
  const Image first = with_block(demo, 0, 10, 4, 28).front();
  const std::vector<uint8_t> mask = find_overlay(demo, first.view(), options(1, 0.05));
  ASSERT_EQ(mask.size(), static_cast<size_t>(kSide * kSide));
  EXPECT_TRUE(at(mask, 0, 4) && at(mask, 9, 27));
  EXPECT_TRUE(at(mask, 10, 10) && at(mask, 5, 3));    // grown by one pixel
  EXPECT_FALSE(at(mask, 11, 10) || at(mask, 5, 2));   // and no further
  EXPECT_FALSE(at(mask, 15, 10));                     // the square's row shows background at times: like the demo
}

TEST(FindOverlay, WhatTheDemonstrationShowsAtSomeTimeIsNoOverlay) {
  const std::vector<Image> demo = moving_square();
  for (size_t t : {size_t{0}, demo.size() / 2, demo.size() - 1}) {  // a start, a frozen probe, a reversed rollout
    EXPECT_TRUE(find_overlay(demo, demo[t].view(), options(3, 0.0)).empty()) << "frame " << t;
  }
}

TEST(FindOverlay, LeavesAnOverlaySmallerThanTheLeastAreaAndFillsHoles) {
  const std::vector<Image> demo = moving_square();
  const Image dot = with_block(demo, 2, 6, 2, 6).front();  // 16 pixels, 24 grown: 2.3 % of the frame
  EXPECT_TRUE(find_overlay(demo, dot.view(), options(1, 0.05)).empty());
  EXPECT_FALSE(find_overlay(demo, dot.view(), options(1, 0.01)).empty());
  // A ring: its middle shows the background the demonstration shows, but the ring encloses it.
  const Image ring = with_block(with_block(demo, 0, 11, 2, 20), 3, 8, 6, 16, kBackground).front();
  const std::vector<uint8_t> mask = find_overlay(demo, ring.view(), options(0, 0.01));
  EXPECT_TRUE(at(mask, 5, 10));
}

TEST(FindOverlay, NamesWhatIsWrong) {
  const std::vector<Image> demo = moving_square();
  const Image small{8, 8, std::vector<uint8_t>(8 * 8 * 3, 50)};
  try {
    find_overlay(demo, small.view());
    FAIL() << "a first frame of another size was compared";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("overlay repair: demonstration frame 0 is 32x32 but the episode's first "
                                         "frame is 8x8"), std::string::npos) << e.what();
  }
  EXPECT_THROW(find_overlay({}, small.view()), Error);
  OverlayRepairOptions bad;
  bad.min_area = 1.5;
  EXPECT_THROW(find_overlay(demo, demo[0].view(), bad), Error);
  bad = {};
  bad.level = -1;
  EXPECT_THROW(find_overlay(demo, demo[0].view(), bad), Error);
}

class OverlayRepairSessionTest : public ::testing::Test {
 protected:
  std::shared_ptr<const Model> model = Model::load(std::string(RARM_TEST_DATA_DIR) + "/tiny_model.safetensors");
  std::vector<Image> clean = moving_square();
  SessionOptions session_options() const {
    SessionOptions o;
    o.keep_scores = true;
    return o;
  }
  OverlayRepairSession repairing() const {
    return OverlayRepairSession(model, views_of(clean), {}, session_options(), options(1, 0.05));
  }
};

TEST_F(OverlayRepairSessionTest, ScoresAnOverlaidRolloutAsTheCleanOne) {
  // The block covers only background the demonstration shows there, so repaired, both sides are the clean ones.
  const std::vector<Image> lit = with_block(clean, 0, 10, 4, 28);
  RewardSession plain(Reference::from_frames(model, views_of(clean)), session_options());
  const std::vector<Step> expected = plain.push_all(views_of(clean));
  plain.reset();
  const std::vector<Step> unrepaired = plain.push_all(views_of(lit));
  OverlayRepairSession session = repairing();
  const std::vector<Step> repaired = session.push_all(views_of(lit));
  EXPECT_GT(session.overlay_area(), 0.25);
  // Encoded again for the episode: repaired where it shows only background, the demonstration is as it was.
  EXPECT_NE(session.reference(), plain.reference_ptr());
  EXPECT_EQ(session.reference()->self_scores(), plain.reference().self_scores());
  size_t differing = 0;
  for (size_t t = 0; t < expected.size(); ++t) {
    EXPECT_EQ(repaired[t].scores, expected[t].scores) << "frame " << t;
    differing += unrepaired[t].scores != expected[t].scores;
  }
  EXPECT_GT(differing, 0u) << "the block does not change the plain scores";

  // The next episode is clean: nothing is repaired, frame by frame as in one batch.
  session.reset();
  EXPECT_EQ(session.overlay_area(), 0.0);
  for (size_t t = 0; t < clean.size(); ++t) {
    EXPECT_EQ(session.push(clean[t].view()).scores, expected[t].scores) << "frame " << t;
  }
  EXPECT_EQ(session.overlay_area(), 0.0);
  EXPECT_EQ(session.frames_seen(), static_cast<int64_t>(clean.size()));
  EXPECT_EQ(session.progress(), plain.progress());
}

TEST_F(OverlayRepairSessionTest, RefusesAFrameOfAnotherSizeAndStaysUsable) {
  OverlayRepairSession session = repairing();
  const Image small{8, 8, std::vector<uint8_t>(8 * 8 * 3, 50)};
  EXPECT_THROW(session.push(small.view()), Error);
  EXPECT_EQ(session.frames_seen(), 0);
  session.push(clean[0].view());
  try {
    session.push(small.view());
    FAIL() << "a frame of another size was scored";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("overlay repair: the frame is 8x8 but the demonstration's frames are 32x32"),
              std::string::npos) << e.what();
  }
  EXPECT_EQ(session.frames_seen(), 1);
  EXPECT_NO_THROW(session.push(clean[1].view()));
}

TEST_F(OverlayRepairSessionTest, RefusesADemonstrationOfMixedSizes) {
  std::vector<Image> mixed = clean;
  mixed[3] = Image{8, 8, std::vector<uint8_t>(8 * 8 * 3, 50)};
  try {
    OverlayRepairSession session(model, views_of(mixed));
    FAIL() << "a demonstration of mixed sizes was taken";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("reference frame 3 is 8x8 but frame 0 is 32x32"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace rarm
