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
  WeightReader(const io::SafetensorsFile& file, const ModelConfig& config)
      : file_(file), eps_(static_cast<float>(config.layer_norm_eps)) {}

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

 private:
  const io::SafetensorsFile& file_;
  float eps_;
};

bool is_float(io::DType d) {
  return d == io::DType::kF32 || d == io::DType::kF16 || d == io::DType::kBF16;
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

ModelWeights load_weights(const io::SafetensorsFile& file, const ModelConfig& c, Precision precision) {
  check_tensors(file, c);
  const WeightReader w(file, c);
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
