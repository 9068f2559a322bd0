// SPDX-License-Identifier: Apache-2.0
#include "model/weights.h"

#include <map>

#include "model/tensor_table.h"
#include "util/check.h"

namespace rarm {
namespace {

constexpr const char* kConfigKey = "rarm.config";

// Reads named tensors of a checked file into compute layout.
class WeightReader {
 public:
  WeightReader(const io::SafetensorsFile& file, const ModelConfig& config, bool check_finite)
      : file_(file), eps_(static_cast<float>(config.layer_norm_eps)), check_finite_(check_finite) {}

  Mat matrix(const std::string& name, Eigen::Index rows, Eigen::Index cols) const {
    const std::vector<float> values = file_.to_f32(file_.get(name));
    RARM_CHECK(static_cast<Eigen::Index>(values.size()) == rows * cols, ErrorCode::kInternal,
               file_.path(), ": tensor '", name, "' does not hold ", rows, "×", cols, " values");
    return Eigen::Map<const Mat>(values.data(), rows, cols);
  }
  RowVec vector(const std::string& name, Eigen::Index size) const { return matrix(name, 1, size); }

  Linear linear(const std::string& name, bool bias = true) const {
    const auto& shape = file_.get(name + ".weight").shape;
    Linear l;
    l.weight = matrix(name + ".weight", shape[0], shape[1]);
    if (bias) l.bias = vector(name + ".bias", shape[0]);
    return l;
  }
  LayerNorm norm(const std::string& name) const {
    const int64_t dim = file_.get(name + ".weight").shape[0];
    return LayerNorm{vector(name + ".weight", dim), vector(name + ".bias", dim), eps_};
  }
  // Finite adapters can still overflow when merged.
  void check_merged(const Mat& weight, const std::string& name) const {
    RARM_CHECK(!check_finite_ || weight.allFinite(), ErrorCode::kFormat, file_.path(), ": merging the LoRA "
               "adapters of '", name, "' into its weight gives non-finite values");
  }

 private:
  const io::SafetensorsFile& file_;
  float eps_;
  bool check_finite_;
};

bool is_float(io::DType d) {
  return d == io::DType::kF32 || d == io::DType::kF16 || d == io::DType::kBF16;
}

// Index of the first element of `count` little-endian values of `width` bytes whose exponent bits, within
// the value's top two bytes, are all set (±Inf or NaN), or `count` if none. No value is converted: this is
// one pass over the bytes, which are not necessarily aligned.
size_t first_non_finite(const uint8_t* bytes, size_t count, size_t width, uint16_t exponent_mask) {
  for (size_t i = 0; i < count; ++i) {
    const uint8_t* top = bytes + i * width + width - 2;
    const uint16_t high = static_cast<uint16_t>(top[0] | (top[1] << 8));
    if ((high & exponent_mask) == exponent_mask) return i;
  }
  return count;
}

EncoderLayerWeights read_encoder_layer(const WeightReader& w, const ModelConfig& c, int index) {
  const std::string p = "encoder.layer." + std::to_string(index);
  EncoderLayerWeights l;
  l.norm1 = w.norm(p + ".norm1");
  l.norm2 = w.norm(p + ".norm2");
  Linear* projections[4] = {&l.q, &l.k, &l.v, &l.o};
  const char* names[4] = {"q_proj", "k_proj", "v_proj", "o_proj"};
  for (int i = 0; i < 4; ++i) {
    const std::string name = p + ".attention." + names[i];
    *projections[i] = w.linear(name, /*bias=*/i != 1);
    if (c.lora_rank > 0) {
      const Mat a = w.matrix(name + ".lora_A", c.lora_rank, c.encoder_dim);
      const Mat b = w.matrix(name + ".lora_B", c.encoder_dim, c.lora_rank);
      projections[i]->weight += static_cast<float>(c.lora_alpha / c.lora_rank) * (b * a);
      w.check_merged(projections[i]->weight, name);
    }
  }
  l.layer_scale1 = w.vector(p + ".layer_scale1.lambda1", c.encoder_dim);
  l.layer_scale2 = w.vector(p + ".layer_scale2.lambda1", c.encoder_dim);
  l.up = w.linear(p + ".mlp.up_proj");
  l.down = w.linear(p + ".mlp.down_proj");
  return l;
}

}  // namespace

ModelConfig read_config(const io::SafetensorsFile& file) {
  auto it = file.metadata().find(kConfigKey);
  RARM_CHECK(it != file.metadata().end(), ErrorCode::kConfig, file.path(),
             ": no __metadata__[\"", kConfigKey, "\"]; is this a rarm checkpoint? (DINOv3 weights "
             "must go through tools/convert_dinov3.py first)");
  try {
    return ModelConfig::from_json(it->second);
  } catch (const Error& e) {
    throw Error(e.code(), file.path() + ": " + e.message());
  }
}

void check_tensors(const io::SafetensorsFile& file, const ModelConfig& config) {
  std::map<std::string, TensorSpec> table;
  for (TensorSpec& spec : tensor_table(config)) table.emplace(spec.name, std::move(spec));
  for (const io::TensorInfo& t : file.tensors()) {
    auto it = table.find(t.name);
    RARM_CHECK(it != table.end(), ErrorCode::kFormat, file.path(), ": unknown tensor '", t.name,
               "' (not part of this config's tensor table)");
    RARM_CHECK(t.shape == it->second.shape, ErrorCode::kShape, file.path(), ": tensor '", t.name,
               "' has shape ", shape_string(t.shape), ", expected ",
               shape_string(it->second.shape));
    RARM_CHECK(is_float(t.dtype), ErrorCode::kShape, file.path(), ": tensor '", t.name,
               "' has dtype ", io::dtype_name(t.dtype), ", expected F32, F16 or BF16");
  }
  for (const auto& [name, spec] : table) {
    RARM_CHECK(!spec.required || file.find(name), ErrorCode::kFormat, file.path(),
               ": missing tensor '", name, "' of shape ", shape_string(spec.shape));
  }
}

void check_finite_weights(const io::SafetensorsFile& file) {
  for (const io::TensorInfo& t : file.tensors()) {
    uint16_t exponent_mask;  // of the value's top 16 bits
    switch (t.dtype) {
      case io::DType::kF32: exponent_mask = 0x7F80; break;
      case io::DType::kBF16: exponent_mask = 0x7F80; break;
      case io::DType::kF16: exponent_mask = 0x7C00; break;
      default: continue;  // check_tensors refuses the other dtypes
    }
    const size_t width = io::dtype_size(t.dtype), count = t.nbytes / width;
    const size_t bad = first_non_finite(t.data, count, width, exponent_mask);
    if (bad == count) continue;
    io::TensorInfo one = t;  // just the bad element, converted to say what it is
    one.data = t.data + bad * width;
    one.nbytes = width;
    one.shape = {1};
    fail(ErrorCode::kFormat, file.path(), ": tensor '", t.name, "' holds a non-finite value (",
         file.to_f32(one).front(), " at element ", bad, " of ", count, "); a checkpoint must hold finite weights");
  }
}

ModelWeights load_weights(const io::SafetensorsFile& file, const ModelConfig& c, Precision precision,
                          bool check_finite) {
  check_tensors(file, c);
  if (check_finite) check_finite_weights(file);
  const WeightReader w(file, c, check_finite);
  ModelWeights m;
  EncoderWeights& e = m.encoder;
  const int D = c.encoder_dim, P = c.patch_size;
  e.cls_token = w.matrix("encoder.embeddings.cls_token", 1, D);
  if (c.encoder_registers > 0) {
    e.register_tokens = w.matrix("encoder.embeddings.register_tokens", c.encoder_registers, D);
  }
  e.patch_embed.weight = w.matrix("encoder.embeddings.patch_embeddings.weight", D, 3 * P * P);
  e.patch_embed.bias = w.vector("encoder.embeddings.patch_embeddings.bias", D);
  for (int i = 0; i < c.encoder_layers; ++i) e.layers.push_back(read_encoder_layer(w, c, i));
  e.norm = w.norm("encoder.norm");

  ClipEncoderWeights& t = m.temporal;
  t.in_proj = w.linear("temporal.in_proj");
  t.norm1 = w.norm("temporal.norm1");
  t.q = w.linear("temporal.attn.q_proj");
  t.k = w.linear("temporal.attn.k_proj");
  t.v = w.linear("temporal.attn.v_proj");
  t.o = w.linear("temporal.attn.o_proj");
  t.norm2 = w.norm("temporal.norm2");
  t.up = w.linear("temporal.mlp.up_proj");
  t.down = w.linear("temporal.mlp.down_proj");
  t.norm_out = w.norm("temporal.norm_out");

  ComparatorWeights& k = m.comparator;
  k.norm_q = w.norm("comparator.norm_q");
  k.norm_kv = w.norm("comparator.norm_kv");
  k.q = w.linear("comparator.q_proj");
  k.k = w.linear("comparator.k_proj");
  k.v = w.linear("comparator.v_proj");
  k.o = w.linear("comparator.o_proj");
  k.norm_z = w.norm("comparator.norm_z");
  k.down = w.linear("comparator.down_proj");
  k.head = w.linear("comparator.head");
  // Packed last, after the LoRA merge changed the encoder's projections. The comparator's o_proj is not:
  // it is folded into each reference clip's values from its f32 weight (Comparator::reference).
  for (Linear* l : {&e.patch_embed, &t.in_proj, &t.q, &t.k, &t.v, &t.o, &t.up, &t.down, &k.q, &k.k, &k.v,
                    &k.down}) {
    l->pack(precision);
  }
  for (EncoderLayerWeights& layer : e.layers) {
    for (Linear* l : {&layer.q, &layer.k, &layer.v, &layer.o, &layer.up, &layer.down}) l->pack(precision);
  }
  return m;
}

}  // namespace rarm
