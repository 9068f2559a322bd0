// SPDX-License-Identifier: Apache-2.0
#include "rarm/reference.h"

#include <algorithm>
#include <cmath>

#include "model/preprocess.h"
#include "rarm/progress_gate.h"
#include "rarm/video.h"
#include "session/reference_impl.h"
#include "util/check.h"
#include "util/impl_access.h"

namespace rarm {

std::shared_ptr<const Reference> Reference::from_frames(std::shared_ptr<const Model> model,
                                                        const std::vector<FrameView>& frames,
                                                        const ReferenceOptions& options) {
  RARM_CHECK(model != nullptr, ErrorCode::kArgument, "Reference needs a model (got a null pointer)");
  const ModelConfig& c = model->config();
  const int stride = options.frame_stride > 0 ? options.frame_stride : c.frame_stride;
  RARM_CHECK(options.frame_stride >= 0, ErrorCode::kArgument, "frame_stride must be >= 0 (0 = the "
             "model's default), got ", options.frame_stride);
  RARM_CHECK(options.window_step >= 1, ErrorCode::kArgument, "window_step must be >= 1, got ",
             options.window_step);
  const int64_t span = static_cast<int64_t>(c.clip_length - 1) * stride;
  RARM_CHECK(static_cast<int64_t>(frames.size()) > span, ErrorCode::kArgument, "the reference has ",
             frames.size(), " frames; a clip of ", c.clip_length, " frames at stride ", stride,
             " needs at least ", span + 1);
  for (size_t f = 0; f < frames.size(); ++f) validate_numbered_frame(frames[f], f, "reference frame");
  // Rollouts are matched to what the demonstration shows; one that shows nothing would calibrate a gate on noise.
  RARM_CHECK(!std::all_of(frames.begin(), frames.end(), is_blank_frame), ErrorCode::kArgument,
             "the reference has no contrast: each of its ", frames.size(), " frames is blank (in every channel the "
             "standard deviation is below ", kBlankFrameDeviation, " level)");
  const double slack = options.slack.value_or(c.gate_slack);
  // calibrate_gate checks the slack too, but only after the encoding: a bad one should not cost it.
  RARM_CHECK(std::isfinite(slack) && slack >= 0, ErrorCode::kArgument,
             "slack must be finite and >= 0, got ", slack);

  std::unique_ptr<ThreadPool> own_pool;
  if (!options.pool) own_pool = std::make_unique<ThreadPool>(options.n_threads);
  ThreadPool& pool = options.pool ? *options.pool : *own_pool;

  auto impl = std::make_unique<detail::ReferenceImpl>();
  impl->model = model;
  impl->frame_count = static_cast<int>(frames.size());
  impl->frame_stride = stride;
  impl->window_step = options.window_step;
  impl->transforms = prepare_transforms(options.transforms, frames);
  std::vector<FrameView> seen = frames;  // the frames as the model sees them
  // One buffer per frame and transform: a transform's output may point into the one before it.
  const size_t transform_count = impl->transforms.size();
  std::vector<std::vector<uint8_t>> changed(frames.size() * transform_count);
  for (size_t i = 0; i < transform_count; ++i) {
    const FrameTransform::Demonstration& demonstration = *impl->transforms[i].demonstration;
    for (size_t f = 0; f < seen.size(); ++f) {
      seen[f] = demonstration.demonstration_frame(seen[f], changed[f * transform_count + i]);
    }
  }
  const detail::ModelImpl& m = detail::impl_of(*model);
  const int64_t clips = (static_cast<int64_t>(frames.size()) - span - 1) / options.window_step + 1;
  const int64_t total_work = static_cast<int64_t>(frames.size()) + clips;
  auto report = [&](int64_t done) {
    if (options.progress) options.progress(done, total_work);
  };

  std::vector<Mat> pooled(seen.size());
  detail::EncodeScratch encode_scratch;
  m.encode_frames(seen.data(), seen.size(), pool, encode_scratch, pooled.data(),
                  [&](size_t done) { report(static_cast<int64_t>(done)); });

  std::vector<QueryClip> queries;
  for (int64_t j = 0; j < clips; ++j) {
    std::vector<const Mat*> clip;
    for (int t = 0; t < c.clip_length; ++t) {
      clip.push_back(&pooled[detail::clip_frame(j * options.window_step + span, t, c.clip_length, stride)]);
    }
    const Mat x = m.clip_encoder.encode(clip, pool);
    queries.push_back(m.comparator.query(x, pool));
    impl->clips.push_back(m.comparator.reference(x, pool));
  }

  std::vector<const ReferenceClip*> refs;
  for (const ReferenceClip& r : impl->clips) refs.push_back(&r);
  const int M = static_cast<int>(clips);
  impl->self_scores.reserve(static_cast<size_t>(M) * M);
  std::vector<float> row;
  std::vector<PairScratch> scratch;
  for (int i = 0; i < M; ++i) {
    m.comparator.score_all(queries[i], refs, pool, row, scratch);
    impl->self_scores.insert(impl->self_scores.end(), row.begin(), row.end());
    report(static_cast<int64_t>(frames.size()) + i + 1);
  }

  impl->gate = calibrate_gate(impl->self_scores, M, slack, options.slack_unit.value_or(c.gate_slack_unit));
  return std::shared_ptr<const Reference>(new Reference(std::move(impl)));
}

std::shared_ptr<const Reference> Reference::from_file(std::shared_ptr<const Model> model,
                                                      const std::string& path,
                                                      const ReferenceOptions& options,
                                                      const ReadOptions& read) {
  const std::vector<Image> images = read_frames(path, read);
  try {
    return from_frames(std::move(model), views_of(images), options);
  } catch (const Error& e) {
    throw Error(e.code(), path + ": " + e.message());
  }
}

Reference::Reference(std::unique_ptr<detail::ReferenceImpl> impl) : impl_(std::move(impl)) {}
Reference::~Reference() = default;

const Model& Reference::model() const noexcept { return *impl_->model; }
const std::shared_ptr<const Model>& Reference::model_ptr() const noexcept { return impl_->model; }
int Reference::frame_count() const noexcept { return impl_->frame_count; }
int Reference::clip_count() const noexcept { return impl_->clip_count(); }
int Reference::frame_stride() const noexcept { return impl_->frame_stride; }
int Reference::clip_start(int j) const noexcept { return j * impl_->window_step; }
const std::vector<float>& Reference::progress_labels() const noexcept { return impl_->gate.progress_labels; }
const std::vector<float>& Reference::self_max() const noexcept { return impl_->gate.self_max; }
const std::vector<float>& Reference::thresholds() const noexcept { return impl_->gate.thresholds; }
float Reference::slack() const noexcept { return impl_->gate.slack; }
float Reference::score_spread() const noexcept { return impl_->gate.score_spread; }
const std::vector<float>& Reference::self_scores() const noexcept { return impl_->self_scores; }
const GateCalibration& Reference::calibration() const noexcept { return impl_->gate; }
const std::vector<PreparedTransform>& Reference::transforms() const noexcept { return impl_->transforms; }

}  // namespace rarm
