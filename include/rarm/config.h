// SPDX-License-Identifier: Apache-2.0
// ModelConfig: every size of a RARM model, as stored in the checkpoint (docs/checkpoint-format.md).
#pragma once

#include <array>
#include <string>

namespace rarm {

/// How the confidence gate's slack is expressed.
enum class SlackUnit {
  kScore,   ///< in comparator score units (the paper's Δ)
  kSpread,  ///< in multiples of the spread of the reference's self-comparison scores
  /// Per reference clip, in multiples of how far its self-score m_j drops to the less similar of its adjacent
  /// reference clips (beyond the paper): a clip where the demonstration changes fast gets a loose threshold, a
  /// still one a tight threshold. Adjacent clips are `window_step` frames apart, so the unit follows it.
  kStep,
};

/// "score", "spread" or "step"; `parse_slack_unit` throws rarm::Error(kArgument) for anything else.
const char* slack_unit_name(SlackUnit unit) noexcept;
SlackUnit parse_slack_unit(const std::string& name);

/// The model's sizes and constants. Plain data; `from_json` range-checks every field.
struct ModelConfig {
  int format_version = 1;
  /// The frame encoder's architecture; a checkpoint without the key has the default. A name this build has
  /// no encoder for is refused at load, naming it.
  std::string frame_encoder = "dinov3_vit";
  int image_size = 128;  ///< S: frames are resized to S×S
  int patch_size = 16;   ///< P
  std::array<float, 3> image_mean{0.485f, 0.456f, 0.406f};  ///< RGB
  std::array<float, 3> image_std{0.229f, 0.224f, 0.225f};   ///< RGB
  int encoder_dim = 192;        ///< D
  int encoder_layers = 6;
  int encoder_heads = 3;
  int encoder_registers = 4;
  int encoder_mlp_dim = 768;
  double encoder_rope_base = 100.0;
  bool encoder_rope_bf16_periods = true;  ///< round RoPE periods to bfloat16, as DINOv3's release does
  double layer_norm_eps = 1e-5;
  int lora_rank = 0;            ///< encoder attention LoRA rank; 0 = none
  double lora_alpha = 0.0;
  int pool_grid = 4;            ///< G
  int clip_length = 5;          ///< T
  int frame_stride = 1;         ///< default stride between a clip's frames
  int temporal_dim = 128;       ///< C
  int temporal_heads = 2;
  int temporal_mlp_dim = 512;
  double temporal_rope_base = 10000.0;
  int comparator_heads = 2;
  int comparator_proj_dim = 64;  ///< c
  double gate_slack = 0.5;
  SlackUnit gate_slack_unit = SlackUnit::kScore;

  int grid() const { return image_size / patch_size; }             ///< Hp = Wp
  int patch_count() const { return grid() * grid(); }              ///< HW
  int prefix_tokens() const { return 1 + encoder_registers; }      ///< CLS + registers
  int pooled_tokens() const { return pool_grid * pool_grid; }      ///< G²
  int clip_tokens() const { return clip_length * pooled_tokens(); }  ///< n = T·G²

  /// Parses and range-checks the `rarm.config` JSON; throws rarm::Error(kConfig) naming the field.
  static ModelConfig from_json(const std::string& json);
  /// The `rarm.config` JSON of this config.
  std::string to_json() const;
  /// Throws rarm::Error(kConfig) naming the first field out of range.
  void validate() const;
};

}  // namespace rarm
