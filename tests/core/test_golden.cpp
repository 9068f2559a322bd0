// SPDX-License-Identifier: Apache-2.0
// Stage-by-stage parity of the C++ runtime with the PyTorch reference (tools/gen_golden.py).
// Each stage is fed the golden output of the stage before it, so a failure names the stage that differs.
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>

#include <unistd.h>

#include <gtest/gtest.h>

#include "model/model_impl.h"
#include "model/vit_encoder.h"
#include "model/pooling.h"
#include "model/preprocess.h"
#include "rarm/model.h"
#include "testutil/golden.h"
#include "model/synthetic_checkpoint.h"
#include "util/impl_access.h"

namespace rarm {
namespace {

using testing::Golden;
using testing::matches_golden;

struct Case {
  const char* golden;
  friend std::ostream& operator<<(std::ostream& out, const Case& c) { return out << c.golden; }
};

// The model a golden file belongs to: a committed checkpoint, or synthetic weights regenerated here
// (once per process: the ViT-S/16 checkpoint is 86 MB).
std::shared_ptr<const Model> model_for(const std::string& golden_name, const Golden& golden) {
  static std::map<std::string, std::shared_ptr<const Model>> cache;
  auto& model = cache[golden_name];
  if (model) return model;
  const auto& scenario = golden.scenario();
  if (!scenario["model_file"].is_null()) {
    model = Model::load(std::string(RARM_TEST_DATA_DIR) + "/" + scenario["model_file"].get<std::string>());
    return model;
  }
  const uint64_t seed = scenario["synthetic_seed"].get<uint64_t>();
  // One file per process: ctest -j runs several test processes at once.
  const std::string path = std::string(RARM_TEST_TMP_DIR) + "/synthetic_" + std::to_string(seed) + "_" +
                           std::to_string(::getpid()) + ".safetensors";
  write_synthetic_checkpoint(path, golden.config(), seed);
  model = Model::load(path);
  std::filesystem::remove(path);
  return model;
}

class GoldenTest : public ::testing::TestWithParam<Case> {
 protected:
  void SetUp() override {
    golden_ = std::make_unique<Golden>(GetParam().golden);
    model_ = model_for(GetParam().golden, *golden_);
  }
  const detail::ModelImpl& impl() const { return detail::impl_of(*model_); }
  const ModelConfig& config() const { return model_->config(); }

  // Frame i of the golden video as a view.
  FrameView frame(int i) const {
    const io::TensorInfo& t = golden_->file().get("frames");
    const int h = static_cast<int>(t.shape[1]), w = static_cast<int>(t.shape[2]);
    return FrameView{t.data + static_cast<size_t>(i) * h * w * 3, w, h, 0, PixelFormat::kRGB};
  }
  int frame_count() const { return static_cast<int>(golden_->count("frames")); }
  int stride() const { return golden_->scenario()["frame_stride"].get<int>(); }
  int clip_count() const { return frame_count() - (config().clip_length - 1) * stride(); }

  std::unique_ptr<Golden> golden_;
  std::shared_ptr<const Model> model_;
  ThreadPool pool_{2};
};

TEST_P(GoldenTest, Preprocess) {
  const Mat expected = golden_->tensor("pixels");  // [n·3·S, S]
  const int S = config().image_size;
  for (int i = 0; i < golden_->count("pixels"); ++i) {
    Mat pixels(3 * S, S);
    preprocess_frame(frame(i), config(), pixels.data());
    EXPECT_TRUE(matches_golden(pixels, expected.middleRows(i * 3 * S, 3 * S), "pixels of frame " +
                                                                                  std::to_string(i)));
  }
}

TEST_P(GoldenTest, PreprocessBgrEqualsRgb) {
  const FrameView rgb = frame(0);
  std::vector<uint8_t> bgr(rgb.data, rgb.data + static_cast<size_t>(rgb.width) * rgb.height * 3);
  for (size_t p = 0; p < bgr.size(); p += 3) std::swap(bgr[p], bgr[p + 2]);
  const FrameView view{bgr.data(), rgb.width, rgb.height, 0, PixelFormat::kBGR};
  EXPECT_EQ(model_->preprocess(rgb), model_->preprocess(view));
}

TEST_P(GoldenTest, EncoderStages) {
  const int S = config().image_size, tokens = config().prefix_tokens() + config().patch_count();
  const Mat pixels = golden_->tensor("pixels");
  const Mat embed = golden_->tensor("encoder.embed"), layer0 = golden_->tensor("encoder.layer0");
  const Mat out = golden_->tensor("encoder.out");
  const auto& encoder = dynamic_cast<const VitEncoder&>(*impl().encoder);
  for (int i = 0; i < golden_->count("encoder.embed"); ++i) {
    const float* px = pixels.data() + static_cast<size_t>(i) * 3 * S * S;
    const std::string frame_name = " of frame " + std::to_string(i);
    EXPECT_TRUE(matches_golden(encoder.embed(px, pool_), embed.middleRows(i * tokens, tokens),
                               "encoder.embed" + frame_name));
    Mat x = embed.middleRows(i * tokens, tokens);
    encoder.run_block(0, x, pool_);
    EXPECT_TRUE(matches_golden(x, layer0.middleRows(i * tokens, tokens), "encoder.layer0" + frame_name));
    const int hw = config().patch_count();
    EXPECT_TRUE(matches_golden(encoder.encode(px, pool_), out.middleRows(i * hw, hw),
                               "encoder.out" + frame_name));
  }
}

TEST_P(GoldenTest, Pooling) {
  const int hw = config().patch_count(), g2 = config().pooled_tokens();
  const Mat out = golden_->tensor("encoder.out"), pooled = golden_->tensor("pooled");
  for (int i = 0; i < golden_->count("encoder.out"); ++i) {
    EXPECT_TRUE(matches_golden(adaptive_avg_pool(out.middleRows(i * hw, hw), config().grid(),
                                                 config().pool_grid),
                               pooled.middleRows(i * g2, g2), "pooled frame " + std::to_string(i)));
  }
}

TEST_P(GoldenTest, EncodeFrameEndToEnd) {
  const int g2 = config().pooled_tokens();
  const Mat pooled = golden_->tensor("pooled");
  for (int i = 0; i < frame_count(); ++i) {
    EXPECT_TRUE(matches_golden(impl().encode_frames({frame(i)}, pool_).front(), pooled.middleRows(i * g2, g2),
                               "frame " + std::to_string(i) + " → pooled"));
  }
}

TEST_P(GoldenTest, ClipEncoder) {
  const int g2 = config().pooled_tokens(), n = config().clip_tokens();
  const Mat pooled = golden_->tensor("pooled"), clips = golden_->tensor("clips");
  std::vector<Mat> frames;
  for (int i = 0; i < frame_count(); ++i) frames.push_back(pooled.middleRows(i * g2, g2));
  for (int j = 0; j < clip_count(); ++j) {
    std::vector<const Mat*> clip;
    for (int t = 0; t < config().clip_length; ++t) clip.push_back(&frames[j + t * stride()]);
    EXPECT_TRUE(matches_golden(impl().clip_encoder.encode(clip, pool_), clips.middleRows(j * n, n),
                               "clip " + std::to_string(j)));
  }
}

TEST_P(GoldenTest, Comparator) {
  const int n = config().clip_tokens();
  const Mat clips = golden_->tensor("clips"), scores = golden_->tensor("scores");
  const Mat gq = golden_->tensor("comparator.q"), gk = golden_->tensor("comparator.k");
  const Mat gv = golden_->tensor("comparator.v");
  const Comparator& comparator = impl().comparator;
  std::vector<QueryClip> queries;
  std::vector<ReferenceClip> refs;
  for (int j = 0; j < clip_count(); ++j) {
    const std::string name = " of clip " + std::to_string(j);
    queries.push_back(comparator.query(clips.middleRows(j * n, n), pool_));
    refs.push_back(comparator.reference(clips.middleRows(j * n, n), pool_));
    EXPECT_TRUE(matches_golden(queries.back().q, gq.middleRows(j * n, n), "comparator.q" + name));
    EXPECT_TRUE(matches_golden(refs.back().k, gk.middleRows(j * n, n), "comparator.k" + name));
    EXPECT_TRUE(matches_golden(refs.back().v, gv.middleRows(j * n, n), "comparator.v" + name));
  }
  const int pi = golden_->scenario()["pair"][0], pj = golden_->scenario()["pair"][1];
  PairTrace trace;
  const float g = comparator.score(queries[pi], refs[pj], &trace);
  EXPECT_TRUE(matches_golden(trace.z, golden_->tensor("comparator.z"), "comparator.z"));
  EXPECT_TRUE(matches_golden(trace.u_mean, golden_->tensor("comparator.u_mean"), "comparator.u_mean"));
  EXPECT_TRUE(matches_golden(Mat::Constant(1, 1, g), scores.block(pi, pj, 1, 1), "score of the pair"));

  // The batched form: one query against every reference at once.
  std::vector<const ReferenceClip*> ref_ptrs;
  for (const ReferenceClip& r : refs) ref_ptrs.push_back(&r);
  Mat all(clip_count(), clip_count());
  for (int i = 0; i < clip_count(); ++i) {
    const std::vector<float> row = comparator.score_all(queries[i], ref_ptrs, pool_);
    all.row(i) = Eigen::Map<const RowVec>(row.data(), clip_count());
  }
  EXPECT_TRUE(matches_golden(all, scores, "score matrix (batched)"));
}

// The whole pipeline, frames → score matrix, gives bit-identical results on 1 and 2 threads.
TEST_P(GoldenTest, SameResultsForOneAndTwoThreads) {
  auto run = [&](int threads) {
    ThreadPool pool(threads);
    std::vector<Mat> pooled;
    for (int i = 0; i < frame_count(); ++i) pooled.push_back(impl().encode_frames({frame(i)}, pool).front());
    std::vector<QueryClip> queries;
    std::vector<ReferenceClip> refs;
    for (int j = 0; j < clip_count(); ++j) {
      std::vector<const Mat*> clip;
      for (int t = 0; t < config().clip_length; ++t) clip.push_back(&pooled[j + t * stride()]);
      const Mat x = impl().clip_encoder.encode(clip, pool);
      queries.push_back(impl().comparator.query(x, pool));
      refs.push_back(impl().comparator.reference(x, pool));
    }
    std::vector<const ReferenceClip*> ref_ptrs;
    for (const ReferenceClip& r : refs) ref_ptrs.push_back(&r);
    std::vector<float> scores;
    for (const QueryClip& q : queries) {
      const std::vector<float> row = impl().comparator.score_all(q, ref_ptrs, pool);
      scores.insert(scores.end(), row.begin(), row.end());
    }
    return std::make_pair(pooled, scores);
  };
  const auto [pooled1, scores1] = run(1);
  const auto [pooled2, scores2] = run(2);
  ASSERT_EQ(scores1.size(), scores2.size());
  EXPECT_EQ(0, std::memcmp(scores1.data(), scores2.data(), scores1.size() * sizeof(float)));
  for (size_t i = 0; i < pooled1.size(); ++i) {
    EXPECT_EQ(0, std::memcmp(pooled1[i].data(), pooled2[i].data(), pooled1[i].size() * sizeof(float)))
        << "pooled frame " << i;
  }
  EXPECT_TRUE(matches_golden(Eigen::Map<const Mat>(scores1.data(), clip_count(), clip_count()),
                             golden_->tensor("scores"), "end-to-end scores"));
}

// tiny: the committed random test model; vits16: the DINOv3 ViT-S/16 shape at 224×224 (synthetic weights);
// rarm_tiny: the shipped trained model (models/rarm-tiny.safetensors).
INSTANTIATE_TEST_SUITE_P(Models, GoldenTest,
                         ::testing::Values(Case{"tiny.safetensors"}, Case{"vits16.safetensors"},
                                           Case{"rarm_tiny.safetensors"}),
                         [](const auto& param_info) {
                           std::string name = param_info.param.golden;
                           return name.substr(0, name.find('.'));
                         });

}  // namespace
}  // namespace rarm
