// SPDX-License-Identifier: Apache-2.0
#include "model/tensor_table.h"

namespace rarm {
namespace {

class TableBuilder {
 public:
  void add(std::string name, std::vector<int64_t> shape, bool required = true) {
    rows_.push_back({std::move(name), std::move(shape), required});
  }
  void linear(const std::string& name, int64_t out, int64_t in, bool bias = true) {
    add(name + ".weight", {out, in});
    if (bias) add(name + ".bias", {out});
  }
  void norm(const std::string& name, int64_t dim) {
    add(name + ".weight", {dim});
    add(name + ".bias", {dim});
  }
  std::vector<TensorSpec> take() { return std::move(rows_); }

 private:
  std::vector<TensorSpec> rows_;
};

}  // namespace

std::vector<TensorSpec> tensor_table(const ModelConfig& c) {
  const int64_t D = c.encoder_dim, F = c.encoder_mlp_dim, C = c.temporal_dim, P = c.patch_size;
  const int64_t R = c.encoder_registers, r = c.lora_rank;
  TableBuilder t;
  t.add("encoder.embeddings.cls_token", {1, 1, D});
  if (R > 0) t.add("encoder.embeddings.register_tokens", {1, R, D});
  t.add("encoder.embeddings.mask_token", {1, 1, D}, /*required=*/false);
  t.add("encoder.embeddings.patch_embeddings.weight", {D, 3, P, P});
  t.add("encoder.embeddings.patch_embeddings.bias", {D});
  for (int i = 0; i < c.encoder_layers; ++i) {
    const std::string p = "encoder.layer." + std::to_string(i);
    t.norm(p + ".norm1", D);
    for (const char* proj : {"q_proj", "k_proj", "v_proj", "o_proj"}) {
      const std::string name = p + ".attention." + proj;
      t.linear(name, D, D, /*bias=*/std::string(proj) != "k_proj");  // DINOv3: no key bias
      if (r > 0) {
        t.add(name + ".lora_A", {r, D});
        t.add(name + ".lora_B", {D, r});
      }
    }
    t.add(p + ".layer_scale1.lambda1", {D});
    t.norm(p + ".norm2", D);
    t.linear(p + ".mlp.up_proj", F, D);
    t.linear(p + ".mlp.down_proj", D, F);
    t.add(p + ".layer_scale2.lambda1", {D});
  }
  t.norm("encoder.norm", D);

  t.linear("temporal.in_proj", C, D);
  t.norm("temporal.norm1", C);
  for (const char* proj : {"q_proj", "k_proj", "v_proj", "o_proj"}) {
    t.linear(std::string("temporal.attn.") + proj, C, C);
  }
  t.norm("temporal.norm2", C);
  t.linear("temporal.mlp.up_proj", c.temporal_mlp_dim, C);
  t.linear("temporal.mlp.down_proj", C, c.temporal_mlp_dim);
  t.norm("temporal.norm_out", C);

  t.norm("comparator.norm_q", C);
  t.norm("comparator.norm_kv", C);
  for (const char* proj : {"q_proj", "k_proj", "v_proj", "o_proj"}) {
    t.linear(std::string("comparator.") + proj, C, C);
  }
  t.norm("comparator.norm_z", C);
  t.linear("comparator.down_proj", c.comparator_proj_dim, C);
  t.linear("comparator.head", 1, c.comparator_proj_dim);
  return t.take();
}

}  // namespace rarm
