// SPDX-License-Identifier: Apache-2.0
// The pixel baseline of `rarm eval` on synthetic videos: its features, its score, its scorer (clips,
// schedule, gate) and the benchmark metrics it yields.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "evaluation.h"
#include "testutil/moving_square.h"
#include "model_comparator.h"
#include "pixel_comparator.h"
#include "pixel_features.h"
#include "rarm/error.h"
#include "rarm/model.h"
#include "rarm/session.h"
#include "rarm/experimental/colour_match.h"
#include "rarm/experimental/view_align.h"
#include "rarm/experimental/focus.h"

namespace rarm::eval {
namespace {

using testing::kFrames;
using testing::kSide;
using testing::moving_square;
using testing::reversed_video;
using testing::square_at;

// The square parked where it is half way: nothing moves.
std::vector<Image> static_video() { return std::vector<Image>(kFrames, moving_square()[kFrames / 2]); }

// Clips of 3 frames at stride 2 (a clip spans frames t−4…t), a slack of 0.1 score units.
constexpr int kSpan = 4;
ModelConfig clip_shape() {
  ModelConfig like;
  like.clip_length = 3;
  like.frame_stride = 2;
  like.gate_slack = 0.1;
  like.gate_slack_unit = SlackUnit::kScore;
  return like;
}

std::unique_ptr<RolloutScorer> pixel_scorer(const std::vector<Image>& reference,
                                            ScoringOptions options = {}) {
  return pixel_comparator(clip_shape()).calibrate({&reference}, options);
}

double norm(const PixelFeature& v) {
  return std::sqrt(std::inner_product(v.begin(), v.end(), v.begin(), 0.0));
}

PixelClip clip_of(const std::vector<Image>& video, std::vector<int> frames) {
  std::vector<PixelFeature> features;
  for (int f : frames) features.push_back(pixel_feature(video[f]));
  std::vector<const PixelFeature*> pointers;
  for (const PixelFeature& f : features) pointers.push_back(&f);
  return pixel_clip(pointers);
}

TEST(PixelFeature, IsZeroMeanAndUnitNormOrZeroForAUniformFrame) {
  const PixelFeature f = pixel_feature(moving_square()[3]);
  ASSERT_EQ(f.size(), static_cast<size_t>(kPixelFeatureSide * kPixelFeatureSide * 3));
  EXPECT_NEAR(std::accumulate(f.begin(), f.end(), 0.0), 0.0, 1e-4);
  EXPECT_NEAR(norm(f), 1.0, 1e-5);
  const Image grey{kSide, kSide, std::vector<uint8_t>(kSide * kSide * 3, 77)};
  const PixelFeature uniform = pixel_feature(grey);
  EXPECT_EQ(norm(uniform), 0.0);
  EXPECT_THROW(pixel_feature(Image{kSide, kSide, std::vector<uint8_t>(10)}), Error);
  EXPECT_THROW(pixel_feature(Image{}), Error);
}

TEST(PixelClip, StillPairsGiveZeroDifferencesAndMotionUnitOnes) {
  const std::vector<Image> video = moving_square();
  std::vector<Image> nearly_still = {video[0], video[0], video[6]};
  nearly_still[1].rgb[(14 * kSide + 20) * 3] += 1;  // one level in one channel of one pixel: noise
  const PixelClip clip = clip_of(nearly_still, {0, 1, 2});
  ASSERT_EQ(clip.frames.size(), 3u);
  ASSERT_EQ(clip.differences.size(), 2u);
  EXPECT_EQ(norm(clip.differences[0]), 0.0);
  EXPECT_NEAR(norm(clip.differences[1]), 1.0, 1e-5);
}

TEST(PixelScore, SelfScoreIsTwoAndReversalFlipsTheDifferenceTerm) {
  const std::vector<Image> video = moving_square();
  const PixelClip forward = clip_of(video, {10, 12, 14});
  const PixelScore self = pixel_score(forward, forward);
  EXPECT_NEAR(self.frame_term, 1.0, 1e-5);
  EXPECT_NEAR(self.difference_term, 1.0, 1e-5);
  EXPECT_NEAR(self.total(), 2.0, 1e-5);
  const PixelScore backward = pixel_score(clip_of(video, {14, 12, 10}), forward);
  EXPECT_LT(backward.difference_term, 0.0);
  EXPECT_GT(backward.frame_term, 0.0);  // the same frames, in another order
  EXPECT_THROW(pixel_score(clip_of(video, {10, 12}), forward), Error);
}

TEST(PixelComparator, TheReferenceMatchesItselfClipByClip) {
  const std::vector<Image> video = moving_square();
  const auto scorer = pixel_scorer(video);
  const int M = kFrames - kSpan;
  ASSERT_EQ(scorer->calibration().progress_labels.size(), static_cast<size_t>(M));
  const std::vector<Step> steps = scorer->score(video);
  ASSERT_EQ(steps.size(), static_cast<size_t>(kFrames));
  for (int t = 0; t < kFrames; ++t) {
    SCOPED_TRACE("frame " + std::to_string(t));
    EXPECT_EQ(steps[t].frame_index, t);
    EXPECT_EQ(steps[t].scored, t >= kSpan);
    if (!steps[t].scored) continue;
    EXPECT_EQ(steps[t].scores.size(), static_cast<size_t>(M));
    EXPECT_EQ(steps[t].matched_clip, t - kSpan);  // the clip ending at this very frame
    EXPECT_NEAR(steps[t].match_score, 2.0, 1e-5);
    EXPECT_TRUE(steps[t].confident);
  }
  EXPECT_EQ(steps.back().progress, 1.0f);
}

TEST(PixelComparator, WindowStepAndScoreEveryThinClipsAndSteps) {
  const std::vector<Image> video = moving_square();
  ScoringOptions options;
  options.reference.window_step = 2;
  options.score_every = 2;
  const auto scorer = pixel_scorer(video, options);
  const size_t clips = (kFrames - kSpan - 1) / 2 + 1;
  ASSERT_EQ(scorer->calibration().progress_labels.size(), clips);
  for (const Step& step : scorer->score(video)) {
    EXPECT_EQ(step.scored, step.frame_index >= kSpan && (step.frame_index - kSpan) % 2 == 0);
    if (step.scored) {
      EXPECT_EQ(step.matched_clip, (step.frame_index - kSpan) / 2);
    }
  }
}

TEST(PixelComparator, AReversedRolloutScoresBelowTheForwardOneAndIsNotConfident) {
  const std::vector<Image> video = moving_square(), backwards = reversed_video(video);
  const auto scorer = pixel_scorer(video);
  const std::vector<Step> forward = scorer->score(video), reversed = scorer->score(backwards);
  for (int t = kSpan; t < kFrames; ++t) {
    SCOPED_TRACE("frame " + std::to_string(t));
    const int j = reversed[t].matched_clip;
    const PixelScore terms =
        pixel_score(clip_of(backwards, {t - 4, t - 2, t}), clip_of(video, {j, j + 2, j + 4}));
    EXPECT_LT(terms.difference_term, 0.0);
    EXPECT_NEAR(terms.total(), reversed[t].match_score, 1e-5);
    EXPECT_LT(reversed[t].match_score, forward[t].match_score);
    EXPECT_FALSE(reversed[t].confident);
  }
}

TEST(PixelComparator, ScoresOnTheScheduleOfARewardSession) {
  const auto model = Model::load(std::string(RARM_TEST_DATA_DIR) + "/tiny_model.safetensors");
  const std::vector<Image> video = moving_square();
  ScoringOptions options;
  options.reference.window_step = 3;
  options.score_every = 3;
  const auto learned = model_comparator("tiny", model).calibrate({&video}, options);
  const auto pixels = pixel_comparator(model->config()).calibrate({&video}, options);
  EXPECT_EQ(pixels->calibration().progress_labels, learned->calibration().progress_labels);
  const std::vector<Step> a = learned->score(video), b = pixels->score(video);
  ASSERT_EQ(a.size(), b.size());
  int scored = 0;
  for (size_t t = 0; t < a.size(); ++t) {
    EXPECT_EQ(a[t].frame_index, b[t].frame_index);
    EXPECT_EQ(a[t].scored, b[t].scored) << "frame " << t;
    EXPECT_EQ(a[t].scores.size(), b[t].scores.size()) << "frame " << t;
    scored += b[t].scored;
  }
  EXPECT_GT(scored, 5);
}

TEST(PixelComparator, BadInputIsRejected) {
  const std::vector<Image> video = moving_square();
  try {
    pixel_scorer({video.begin(), video.begin() + kSpan});
    ADD_FAILURE() << "a reference shorter than one clip was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("needs at least 5"), std::string::npos) << e.what();
  }
  ScoringOptions options;
  options.reference.window_step = 0;
  EXPECT_THROW(pixel_scorer(video, options), Error);
  options = {};
  options.score_every = 0;
  EXPECT_THROW(pixel_scorer(video, options), Error);
  options = {};
  options.reference.slack = -1.0;
  EXPECT_THROW(pixel_scorer(video, options), Error);
  std::vector<Image> broken = video;
  broken[7].rgb.resize(5);
  try {
    pixel_scorer(video)->score(broken);
    ADD_FAILURE() << "a broken rollout frame was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rollout frame 7"), std::string::npos) << e.what();
  }
}

// A RewardSession driven by the pixel comparator through its ScoreSource.
TEST(PixelScoreSource, DrivesASessionWithTheRowsItsClipsScore) {
  const std::vector<Image> video = moving_square(), rollout = video;  // the demonstration replayed
  const auto source = pixel_score_source(video, clip_shape());
  const int M = kFrames - kSpan;
  ASSERT_EQ(source->calibration().thresholds.size(), static_cast<size_t>(M));
  SessionOptions options;
  options.keep_scores = true;
  RewardSession session(source, options);
  int increases = 0;
  float total = 0, previous = 0;
  for (int t = 0; t < kFrames; ++t) {
    SCOPED_TRACE("frame " + std::to_string(t));
    const Step step = session.push(rollout[t].view());
    ASSERT_EQ(step.scored, t >= kSpan);
    total += step.reward;
    increases += step.progress > previous;
    previous = step.progress;
    if (!step.scored) continue;
    const PixelClip query = clip_of(rollout, {t - 4, t - 2, t});
    ASSERT_EQ(step.scores.size(), static_cast<size_t>(M));
    for (int j = 0; j < M; j += 5) {
      EXPECT_NEAR(step.scores[j], pixel_score(query, clip_of(video, {j, j + 2, j + 4})).total(), 1e-5);
    }
    EXPECT_EQ(step.matched_clip, std::max_element(step.scores.begin(), step.scores.end()) - step.scores.begin());
    EXPECT_EQ(step.confident, step.match_score >= source->calibration().thresholds[step.matched_clip]);
  }
  EXPECT_EQ(total, static_cast<float>(increases));
  EXPECT_EQ(session.progress(), 1.0f);
  EXPECT_GT(increases, M / 2);
  session.reset();
  EXPECT_EQ(session.progress(), 0.0f);
  EXPECT_EQ(session.push(rollout[0].view()).frame_index, 0);
}

TEST(PixelScoreSource, BlankFramesEarnNothingAndModelOnlyCallsAreRefused) {
  const std::vector<Image> video = moving_square();
  const auto source = pixel_score_source(video, clip_shape());
  Image white = video[0];
  std::fill(white.rgb.begin(), white.rgb.end(), uint8_t{255});
  for (RewardMode mode : {RewardMode::kBinary, RewardMode::kUngated, RewardMode::kSimilarity}) {
    SessionOptions options;
    options.mode = mode;
    RewardSession session(source, options);
    for (int t = 0; t < kFrames; ++t) {
      const Step step = session.push(white.view());
      EXPECT_EQ(step.reward, 0.0f);
      EXPECT_FALSE(step.confident);
      EXPECT_EQ(step.blank, step.scored);
    }
    EXPECT_EQ(session.progress(), 0.0f);
  }
  RewardSession session(source);
  EXPECT_THROW(session.push_encoded(std::vector<float>(16)), Error);
  ThreadPool pool(1);
  EXPECT_THROW(RewardSession::push_batch({&session}, {video[0].view()}, pool), Error);
  EXPECT_EQ(session.frames_seen(), 0);
  EXPECT_THROW(RewardSession(std::shared_ptr<const ScoreSource>()), Error);
  EXPECT_THROW(pixel_score_source({video.begin(), video.begin() + kSpan}, clip_shape()), Error);
}

// `video` as a folder of PNG files, which read_frames reads back in order.
std::string write_folder(const std::string& name, const std::vector<Image>& video) {
  const std::filesystem::path dir = std::filesystem::path(RARM_TEST_TMP_DIR) / "pixel_comparator" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  for (size_t t = 0; t < video.size(); ++t) {
    char file[32];
    std::snprintf(file, sizeof file, "frame_%03zu.png", t);
    // Grey levels only: RGB and OpenCV's BGR are the same bytes.
    const cv::Mat image(video[t].height, video[t].width, CV_8UC3,
                        const_cast<uint8_t*>(video[t].rgb.data()));
    EXPECT_TRUE(cv::imwrite((dir / file).string(), image));
  }
  return dir.string();
}

TEST(PixelComparatorEvaluation, VocFollowsTheMatchesAndTheGateStopsAStillRollout) {
  const std::string forward = write_folder("forward", moving_square());
  const std::string still = write_folder("still", static_video());
  EvalOptions options;
  options.modes = {RewardMode::kBinary, RewardMode::kUngated};
  options.audit = false;
  const std::vector<TaskResult> results =
      evaluate({pixel_comparator(clip_shape())}, {{"slide", forward, {forward}, {still}}}, options);
  ASSERT_EQ(results.size(), 1u);
  EXPECT_EQ(results[0].comparator, "pixels");
  EXPECT_EQ(results[0].reference_clips, kFrames - kSpan);
  const Metrics& binary = results[0].modes[0].clean;
  EXPECT_DOUBLE_EQ(binary.voc, 1.0);
  EXPECT_DOUBLE_EQ(binary.progress_voc, 1.0);
  EXPECT_LE(binary.reversed_voc, 0.0);
  EXPECT_DOUBLE_EQ(binary.success_final_progress, 1.0);
  EXPECT_EQ(binary.failure_final_progress, 0.0);  // the still rollout never passes the gate
  EXPECT_DOUBLE_EQ(binary.auc, 1.0);
  const Metrics& ungated = results[0].modes[1].clean;
  EXPECT_LT(ungated.reversed_voc, -0.5);          // backwards, the matches run backwards
  EXPECT_GT(ungated.failure_final_progress, 0.3);  // without the gate the still square counts as progress
}

// With colour matching, a video whose first frame is flat cannot be matched: the error names it.
TEST(PixelComparatorEvaluation, AColourMatchedEvalNamesTheVideoItCannotMatch) {
  const std::string forward = write_folder("forward_for_matching", moving_square());
  std::vector<Image> dark_start = moving_square();
  dark_start.front() = Image{kSide, kSide, std::vector<uint8_t>(kSide * kSide * 3, 0)};
  const std::string dark = write_folder("dark_start", dark_start);
  EvalOptions options;
  options.audit = false;
  options.transforms = {colour_matching()};
  try {
    evaluate({pixel_comparator(clip_shape())}, {{"slide", forward, {forward}, {dark}}}, options);
    FAIL() << "a rollout with a flat first frame was colour-matched";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(dark + ": colour matching: the episode's first frame has no spread"),
              std::string::npos) << e.what();
  }
  // As the reference it is refused at calibration, which names the reference's video.
  try {
    evaluate({pixel_comparator(clip_shape())}, {{"slide", dark, {forward}, {forward}}}, options);
    FAIL() << "a reference with a flat first frame was colour-matched to";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(dark + ": colour matching: the reference's first frame has no spread"),
              std::string::npos) << e.what();
  }
  options.transforms.clear();
  EXPECT_NO_THROW(evaluate({pixel_comparator(clip_shape())}, {{"slide", forward, {forward}, {dark}}}, options));
}

// The square slides over a flat background, so what the demonstration keeps still has nothing to align on: the
// eval refuses it at calibration and names the reference's video.
TEST(PixelComparatorEvaluation, AnAlignedEvalNamesTheReferenceItCannotAlignTo) {
  const std::string forward = write_folder("forward_for_aligning", moving_square());
  EvalOptions options;
  options.audit = false;
  options.transforms = {view_alignment()};
  try {
    evaluate({pixel_comparator(clip_shape())}, {{"slide", forward, {forward}, {forward}}}, options);
    FAIL() << "a reference without contrast in its still view was aligned to";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(forward + ": view alignment: the reference's first frame has no contrast"),
              std::string::npos) << e.what();
  }
  options.transforms.clear();
  EXPECT_NO_THROW(evaluate({pixel_comparator(clip_shape())}, {{"slide", forward, {forward}, {forward}}}, options));
}

// The square sliding from `from` to `to` (left edge, pixels) over kFrames frames.
std::vector<Image> slide(double from, double to) {
  std::vector<Image> frames;
  for (int t = 0; t < kFrames; ++t) frames.push_back(square_at(from + t * (to - from) / (kFrames - 1.0)));
  return frames;
}

// Against several references, each comparator gives for each what it gives against that reference alone.
TEST(PixelComparator, ScoresAgainstSeveralReferencesAsAgainstEachAlone) {
  const auto model = Model::load(std::string(RARM_TEST_DATA_DIR) + "/tiny_model.safetensors");
  const std::vector<Image> left = slide(0, 12), right = slide(12, 24), rollout = moving_square();
  ScoringOptions options;
  options.score_every = 2;
  for (const NamedComparator& comparator : {model_comparator("tiny", model), pixel_comparator(model->config())}) {
    SCOPED_TRACE(comparator.name);
    const auto both = comparator.calibrate({&left, &right}, options);
    ASSERT_EQ(both->reference_count(), 2u);
    const std::vector<std::vector<Step>> each = both->score_each(rollout);
    ASSERT_EQ(each.size(), 2u);
    const std::vector<Image>* alone[] = {&left, &right};
    for (size_t r = 0; r < 2; ++r) {
      const auto single = comparator.calibrate({alone[r]}, options);
      EXPECT_EQ(both->calibration(r).thresholds, single->calibration().thresholds) << "reference " << r;
      const std::vector<Step> expected = single->score(rollout);
      ASSERT_EQ(each[r].size(), expected.size());
      for (size_t t = 0; t < expected.size(); ++t) {
        EXPECT_EQ(each[r][t].scores, expected[t].scores) << "reference " << r << ", frame " << t;
      }
    }
    EXPECT_NE(each[0][10].scores, each[1][10].scores);  // the two references are told apart
  }
}

TEST(PixelComparatorEvaluation, RotatedReferencesGiveTheMeanOverEachReference) {
  const std::string left = write_folder("left_half", slide(0, 12));
  const std::string right = write_folder("right_half", slide(12, 24));
  const std::string whole = write_folder("whole", moving_square());
  const std::string still = write_folder("still_for_rotation", static_video());
  EvalOptions options;
  options.modes = {RewardMode::kBinary, RewardMode::kUngated};
  options.audit = false;
  const std::vector<NamedComparator> pixels = {pixel_comparator(clip_shape())};
  std::vector<TaskResult> alone;
  for (const auto& [reference, successes] : std::vector<std::pair<std::string, std::vector<std::string>>>{
           {left, {right, whole}}, {right, {left, whole}}, {whole, {left, right}}}) {
    alone.push_back(evaluate(pixels, {{"slide", reference, successes, {still}}}, options).front());
  }
  options.rotate_references = true;
  const std::vector<TaskResult> rotated = evaluate(pixels, {{"slide", left, {right, whole}, {still}}}, options);
  ASSERT_EQ(rotated.size(), 1u);
  EXPECT_EQ(rotated[0].references, 3);
  EXPECT_EQ(rotated[0].reference_videos, (std::vector<std::string>{left, right, whole}));
  EXPECT_EQ(rotated[0].task, "slide");
  for (size_t k = 0; k < options.modes.size(); ++k) {
    SCOPED_TRACE(reward_mode_name(options.modes[k]));
    const Metrics& m = rotated[0].modes[k].clean;
    auto mean = [&](auto field) { return (field(alone[0]) + field(alone[1]) + field(alone[2])) / 3; };
    EXPECT_NEAR(m.voc, mean([&](const TaskResult& r) { return r.modes[k].clean.voc; }), 1e-12);
    EXPECT_NEAR(m.reversed_voc, mean([&](const TaskResult& r) { return r.modes[k].clean.reversed_voc; }), 1e-12);
    EXPECT_NEAR(m.success_reward, mean([&](const TaskResult& r) { return r.modes[k].clean.success_reward; }),
                1e-12);
    EXPECT_NEAR(m.failure_final_progress,
                mean([&](const TaskResult& r) { return r.modes[k].clean.failure_final_progress; }), 1e-12);
    EXPECT_NEAR(m.auc, mean([&](const TaskResult& r) { return r.modes[k].clean.auc; }), 1e-12);
    ASSERT_EQ(rotated[0].modes[k].per_reference.size(), 3u);
    for (size_t r = 0; r < 3; ++r) {
      EXPECT_EQ(rotated[0].modes[k].per_reference[r].voc, alone[r].modes[k].clean.voc) << "reference " << r;
      EXPECT_EQ(rotated[0].modes[k].per_reference[r].success_reward, alone[r].modes[k].clean.success_reward);
    }
    // The plots show the given reference's rollouts.
    ASSERT_EQ(rotated[0].modes[k].curves.size(), 3u);
    EXPECT_EQ(rotated[0].modes[k].curves[0].cumulative_reward, alone[0].modes[k].curves[0].cumulative_reward);
  }
  EXPECT_NE(alone[0].modes[1].clean.success_reward, alone[2].modes[1].clean.success_reward);
}

TEST(PixelComparatorEvaluation, ABadGateOptionIsRejectedBeforeAnyRolloutIsScored) {
  const std::string forward = write_folder("forward_pace", moving_square());
  EvalOptions options;
  options.audit = false;
  options.gates.push_back({"bad", {}});
  options.gates.back().options.track_pace = -1;
  int64_t scored = 0;
  options.progress = [&](int64_t done, int64_t) { scored = done; };
  EXPECT_THROW(evaluate({pixel_comparator(clip_shape())}, {{"slide", forward, {forward}, {forward}}}, options),
               Error);
  EXPECT_EQ(scored, 0);
}

TEST(PixelComparatorEvaluation, RotationRejectsWhatItCannotMeasure) {
  const std::string forward = write_folder("forward_rotation", moving_square());
  EvalOptions options;
  options.rotate_references = true;
  EXPECT_THROW(evaluate({pixel_comparator(clip_shape())}, {{"slide", forward, {forward}, {}}}, options), Error);
  options.audit = false;
  options.perturbations = {Perturbation::kGlare};
  EXPECT_THROW(evaluate({pixel_comparator(clip_shape())}, {{"slide", forward, {forward}, {}}}, options), Error);
  options.perturbations.clear();
  try {
    evaluate({pixel_comparator(clip_shape())}, {{"slide", forward, {}, {forward}}}, options);
    ADD_FAILURE() << "a task without successes was rotated";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("task slide has no success"), std::string::npos) << e.what();
  }
  const std::vector<Image> whole = moving_square();
  const std::string brief = write_folder("brief", {whole.begin(), whole.begin() + kSpan});
  try {
    evaluate({pixel_comparator(clip_shape())}, {{"slide", forward, {forward, brief}, {forward}}}, options);
    ADD_FAILURE() << "a success too short to be a reference was rotated to";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(brief + ": the reference has 4 frames"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rarm::eval
