// SPDX-License-Identifier: Apache-2.0
// All weights of a model in compute layout, loaded and checked against the tensor table.
#pragma once

#include <string>
#include <vector>

#include "io/safetensors.h"
#include "rarm/model.h"
#include "model/layers.h"
#include "rarm/config.h"

namespace rarm {

struct EncoderLayerWeights {
  LayerNorm norm1, norm2;
  Linear q, k, v, o;  // LoRA already merged
  RowVec layer_scale1, layer_scale2;
  Linear up, down;
};

struct EncoderWeights {
  Mat cls_token;        // [1, D]
  Mat register_tokens;  // [R, D]
  Linear patch_embed;   // weight [D, 3·P·P], input ordered (channel, ky, kx)
  std::vector<EncoderLayerWeights> layers;
  LayerNorm norm;
};

struct ClipEncoderWeights {
  Linear in_proj;
  LayerNorm norm1;
  Linear q, k, v, o;
  LayerNorm norm2;
  Linear up, down;
  LayerNorm norm_out;
};

struct ComparatorWeights {
  LayerNorm norm_q, norm_kv;
  Linear q, k, v, o;
  LayerNorm norm_z;
  Linear down, head;
};

struct ModelWeights {
  EncoderWeights encoder;
  ClipEncoderWeights temporal;
  ComparatorWeights comparator;
};

/// The config stored in the file's `__metadata__["rarm.config"]`; throws rarm::Error(kConfig) naming the file.
ModelConfig read_config(const io::SafetensorsFile& file);

/// Checks the file's tensors against `tensor_table(config)` both ways (nothing missing, nothing unknown,
/// every shape and dtype right) and throws rarm::Error naming the file, the tensor and both shapes.
void check_tensors(const io::SafetensorsFile& file, const ModelConfig& config);

/// Throws rarm::Error(kFormat) naming the file, the tensor, the value and its element when a float tensor
/// holds NaN or ±Inf. One pass over the stored bits; nothing is converted.
void check_finite_weights(const io::SafetensorsFile& file);

/// Checks, converts to f32 and merges LoRA (W ← W + (alpha/rank)·B·A).
/// Reads and checks every tensor; the linear layers are packed for `precision`'s GEMM. With `check_finite`,
/// every weight, and every LoRA-merged weight, must be finite (check_finite_weights).
ModelWeights load_weights(const io::SafetensorsFile& file, const ModelConfig& config,
                          Precision precision = Precision::kF32, bool check_finite = true);

}  // namespace rarm
