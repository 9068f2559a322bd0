// SPDX-License-Identifier: Apache-2.0
#include "self_latency.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <random>

#include "model/model_impl.h"
#include "rarm/cpu.h"
#include "rarm/progress_gate.h"
#include "rarm/session.h"
#include "rarm/version.h"
#include "shapes.h"
#include "util/impl_access.h"

namespace rarm::bench {

namespace {

// Median of `runs` timed calls of `work` after at least two warm-up calls and 0.3 s (as the peers do:
// bench/peers/peer_common.py says why), in milliseconds.
template <typename Work>
double median_ms(int runs, Work&& work) {
  const auto warm_start = std::chrono::steady_clock::now();
  for (int w = 0; w < 2 || std::chrono::steady_clock::now() - warm_start < std::chrono::milliseconds(300); ++w) work();
  std::vector<double> ms;
  for (int r = 0; r < runs; ++r) {
    const auto start = std::chrono::steady_clock::now();
    work();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  }
  std::sort(ms.begin(), ms.end());
  return ms.size() % 2 ? ms[ms.size() / 2] : 0.5 * (ms[ms.size() / 2 - 1] + ms[ms.size() / 2]);
}

Mat random_mat(int64_t rows, int64_t cols, std::mt19937& rng) {
  std::normal_distribution<float> dist(0.0f, 1.0f);
  Mat m(rows, cols);
  for (int64_t i = 0; i < m.size(); ++i) m.data()[i] = dist(rng);
  return m;
}

double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // Linux reports KiB
}

}  // namespace

nlohmann::json measure_rarm(const std::string& path, const LatencyPlan& plan) {
  LoadOptions options;
  options.precision = plan.bf16 ? Precision::kBF16 : Precision::kF32;
  const auto model = Model::load(path, options);
  const detail::ModelImpl& m = detail::impl_of(*model);
  const ModelConfig& c = m.config;
  ThreadPool pool(plan.threads);
  std::mt19937 rng(7);

  // Eight preprocessed frames (what the peers receive as their input tensor).
  const int64_t plane = 3 * static_cast<int64_t>(c.image_size) * c.image_size;
  const Mat pixels = random_mat(8, plane, rng);
  std::vector<const float*> batch;
  for (int f = 0; f < 8; ++f) batch.push_back(pixels.row(f).data());

  nlohmann::json out = {{"runtime", plan.bf16 ? "rarm-bf16" : "rarm"}, {"version", RARM_VERSION_STRING}, {"model", path},
                        {"threads", plan.threads}, {"runs", plan.runs}, {"isa", active_isa()}};
  std::vector<Mat> batch_out(batch.size());
  out["encoder_ms"] = median_ms(plan.runs, [&] { m.encoder->encode_pooled(batch.data(), 1, batch_out.data(), pool); });
  const double batch8_ms =
      median_ms(plan.runs, [&] { m.encoder->encode_pooled(batch.data(), 8, batch_out.data(), pool); }) / 8;
  out["encoder_batch8_ms_per_frame"] = batch8_ms;
  // The GEMM-heavy stage's rate, to set against the machine's measured peak: the whole encoder, and its
  // largest GEMM alone (the MLP's up-projection of eight frames' tokens).
  out["encoder_batch8_gflops"] = encoder_flops(c) / (batch8_ms * 1e-3) * 1e-9;
  const Mat tokens = random_mat(8 * (c.prefix_tokens() + c.patch_count()), c.encoder_dim, rng);
  Mat hidden;
  const double gemm_ms = median_ms(plan.runs, [&] { linear(tokens, m.weights.encoder.layers[0].up, hidden, pool); });
  out["mlp_gemm_gflops"] = 2.0 * tokens.rows() * c.encoder_dim * c.encoder_mlp_dim / (gemm_ms * 1e-3) * 1e-9;

  // One scored step: encode the new frame, encode the clip it ends with the T−1 frames before it (kept
  // from earlier steps), score that clip against every cached reference clip, and gate the row.
  std::vector<Mat> earlier;
  for (int t = 0; t + 1 < c.clip_length; ++t) earlier.push_back(random_mat(c.pooled_tokens(), c.encoder_dim, rng));
  for (int M : plan.refs) {
    std::vector<ReferenceClip> clips;
    for (int j = 0; j < M; ++j) {
      clips.push_back(m.comparator.reference(random_mat(c.clip_tokens(), c.temporal_dim, rng), pool));
    }
    std::vector<const ReferenceClip*> refs;
    for (const ReferenceClip& r : clips) refs.push_back(&r);
    std::vector<float> labels(M), thresholds(M, 0.0f);
    for (int j = 0; j < M; ++j) labels[j] = M > 1 ? static_cast<float>(j) / (M - 1) : 0.0f;
    ProgressGate gate(labels, thresholds, RewardMode::kBinary);
    // The calls and reused buffers of RewardSession::push, so nothing is allocated inside the timing.
    Mat pooled, clip_tokens;
    QueryClip query;
    std::vector<float> row;
    std::vector<PairScratch> pair_scratch;
    std::vector<const Mat*> clip;
    for (const Mat& e : earlier) clip.push_back(&e);
    clip.push_back(&pooled);
    out["step_ms"][std::to_string(M)] = median_ms(plan.runs, [&] {
      m.encoder->encode_pooled(&batch[0], 1, &pooled, pool);
      m.clip_encoder.encode(clip, pool, clip_tokens);
      m.comparator.query(clip_tokens, pool, query);
      m.comparator.score_all(query, refs, pool, row, pair_scratch);
      Step step;
      gate.score(row.data(), step);
    });
    // The same inputs in every run (fixed seed), so the driver can compare precisions score by score.
    if (M == plan.refs.front()) out["step_scores"] = row;
  }
  out["peak_rss_mb"] = peak_rss_mb();
  return out;
}

}  // namespace rarm::bench
