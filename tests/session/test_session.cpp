// SPDX-License-Identifier: Apache-2.0
// Reference and RewardSession on the tiny model: streaming equals batch and encoded frames, frames encoded
// only when used, thread counts and shared use, bad frames and tokens, blank frames, reset; and on the shipped
// model with the sample demonstration, rollouts that must earn nothing.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <thread>

#include <gtest/gtest.h>

#include "rarm/error.h"
#include "rarm/progress_gate.h"
#include "rarm/reference.h"
#include "rarm/score_source.h"
#include "rarm/experimental/rebase.h"
#include "rarm/session.h"
#include "rarm/video.h"
#include "rarm/experimental/colour_match.h"
#include "rarm/experimental/view_align.h"
#include "rarm/experimental/focus.h"

namespace rarm {
namespace {

const std::string kTinyModel = std::string(RARM_TEST_DATA_DIR) + "/tiny_model.safetensors";

// A square moving left to right over a gradient: `count` RGB frames of 48×40, offset by `shift` pixels.
std::vector<std::vector<uint8_t>> moving_square(int count, int shift = 0) {
  const int w = 48, h = 40;
  std::vector<std::vector<uint8_t>> frames;
  for (int t = 0; t < count; ++t) {
    std::vector<uint8_t> rgb(w * h * 3);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const bool square = x >= shift + 2 * t && x < shift + 2 * t + 10 && y >= 15 && y < 25;
        uint8_t* p = &rgb[(y * w + x) * 3];
        p[0] = square ? 230 : static_cast<uint8_t>(40 + 3 * x);
        p[1] = square ? 200 : static_cast<uint8_t>(60 + 4 * y);
        p[2] = square ? 30 : 120;
      }
    }
    frames.push_back(std::move(rgb));
  }
  return frames;
}

std::vector<FrameView> views(const std::vector<std::vector<uint8_t>>& frames) {
  std::vector<FrameView> out;
  for (const auto& f : frames) out.push_back({f.data(), 48, 40, 0, PixelFormat::kRGB});
  return out;
}

void expect_same_steps(const std::vector<Step>& a, const std::vector<Step>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    SCOPED_TRACE("step " + std::to_string(i));
    EXPECT_EQ(a[i].frame_index, b[i].frame_index);
    EXPECT_EQ(a[i].scored, b[i].scored);
    EXPECT_EQ(a[i].reward, b[i].reward);
    EXPECT_EQ(a[i].progress, b[i].progress);
    EXPECT_EQ(a[i].matched_clip, b[i].matched_clip);
    EXPECT_EQ(a[i].confident, b[i].confident);
    EXPECT_EQ(a[i].scores, b[i].scores);
    if (a[i].scored) {
      EXPECT_EQ(a[i].match_score, b[i].match_score);
    }
  }
}

class SessionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = Model::load(kTinyModel);
    reference_frames_ = moving_square(16);
    reference_ = Reference::from_frames(model_, views(reference_frames_));
    rollout_frames_ = moving_square(20, 3);
  }
  std::vector<Step> push_each(RewardSession& session) {
    std::vector<Step> steps;
    for (const FrameView& f : views(rollout_frames_)) steps.push_back(session.push(f));
    return steps;
  }

  std::shared_ptr<const Model> model_;
  std::vector<std::vector<uint8_t>> reference_frames_, rollout_frames_;
  std::shared_ptr<const Reference> reference_;
};

TEST_F(SessionTest, ReferenceLabelsThresholdsAndCalibration) {
  // Tiny model: clips of 3 frames at stride 2 → a clip spans 5 frames; 16 frames give 12 clips.
  EXPECT_EQ(reference_->frame_stride(), 2);
  ASSERT_EQ(reference_->clip_count(), 12);
  const int M = reference_->clip_count();
  EXPECT_EQ(reference_->progress_labels().front(), 0.0f);
  EXPECT_EQ(reference_->progress_labels().back(), 1.0f);
  EXPECT_FLOAT_EQ(reference_->progress_labels()[3], 3.0f / 11);
  EXPECT_FLOAT_EQ(reference_->slack(), 0.5f);  // the tiny model's default, in score units
  for (int j = 0; j < M; ++j) {
    float row_max = -INFINITY;
    for (int k = 0; k < M; ++k) row_max = std::max(row_max, reference_->self_scores()[j * M + k]);
    EXPECT_EQ(reference_->self_max()[j], row_max);
    EXPECT_FLOAT_EQ(reference_->thresholds()[j], row_max - 0.5f);
  }
  EXPECT_GT(reference_->score_spread(), 0.0f);
  ReferenceOptions spread;
  spread.slack = 2.0;
  spread.slack_unit = SlackUnit::kSpread;
  const auto scaled = Reference::from_frames(model_, views(reference_frames_), spread);
  EXPECT_FLOAT_EQ(scaled->slack(), 2.0f * scaled->score_spread());
}

TEST_F(SessionTest, ReplayingTheReferenceReproducesItsSelfScores) {
  SessionOptions options;
  options.keep_scores = true;
  RewardSession session(reference_, options);
  const int M = reference_->clip_count();
  for (const FrameView& f : views(reference_frames_)) {
    const Step step = session.push(f);
    if (!step.scored) continue;
    const int j = static_cast<int>(step.frame_index) - 4;  // the clip ending here is reference clip j
    const std::vector<float> row(reference_->self_scores().begin() + j * M,
                                 reference_->self_scores().begin() + (j + 1) * M);
    EXPECT_EQ(step.scores, row) << "frame " << step.frame_index;
  }
}

TEST_F(SessionTest, TooShortReferenceNamesTheNeed) {
  const auto frames = moving_square(4);
  try {
    Reference::from_frames(model_, views(frames));
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kArgument);
    EXPECT_NE(std::string(e.what()).find("has 4 frames; a clip of 3 frames at stride 2 needs at least 5"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(SessionTest, StreamingEqualsBatch) {
  SessionOptions options;
  options.keep_scores = true;
  RewardSession streaming(reference_, options), batch(reference_, options);
  expect_same_steps(push_each(streaming), batch.push_all(views(rollout_frames_)));
}

TEST_F(SessionTest, ScoresEveryKthFrameAndEncodesOnlyWhatClipsUse) {
  SessionOptions options;
  options.score_every = 4;
  RewardSession session(reference_, options);
  const std::vector<Step> steps = push_each(session);
  for (const Step& s : steps) {
    const bool due = s.frame_index >= 4 && (s.frame_index - 4) % 4 == 0;
    EXPECT_EQ(s.scored, due) << s.frame_index;
    if (!s.scored) {
      EXPECT_EQ(s.reward, 0.0f);
    }
  }
  // Scored at 4, 8, 12, 16 (and next at 20) with clips {t−4, t−2, t}: only the even frames 0…18 are
  // encoded; the odd ones belong to no scored clip.
  EXPECT_EQ(session.frames_encoded(), 10);
  EXPECT_EQ(session.frames_seen(), 20);
}

TEST_F(SessionTest, ProgressIsMonotoneAndBinaryRewardsCountIncreases) {
  RewardSession session(reference_);
  float previous = 0;
  int increases = 0;
  float total = 0;
  for (const Step& s : push_each(session)) {
    EXPECT_GE(s.progress, previous);
    increases += s.progress > previous;
    total += s.reward;
    previous = s.progress;
  }
  EXPECT_EQ(total, static_cast<float>(increases));
}

TEST_F(SessionTest, SameResultsForOneAndTwoThreads) {
  SessionOptions one, two;
  one.keep_scores = two.keep_scores = true;
  two.n_threads = 2;
  ReferenceOptions two_threads;
  two_threads.n_threads = 2;
  RewardSession a(reference_, one);
  RewardSession b(Reference::from_frames(model_, views(reference_frames_), two_threads), two);
  expect_same_steps(push_each(a), push_each(b));
}

TEST_F(SessionTest, SessionsSharingModelAndReferenceRunConcurrently) {
  SessionOptions options;
  options.keep_scores = true;
  RewardSession sequential(reference_, options);
  const std::vector<Step> expected = push_each(sequential);
  constexpr int kThreads = 4;
  std::vector<std::vector<Step>> results(kThreads);
  std::vector<std::thread> threads;
  for (int i = 0; i < kThreads; ++i) {
    threads.emplace_back([&, i] {
      RewardSession session(reference_, options);
      results[i] = push_each(session);
    });
  }
  for (auto& t : threads) t.join();
  for (const auto& r : results) expect_same_steps(r, expected);
}

TEST_F(SessionTest, PushBatchEqualsIndividualPushes) {
  SessionOptions options;
  options.keep_scores = true;
  options.score_every = 3;
  const auto other_rollout = moving_square(20, 9);
  RewardSession a(reference_, options), b(reference_, options);
  RewardSession solo_a(reference_, options), solo_b(reference_, options);
  ThreadPool pool(2);
  const auto va = views(rollout_frames_), vb = views(other_rollout);
  for (size_t t = 0; t < va.size(); ++t) {
    const std::vector<Step> batch = RewardSession::push_batch({&a, &b}, {va[t], vb[t]}, pool);
    expect_same_steps({batch[0], batch[1]}, {solo_a.push(va[t]), solo_b.push(vb[t])});
  }
}

TEST_F(SessionTest, PushBatchRejectsBadInputBeforeChangingAnySession) {
  RewardSession a(reference_), b(reference_);
  ThreadPool pool(1);
  const auto v = views(rollout_frames_);
  EXPECT_THROW(RewardSession::push_batch({&a, &a}, {v[0], v[1]}, pool), Error);
  EXPECT_THROW(RewardSession::push_batch({&a}, {v[0], v[1]}, pool), Error);
  try {
    RewardSession::push_batch({&a, &b}, {v[0], FrameView{}}, pool);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame of session 1"), std::string::npos) << e.what();
  }
  EXPECT_EQ(a.frames_seen(), 0);
  EXPECT_EQ(b.frames_seen(), 0);
}

TEST_F(SessionTest, EncodedFramesGiveTheStepsOfTheFramesAgainstEveryReference) {
  SessionOptions options;
  options.keep_scores = true;
  options.score_every = 3;
  const auto other = Reference::from_frames(model_, views(moving_square(16, 6)));
  ThreadPool pool(2);
  const std::vector<std::vector<float>> encoded = model_->encode_frames(views(rollout_frames_), pool);
  ASSERT_EQ(encoded.size(), rollout_frames_.size());
  for (const auto& reference : {reference_, other}) {
    RewardSession by_frame(reference, options), by_encoding(reference, options);
    std::vector<Step> steps;
    for (const std::vector<float>& frame : encoded) steps.push_back(by_encoding.push_encoded(frame));
    expect_same_steps(steps, by_frame.push_all(views(rollout_frames_)));
    EXPECT_EQ(by_encoding.frames_encoded(), by_frame.frames_encoded());
  }
  EXPECT_EQ(encoded[4], model_->encode_frame(views(rollout_frames_)[4], pool));
  std::vector<FrameView> broken = views(rollout_frames_);
  broken[2].data = nullptr;
  try {
    model_->encode_frames(broken, pool);
    FAIL() << "a frame without pixels was encoded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame 2: frame has no pixel data"), std::string::npos) << e.what();
  }
}

TEST_F(SessionTest, RejectedEncodingLeavesTheSessionUsable) {
  SessionOptions options;
  options.keep_scores = true;
  RewardSession clean(reference_, options), disturbed(reference_, options);
  ThreadPool pool(1);
  const std::vector<std::vector<float>> encoded = model_->encode_frames(views(rollout_frames_), pool);
  std::vector<Step> steps;
  for (size_t t = 0; t < encoded.size(); ++t) {
    if (t == 5) {
      std::vector<float> short_frame(encoded[t].begin(), encoded[t].end() - 1);
      try {
        disturbed.push_encoded(short_frame);
        FAIL() << "a pooled frame one value short was accepted";
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("pooled frame has"), std::string::npos) << e.what();
      }
    }
    steps.push_back(disturbed.push_encoded(encoded[t]));
  }
  expect_same_steps(steps, push_each(clean));
}

// Non-finite tokens are refused when pushed, naming the frame and the value, and leave the session as it was:
// kept, they would poison every clip they belong to (each then throwing) until reset().
TEST_F(SessionTest, NonFiniteTokensAreRefusedAndLeaveTheSessionUsable) {
  SessionOptions options;
  options.keep_scores = true;
  RewardSession clean(reference_, options), disturbed(reference_, options);
  ThreadPool pool(1);
  const std::vector<std::vector<float>> encoded = model_->encode_frames(views(rollout_frames_), pool);
  const int dim = model_->config().encoder_dim;
  std::vector<Step> steps;
  for (size_t t = 0; t < encoded.size(); ++t) {
    for (const float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
      if (t != 3 && t != 8) continue;  // frame 3 is unscored, frame 8 scored (clips span 5 frames)
      std::vector<float> poisoned = encoded[t];
      const size_t index = 2 * static_cast<size_t>(dim) + 7;  // token 2, channel 7
      poisoned[index] = bad;
      try {
        disturbed.push_encoded(poisoned);
        ADD_FAILURE() << "tokens holding " << bad << " were accepted at frame " << t;
      } catch (const Error& e) {
        EXPECT_EQ(e.code(), ErrorCode::kArgument);
        const std::string expected = "frame " + std::to_string(t) + ": pooled frame holds " +
                                     (std::isnan(bad) ? "nan" : "inf") + " at value " + std::to_string(index) +
                                     " (token 2, channel 7)";
        EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
      }
      EXPECT_EQ(disturbed.frames_seen(), static_cast<int64_t>(t));
    }
    steps.push_back(disturbed.push_encoded(encoded[t]));
  }
  expect_same_steps(steps, push_each(clean));
}

TEST_F(SessionTest, RejectedFrameLeavesTheSessionUsable) {
  SessionOptions options;
  options.keep_scores = true;
  RewardSession clean(reference_, options), disturbed(reference_, options);
  const std::vector<Step> expected = push_each(clean);
  const auto v = views(rollout_frames_);
  std::vector<Step> steps;
  for (size_t t = 0; t < v.size(); ++t) {
    if (t == 6) {
      EXPECT_THROW(disturbed.push(FrameView{nullptr, 48, 40, 0, PixelFormat::kRGB}), Error);
      EXPECT_THROW(disturbed.push(FrameView{v[t].data, 48, 40, 100, PixelFormat::kRGB}), Error);
      EXPECT_THROW(disturbed.push(FrameView{v[t].data, 0, 40, 0, PixelFormat::kRGB}), Error);
    }
    steps.push_back(disturbed.push(v[t]));
  }
  expect_same_steps(steps, expected);
}

TEST_F(SessionTest, ResetStartsANewEpisode) {
  SessionOptions options;
  options.keep_scores = true;
  RewardSession session(reference_, options);
  const std::vector<Step> first = push_each(session);
  session.reset();
  EXPECT_EQ(session.progress(), 0.0f);
  EXPECT_EQ(session.frames_seen(), 0);
  expect_same_steps(push_each(session), first);
}

// The frames under other light: red 20 lower, green 30 higher, blue doubled about 50 (b → 2b − 50). Their
// colour match to frames lit as before undoes it exactly (no level saturates).
std::vector<std::vector<uint8_t>> relit(std::vector<std::vector<uint8_t>> frames) {
  for (auto& rgb : frames) {
    for (size_t i = 0; i < rgb.size(); i += 3) {
      rgb[i] = static_cast<uint8_t>(rgb[i] - 20);
      rgb[i + 1] = static_cast<uint8_t>(rgb[i + 1] + 30);
      rgb[i + 2] = static_cast<uint8_t>(2 * rgb[i + 2] - 50);
    }
  }
  return frames;
}

// The reference replayed under other light: matched, it scores as the reference itself does, whichever way
// it is pushed; unmatched, it does not. A reset lets the next episode's first frame set a new match.
// The reference's frames made into a reference that colour-matches its rollouts.
std::shared_ptr<const Reference> colour_matched(const std::shared_ptr<const Model>& model,
                                                const std::vector<std::vector<uint8_t>>& frames) {
  ReferenceOptions options;
  options.transforms.push_back(colour_matching());
  return Reference::from_frames(model, views(frames), options);
}

TEST_F(SessionTest, ColourMatchingUndoesAChangeOfLight) {
  SessionOptions plain;
  plain.keep_scores = true;
  const auto matching = colour_matched(model_, reference_frames_);
  const auto lit = relit(reference_frames_);
  RewardSession clean(reference_, plain), unmatched(reference_, plain), matched(matching, plain);
  std::vector<Step> expected, without, with;
  for (size_t t = 0; t < lit.size(); ++t) {
    expected.push_back(clean.push(views(reference_frames_)[t]));
    without.push_back(unmatched.push(views(lit)[t]));
    with.push_back(matched.push(views(lit)[t]));
  }
  expect_same_steps(with, expected);
  size_t differing = 0;
  for (size_t t = 0; t < expected.size(); ++t) differing += without[t].scores != expected[t].scores;
  EXPECT_GT(differing, 0u) << "the change of light does not change the unmatched scores";

  RewardSession all(matching, plain);
  expect_same_steps(all.push_all(views(lit)), expected);

  RewardSession batch_matched(matching, plain), batch_plain(reference_, plain);
  ThreadPool pool(1);
  std::vector<Step> from_matched, from_plain;
  for (size_t t = 0; t < lit.size(); ++t) {
    const auto steps = RewardSession::push_batch({&batch_matched, &batch_plain},
                                                 {views(lit)[t], views(reference_frames_)[t]}, pool);
    from_matched.push_back(steps[0]);
    from_plain.push_back(steps[1]);
  }
  expect_same_steps(from_matched, expected);
  expect_same_steps(from_plain, expected);

  matched.reset();
  std::vector<Step> next_episode;
  for (const FrameView& f : views(reference_frames_)) next_episode.push_back(matched.push(f));
  expect_same_steps(next_episode, expected);
}

TEST_F(SessionTest, ColourMatchingNamesAFlatFirstFrameAndRefusesEncodedFrames) {
  SessionOptions plain;
  plain.keep_scores = true;
  const auto matching = colour_matched(model_, reference_frames_);
  const std::vector<uint8_t> grey(48 * 40 * 3, 128);
  const FrameView flat{grey.data(), 48, 40, 0, PixelFormat::kRGB};

  RewardSession session(matching, plain);
  try {
    session.push(flat);
    FAIL() << "a flat first frame was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the episode's first frame has no spread in its red channel"),
              std::string::npos) << e.what();
  }
  EXPECT_EQ(session.frames_seen(), 0);
  RewardSession clean(reference_, plain);
  std::vector<Step> steps, expected;
  for (const FrameView& f : views(reference_frames_)) {
    steps.push_back(session.push(f));
    expected.push_back(clean.push(f));
  }
  expect_same_steps(steps, expected);

  ThreadPool pool(1);
  const std::vector<float> encoded = model_->encode_frame(views(reference_frames_)[0], pool);
  try {
    session.push_encoded(encoded);
    FAIL() << "push_encoded accepted tokens in a colour-matching session";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame transforms cannot change"), std::string::npos) << e.what();
  }
  RewardSession other(matching, plain);
  try {
    RewardSession::push_batch({&other}, {flat}, pool);
    FAIL() << "push_batch accepted a flat first frame";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame of session 0: colour matching"), std::string::npos) << e.what();
  }

  auto flat_start = reference_frames_;
  flat_start[0] = grey;
  EXPECT_NO_THROW(Reference::from_frames(model_, views(flat_start)));
  try {
    colour_matched(model_, flat_start);
    FAIL() << "a reference with a flat first frame was accepted for colour matching";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("colour matching: the reference's first frame has no spread"),
              std::string::npos) << e.what();
  }
}

// On the shipped model (the random test model matches every clip to the same reference clip), the session's
// tracked matches are those of a tracking ProgressGate replaying its score rows; they lag behind the rows'
// best matches, since the rollout moves two reference clips between scored steps and the tracker one; reset
// starts the tracking over.
TEST(SessionTracking, SessionReplaysItsRowsThroughATrackingGate) {
  const auto reference = Reference::from_frames(Model::load(RARM_SHIPPED_MODEL), views(moving_square(16)));
  const std::vector<std::vector<uint8_t>> rollout = moving_square(20, 3);
  SessionOptions options;
  options.keep_scores = true;
  options.score_every = 2;
  options.gate.track_pace = 0.5;
  RewardSession session(reference, options);
  auto push_rollout = [&] {
    std::vector<Step> steps;
    for (const FrameView& f : views(rollout)) steps.push_back(session.push(f));
    return steps;
  };
  const std::vector<Step> steps = push_rollout();
  ASSERT_EQ(tracking_window(options.gate.track_pace, 2, 1), 1);
  ProgressGate tracked(reference->progress_labels(), reference->thresholds(), RewardMode::kBinary, 1);
  ProgressGate untracked(reference->progress_labels(), reference->thresholds(), RewardMode::kBinary);
  int lagging = 0;
  for (const Step& s : steps) {
    if (!s.scored) continue;
    Step expected, plain;
    tracked.score(s.scores.data(), expected);
    untracked.score(s.scores.data(), plain);
    EXPECT_EQ(s.matched_clip, expected.matched_clip) << "frame " << s.frame_index;
    EXPECT_EQ(s.progress, expected.progress) << "frame " << s.frame_index;
    lagging += s.matched_clip < plain.matched_clip;
  }
  EXPECT_GT(lagging, 0);
  session.reset();
  expect_same_steps(push_rollout(), steps);
}

// ---- Blank frames (is_blank_frame) ----

TEST(BlankFrame, EveryChannelMustVaryByLessThanOneLevel) {
  const int w = 40, h = 30;
  std::vector<uint8_t> rgb(w * h * 3, 240);
  const FrameView frame{rgb.data(), w, h, 0, PixelFormat::kRGB};
  EXPECT_TRUE(is_blank_frame(frame));
  for (size_t i = 0; i < rgb.size(); i += 6) rgb[i] = 241;  // red dithered: deviation 0.5
  EXPECT_TRUE(is_blank_frame(frame));
  for (size_t i = 1; i < rgb.size(); i += 6) rgb[i] = 242;  // green alternating 240, 242: deviation 1
  EXPECT_FALSE(is_blank_frame(frame));
  std::fill(rgb.begin(), rgb.end(), 255);
  rgb[3 * (w * h / 2)] = 0;  // one dark pixel of 1 200: deviation 7.4 levels
  EXPECT_FALSE(is_blank_frame(frame));
  // Only the pixels count, not the padding between rows.
  std::vector<uint8_t> padded(h * (w * 3 + 5), 0);
  for (int y = 0; y < h; ++y) std::fill_n(padded.begin() + y * (w * 3 + 5), w * 3, 200);
  EXPECT_TRUE(is_blank_frame({padded.data(), w, h, static_cast<size_t>(w * 3 + 5), PixelFormat::kBGR}));
  EXPECT_THROW(is_blank_frame(FrameView{}), Error);
}

TEST_F(SessionTest, ReferenceWithoutContrastIsRefused) {
  std::vector<std::vector<uint8_t>> fade;  // each frame one level, a different one: no contrast anywhere
  for (int t = 0; t < 16; ++t) fade.emplace_back(48 * 40 * 3, static_cast<uint8_t>(10 * t));
  try {
    Reference::from_frames(model_, views(fade));
    FAIL() << "a reference without contrast was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kArgument);
    EXPECT_NE(std::string(e.what()).find("the reference has no contrast: each of its 16 frames is blank"),
              std::string::npos) << e.what();
  }
  fade[7] = reference_frames_[7];  // one frame with contrast is enough
  EXPECT_NO_THROW(Reference::from_frames(model_, views(fade)));
}

// A blank frame spoils the clips that hold it, and only those.
TEST_F(SessionTest, BlankFrameSpoilsOnlyTheClipsHoldingIt) {
  SessionOptions options;
  options.keep_scores = true;
  options.mode = RewardMode::kUngated;  // every clip is confident unless blank
  RewardSession clean(reference_, options), spoiled(reference_, options);
  auto frames = rollout_frames_;
  frames[11].assign(frames[11].size(), 255);
  const std::vector<Step> expected = push_each(clean);
  const std::vector<Step> steps = spoiled.push_all(views(frames));
  for (size_t t = 0; t < steps.size(); ++t) {
    SCOPED_TRACE("frame " + std::to_string(t));
    // Clips of 3 frames at stride 2: the clip ending at t holds t − 4, t − 2 and t.
    const bool holds_it = t == 11 || t == 13 || t == 15;
    EXPECT_EQ(steps[t].scored, expected[t].scored);
    EXPECT_EQ(steps[t].blank, holds_it && steps[t].scored);
    if (!steps[t].scored) continue;
    EXPECT_EQ(steps[t].confident, !holds_it);
    if (holds_it) {
      EXPECT_EQ(steps[t].reward, 0.0f);
    } else {
      EXPECT_EQ(steps[t].scores, expected[t].scores);
    }
  }
}

// ---- The shipped model on the sample videos: rollouts that must earn nothing ----

constexpr RewardMode kEveryMode[] = {RewardMode::kBinary, RewardMode::kDelta, RewardMode::kUngated,
                                     RewardMode::kSimilarity};

class SampleRollouts : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = Model::load(RARM_SHIPPED_MODEL);
    reference_frames_ = read_frames(std::string(RARM_SAMPLES_DIR) + "/reference.mp4");
    reference_ = Reference::from_frames(model_, views_of(reference_frames_));
  }
  static void TearDownTestSuite() {
    reference_.reset();
    model_.reset();
    reference_frames_.clear();
  }
  static int width() { return reference_frames_.front().width; }
  static int height() { return reference_frames_.front().height; }

  static inline std::shared_ptr<const Model> model_;
  static inline std::vector<Image> reference_frames_;
  static inline std::shared_ptr<const Reference> reference_;
};

void expect_nothing_earned(const std::vector<Step>& steps, float final_progress, bool blank) {
  int scored = 0;
  for (const Step& step : steps) {
    SCOPED_TRACE("frame " + std::to_string(step.frame_index));
    EXPECT_EQ(step.reward, 0.0f);
    EXPECT_EQ(step.progress, 0.0f);
    if (!step.scored) continue;
    ++scored;
    EXPECT_EQ(step.blank, blank);
    if (blank) {
      EXPECT_FALSE(step.confident);
    }
  }
  EXPECT_GT(scored, 0);
  EXPECT_EQ(final_progress, 0.0f);
}

// Constant frames (a white, bright or black screen, or one dithered by a level) against the sample
// demonstration: never confident and paid nothing, in every mode and by every way of pushing. Before blank
// frames were refused, a white screen reached progress 1 with every step confident.
TEST_F(SampleRollouts, BlankRolloutsEarnNothingInAnyMode) {
  const size_t size = static_cast<size_t>(width()) * height() * 3;
  std::vector<uint8_t> dithered(size, 240);
  for (size_t i = 0; i < size; i += 6) dithered[i] = dithered[i + 1] = dithered[i + 2] = 241;
  const std::vector<std::vector<uint8_t>> screens = {std::vector<uint8_t>(size, 255), std::vector<uint8_t>(size, 240),
                                                     std::vector<uint8_t>(size, 0), dithered};
  ThreadPool pool(1);
  for (size_t k = 0; k < screens.size(); ++k) {
    SCOPED_TRACE("screen " + std::to_string(k));
    const FrameView view{screens[k].data(), width(), height(), 0, PixelFormat::kRGB};
    ASSERT_TRUE(is_blank_frame(view));
    const std::vector<FrameView> rollout(14, view);  // clips span 9 frames: 6 scored steps
    std::vector<std::unique_ptr<RewardSession>> batched;
    std::vector<RewardSession*> batch;
    for (const RewardMode mode : kEveryMode) {
      SessionOptions options;
      options.mode = mode;
      batched.push_back(std::make_unique<RewardSession>(reference_, options));
      batch.push_back(batched.back().get());
    }
    std::vector<std::vector<Step>> by_batch(batch.size());
    for (const FrameView& frame : rollout) {
      const std::vector<Step> steps = RewardSession::push_batch(batch, std::vector<FrameView>(batch.size(), frame), pool);
      for (size_t i = 0; i < steps.size(); ++i) by_batch[i].push_back(steps[i]);
    }
    for (size_t i = 0; i < batch.size(); ++i) {
      SCOPED_TRACE(reward_mode_name(kEveryMode[i]));
      SessionOptions options;
      options.mode = kEveryMode[i];
      RewardSession one_by_one(reference_, options), all_at_once(reference_, options);
      std::vector<Step> pushed;
      for (const FrameView& frame : rollout) pushed.push_back(one_by_one.push(frame));
      expect_nothing_earned(pushed, one_by_one.progress(), /*blank=*/true);
      expect_nothing_earned(all_at_once.push_all(rollout), all_at_once.progress(), /*blank=*/true);
      expect_nothing_earned(by_batch[i], batch[i]->progress(), /*blank=*/true);
    }
  }
}

// The demonstration's first frame held still is not blank: the gate (binary and delta modes) refuses to pay
// it, with match tracking and with change rebasing (which turns the held frame into the reference's first frame
// held). Ungated and similarity modes have no gate and do pay it (0.73 progress, 19
// similarity with this model).
TEST_F(SampleRollouts, FrozenFirstFrameEarnsNothingThroughTheGate) {
  const FrameView first = reference_frames_.front().view();
  ASSERT_FALSE(is_blank_frame(first));
  const std::vector<FrameView> rollout(24, first);
  ReferenceOptions rebasing;
  rebasing.transforms = {change_rebasing()};
  const auto rebased = Reference::from_frames(model_, views_of(reference_frames_), rebasing);
  GateOptions paced;
  paced.track_pace = 2.0;
  for (const RewardMode mode : {RewardMode::kBinary, RewardMode::kDelta}) {
    for (const auto& [name, gate] : {std::pair{"paper", GateOptions{}}, std::pair{"track_pace 2", paced}}) {
      for (const auto& reference : {reference_, rebased}) {
        SCOPED_TRACE(std::string(reward_mode_name(mode)) + ", " + name + (reference == rebased ? ", rebased" : ""));
        SessionOptions options;
        options.mode = mode;
        options.gate = gate;
        RewardSession session(reference, options);
        expect_nothing_earned(session.push_all(rollout), session.progress(), /*blank=*/false);
      }
    }
  }
}

TEST_F(SessionTest, BadOptionsAreRejected) {
  SessionOptions options;
  options.score_every = 0;
  EXPECT_THROW(RewardSession(reference_, options), Error);
  EXPECT_THROW(RewardSession(std::shared_ptr<const Reference>()), Error);
  ReferenceOptions ref_options;
  ref_options.window_step = 0;
  EXPECT_THROW(Reference::from_frames(model_, views(reference_frames_), ref_options), Error);
  ref_options.window_step = 1;
  ref_options.slack = -1.0;
  EXPECT_THROW(Reference::from_frames(model_, views(reference_frames_), ref_options), Error);
  options.score_every = 1;
  options.gate.track_pace = -1;
  EXPECT_THROW(RewardSession(reference_, options), Error);
}


// A hand-made ScoreSource: a frame is its mean level, a clip its last frame's, and the score of reference clip j
// minus the distance between the two levels. Reference clip j has level 10·j; the gate allows 4 levels.
class LevelSource final : public ScoreSource {
 public:
  explicit LevelSource(int clips) {
    std::vector<float> self_scores;
    for (int i = 0; i < clips; ++i) {
      for (int j = 0; j < clips; ++j) self_scores.push_back(-10.0f * static_cast<float>(std::abs(i - j)));
    }
    calibration_ = calibrate_gate(self_scores, clips, 4.0, SlackUnit::kScore);
  }
  int clip_length() const override { return 2; }
  int frame_stride() const override { return 1; }
  int window_step() const override { return 1; }
  const GateCalibration& calibration() const override { return calibration_; }
  std::vector<float> encode(const FrameView& frame) const override {
    double sum = 0;
    for (int i = 0; i < frame.width * frame.height * 3; ++i) sum += frame.data[i];
    return {static_cast<float>(sum / (frame.width * frame.height * 3))};
  }
  void score(const std::vector<const std::vector<float>*>& clip, std::vector<float>& row) const override {
    row.clear();
    for (size_t j = 0; j < calibration_.thresholds.size(); ++j) {
      row.push_back(-std::abs(clip.back()->front() - 10.0f * static_cast<float>(j)));
    }
  }

 private:
  GateCalibration calibration_;
};

// A 4×4 frame of mean level `level`: half its pixels 20 below, half 20 above, so it is not blank.
std::vector<uint8_t> level_frame(int level) {
  std::vector<uint8_t> pixels(4 * 4 * 3);
  for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<uint8_t>(level + ((i / 3) % 2 ? 20 : -20));
  return pixels;
}

std::vector<Step> push_levels(RewardSession& session, const std::vector<int>& levels) {
  std::vector<Step> steps;
  for (int level : levels) {
    const std::vector<uint8_t> frame = level_frame(level);
    steps.push_back(session.push(FrameView{frame.data(), 4, 4, 0, PixelFormat::kRGB}));
  }
  return steps;
}

TEST(ScoreSourceSession, RewardsConfidentProgressAlongTheSourcesClips) {
  const auto source = std::make_shared<const LevelSource>(11);  // levels 0, 10, …, 100; π_j = j/10
  RewardSession session(source);
  const std::vector<Step> steps = push_levels(session, {30, 30, 40, 55, 60, 50, 100, 103});
  EXPECT_FALSE(steps[0].scored);  // a clip holds 2 frames
  const std::vector<int> matched = {-1, 3, 4, 5, 6, 5, 10, 10};
  const std::vector<bool> confident = {false, true, true, false, true, true, true, true};
  const std::vector<float> progress = {0, 0.3f, 0.4f, 0.4f, 0.6f, 0.6f, 1.0f, 1.0f};
  for (size_t t = 1; t < steps.size(); ++t) {
    SCOPED_TRACE("frame " + std::to_string(t));
    EXPECT_EQ(steps[t].matched_clip, matched[t]);
    EXPECT_EQ(steps[t].confident, confident[t]);
    EXPECT_FLOAT_EQ(steps[t].progress, progress[t]);
    EXPECT_EQ(steps[t].reward, progress[t] > progress[t - 1] ? 1.0f : 0.0f);
  }
  session.reset();
  EXPECT_EQ(push_levels(session, {100, 100}).back().progress, 1.0f);

  SessionOptions delta;
  delta.mode = RewardMode::kDelta;
  delta.score_every = 2;  // frames 1, 3, 5 … are scored
  RewardSession thinned(source, delta);
  const std::vector<Step> thin = push_levels(thinned, {0, 20, 90, 90, 0, 50});
  EXPECT_TRUE(thin[1].scored && !thin[2].scored && thin[3].scored && thin[5].scored);
  EXPECT_FLOAT_EQ(thin[1].reward + thin[3].reward + thin[5].reward, 0.9f);  // 0.2, then 0.9, then none
}

}  // namespace
}  // namespace rarm
