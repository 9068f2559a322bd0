// SPDX-License-Identifier: Apache-2.0
// rarm::Model: a loaded RARM checkpoint. Immutable after `load`, shared by any number of sessions and
// threads (each computing call takes the caller's ThreadPool).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "rarm/config.h"
#include "rarm/frame.h"
#include "rarm/thread_pool.h"

namespace rarm {

namespace detail {
struct ModelImpl;
struct ImplAccess;
}

/// How the checkpoint's bytes are read.
enum class FileAccess {
  kAuto,  ///< memory-map, fall back to reading
  kMap,   ///< memory-map or fail
  kRead,  ///< read into memory
};

/// Arithmetic of the linear layers (every projection and MLP) and of the comparator's attention; the
/// encoders' attention, softmax and norms stay f32.
enum class Precision {
  kF32,   ///< f32 throughout: matches the PyTorch reference to the golden tolerance
  kBF16,  ///< bf16 inputs and weights, f32 accumulation (AVX512-BF16): faster, scores within ~1e-2
};

struct LoadOptions {
  FileAccess access = FileAccess::kAuto;
  /// kBF16 throws rarm::Error(kArgument) on a CPU without AVX512-BF16 (or with $RARM_ISA set to another
  /// kernel set).
  Precision precision = Precision::kF32;
  /// Refuse a checkpoint with a NaN or ±Inf weight (rarm::Error(kFormat) naming the file and the tensor),
  /// which would otherwise surface only as NaN scores. One pass over the stored weights: about 1 ms of the
  /// 50–65 ms that loading the 12 MB rarm-tiny takes. Turn it off only for files you trust.
  bool check_finite = true;
};

/// One tensor of the checkpoint as stored in the file.
struct TensorDescription {
  std::string name;
  std::string dtype;  ///< "F32", "F16" or "BF16"
  std::vector<int64_t> shape;
};

class Model {
 public:
  /// Loads and checks a checkpoint (docs/checkpoint-format.md): every file rule, the config, every
  /// tensor's name, shape and dtype, and (unless `check_finite` is off) that every weight is finite; merges
  /// LoRA. Throws rarm::Error naming the file and what is wrong.
  static std::shared_ptr<const Model> load(const std::string& path, const LoadOptions& options = {});
  /// The default model: $RARM_MODEL if set, else the copy installed with rarm, else the source tree's
  /// (for programs run from a build tree). Throws rarm::Error(kIo) if none exists. See models/README.md.
  static std::string default_path();

  ~Model();
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;

  const ModelConfig& config() const noexcept;
  Precision precision() const noexcept;
  const std::string& path() const noexcept;
  /// Number of stored parameters (LoRA adapters included, the unused mask token excluded).
  int64_t parameter_count() const noexcept;
  const std::vector<TensorDescription>& tensors() const noexcept;

  // The model's stages, for inspection and custom pipelines. RewardSession uses them internally.

  /// Preprocessed frame: 3·S·S floats, CHW, RGB (model.md §2.1).
  std::vector<float> preprocess(const FrameView& frame) const;
  /// Frame → pooled frame tokens, G²·D floats (token-major).
  std::vector<float> encode_frame(const FrameView& frame, ThreadPool& pool) const;
  /// Several frames, encoded a few at a time (large GEMMs, bounded memory): for each, what `encode_frame` gives. With
  /// `RewardSession::push_encoded`, a stream scored against several references is encoded once.
  std::vector<std::vector<float>> encode_frames(const std::vector<FrameView>& frames, ThreadPool& pool) const;
  /// T pooled frames (each G²·D floats, time order) → clip representation, T·G²·C floats.
  std::vector<float> encode_clip(const std::vector<std::vector<float>>& pooled_frames,
                                 ThreadPool& pool) const;
  /// g(x, y): how well rollout clip x matches reference clip y (both from `encode_clip`).
  float compare(const std::vector<float>& x_clip, const std::vector<float>& y_clip,
                ThreadPool& pool) const;

 private:
  friend struct detail::ImplAccess;
  explicit Model(std::unique_ptr<detail::ModelImpl> impl);
  std::unique_ptr<detail::ModelImpl> impl_;
};

}  // namespace rarm
