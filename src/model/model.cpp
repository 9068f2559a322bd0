// SPDX-License-Identifier: Apache-2.0
#include "rarm/model.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#include "kernels/kernel_set.h"
#include "model/model_impl.h"
#include "model/preprocess.h"
#include "rarm/cpu.h"
#include "util/check.h"

namespace rarm {
namespace detail {

void ModelImpl::encode_frames(const FrameView* frames, size_t count, ThreadPool& pool, EncodeScratch& scratch,
                              Mat* pooled, const std::function<void(size_t)>& after_batch) const {
  const size_t plane = 3 * static_cast<size_t>(config.image_size) * config.image_size;
  for (size_t begin = 0; begin < count; begin += kEncodeBatch) {
    const size_t batch = std::min(count - begin, kEncodeBatch);
    if (scratch.pixels.size() < plane * batch) scratch.pixels.resize(plane * batch);
    scratch.inputs.clear();
    for (size_t f = 0; f < batch; ++f) scratch.inputs.push_back(scratch.pixels.data() + f * plane);
    pool.parallel_for(static_cast<int64_t>(batch), [&](int64_t f) {
      preprocess_frame(frames[begin + f], config, scratch.pixels.data() + f * plane);
    });
    encoder->encode_pooled(scratch.inputs.data(), static_cast<int>(batch), pooled + begin, pool);
    if (after_batch) after_batch(begin + batch);
  }
}

std::vector<Mat> ModelImpl::encode_frames(const std::vector<FrameView>& frames, ThreadPool& pool) const {
  std::vector<Mat> pooled(frames.size());
  EncodeScratch scratch;
  encode_frames(frames.data(), frames.size(), pool, scratch, pooled.data());
  return pooled;
}

Mat to_mat(const std::vector<float>& values, int rows, int cols, const char* what) {
  RARM_CHECK(values.size() == static_cast<size_t>(rows) * cols, ErrorCode::kShape, what, " has ",
             values.size(), " values, expected ", rows, "×", cols, " = ",
             static_cast<size_t>(rows) * cols);
  return Eigen::Map<const Mat>(values.data(), rows, cols);
}

}  // namespace detail

namespace {

io::MapMode map_mode(FileAccess access) {
  switch (access) {
    case FileAccess::kMap: return io::MapMode::kMap;
    case FileAccess::kRead: return io::MapMode::kRead;
    case FileAccess::kAuto: break;
  }
  return io::MapMode::kAuto;
}

std::vector<float> to_vector(const Mat& m) { return std::vector<float>(m.data(), m.data() + m.size()); }

}  // namespace

std::string Model::default_path() {
  if (const char* env = std::getenv("RARM_MODEL"); env && *env) {
    RARM_CHECK(std::filesystem::is_regular_file(env), ErrorCode::kIo, "RARM_MODEL names '", env,
               "', which is not a file");
    return env;
  }
  // An installation moved to another prefix keeps share/ beside bin/.
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::string beside_exe =
      ec ? "" : (exe.parent_path().parent_path() / "share/rarm/models/default.safetensors").string();
  for (const std::string& candidate : {beside_exe, std::string(RARM_INSTALLED_MODEL),
                                       std::string(RARM_SOURCE_MODEL)}) {
    if (!candidate.empty() && std::filesystem::is_regular_file(candidate)) return candidate;
  }
  fail(ErrorCode::kIo, "no default model: set RARM_MODEL or pass a model path (looked for ",
       RARM_INSTALLED_MODEL, " and ", RARM_SOURCE_MODEL, ")");
}

std::shared_ptr<const Model> Model::load(const std::string& path, const LoadOptions& options) {
  const io::SafetensorsFile file = io::SafetensorsFile::open(path, map_mode(options.access));
  if (options.precision == Precision::kBF16 && kernels::active().gemm_packed_bf16 == nullptr) {
    std::string runs;
    for (const std::string& isa : supported_isas()) runs += (runs.empty() ? "" : ", ") + isa;
    fail(ErrorCode::kArgument, "bf16 precision needs AVX512-BF16; the kernel set in use is '", active_isa(),
         "' (this CPU runs: ", runs, ")");
  }
  ModelConfig config = read_config(file);
  ModelWeights weights = load_weights(file, config, options.precision, options.check_finite);
  auto impl = std::make_unique<detail::ModelImpl>(path, std::move(config), std::move(weights));
  impl->precision = options.precision;
  for (const io::TensorInfo& t : file.tensors()) {
    impl->tensors.push_back({t.name, io::dtype_name(t.dtype), t.shape});
    if (t.name != "encoder.embeddings.mask_token") impl->parameter_count += t.numel();
  }
  return std::shared_ptr<const Model>(new Model(std::move(impl)));
}

Model::Model(std::unique_ptr<detail::ModelImpl> impl) : impl_(std::move(impl)) {}
Precision Model::precision() const noexcept { return impl_->precision; }
Model::~Model() = default;

const ModelConfig& Model::config() const noexcept { return impl_->config; }
const std::string& Model::path() const noexcept { return impl_->path; }
int64_t Model::parameter_count() const noexcept { return impl_->parameter_count; }
const std::vector<TensorDescription>& Model::tensors() const noexcept { return impl_->tensors; }

std::vector<float> Model::preprocess(const FrameView& frame) const {
  std::vector<float> pixels(3 * static_cast<size_t>(config().image_size) * config().image_size);
  preprocess_frame(frame, config(), pixels.data());
  return pixels;
}

std::vector<float> Model::encode_frame(const FrameView& frame, ThreadPool& pool) const {
  validate_frame(frame);
  return to_vector(impl_->encode_frames({frame}, pool).front());
}

std::vector<std::vector<float>> Model::encode_frames(const std::vector<FrameView>& frames,
                                                    ThreadPool& pool) const {
  for (size_t f = 0; f < frames.size(); ++f) validate_numbered_frame(frames[f], f, "frame");
  std::vector<std::vector<float>> out;
  for (const Mat& m : impl_->encode_frames(frames, pool)) out.push_back(to_vector(m));
  return out;
}

std::vector<float> Model::encode_clip(const std::vector<std::vector<float>>& pooled_frames,
                                      ThreadPool& pool) const {
  const ModelConfig& c = config();
  std::vector<Mat> frames;
  for (const auto& f : pooled_frames) {
    frames.push_back(detail::to_mat(f, c.pooled_tokens(), c.encoder_dim, "pooled frame"));
  }
  std::vector<const Mat*> views;
  for (const Mat& m : frames) views.push_back(&m);
  return to_vector(impl_->clip_encoder.encode(views, pool));
}

float Model::compare(const std::vector<float>& x_clip, const std::vector<float>& y_clip,
                     ThreadPool& pool) const {
  const ModelConfig& c = config();
  const Comparator& comparator = impl_->comparator;
  const QueryClip q = comparator.query(detail::to_mat(x_clip, c.clip_tokens(), c.temporal_dim, "x clip"), pool);
  const ReferenceClip r =
      comparator.reference(detail::to_mat(y_clip, c.clip_tokens(), c.temporal_dim, "y clip"), pool);
  return comparator.score(q, r);
}

}  // namespace rarm
