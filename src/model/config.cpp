// SPDX-License-Identifier: Apache-2.0
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <set>

#include <nlohmann/json.hpp>

#include "kernels/kernel_set.h"
#include "model/frame_encoder.h"
#include "rarm/config.h"
#include "util/check.h"

namespace rarm {
namespace {

using Json = nlohmann::json;

void need(bool cond, const char* field, const std::string& what) {
  RARM_CHECK(cond, ErrorCode::kConfig, "rarm.config: '", field, "' ", what);
}

const Json& field(const Json& j, const char* name) {
  auto it = j.find(name);
  need(it != j.end(), name, "is missing");
  return *it;
}

int get_int(const Json& j, const char* name, int lo, int hi) {
  const Json& v = field(j, name);
  need(v.is_number_integer(), name, "must be an integer");
  const int64_t x = v.get<int64_t>();
  need(x >= lo && x <= hi, name, str_cat("must be in [", lo, ", ", hi, "], got ", x));
  return static_cast<int>(x);
}

// Every number of the config ends up in float32 arithmetic (the normalisation, the weights, the gate), where
// a double beyond its range would be inf, so each is checked in that range. Converting such a double to
// float is also undefined behaviour, so the check comes first.
bool fits_float(double x) { return std::isfinite(x) && std::fabs(x) <= std::numeric_limits<float>::max(); }

// "finite as a 32-bit float (magnitude at most …)".
std::string float_range_rule(const char* as = "as a 32-bit float") {
  return str_cat("finite ", as, " (magnitude at most ", std::numeric_limits<float>::max(), ")");
}

double get_double(const Json& j, const char* name) {
  const Json& v = field(j, name);
  need(v.is_number(), name, "must be a number");
  const double x = v.get<double>();
  need(fits_float(x), name, str_cat("must be ", float_range_rule(), ", got ", x));
  return x;
}

std::array<float, 3> get_rgb(const Json& j, const char* name) {
  const Json& v = field(j, name);
  need(v.is_array() && v.size() == 3, name, "must be an array of 3 numbers");
  std::array<float, 3> out{};
  for (int c = 0; c < 3; ++c) {
    need(v[c].is_number(), name, "must hold 3 numbers");
    const double x = v[c].get<double>();
    need(fits_float(x), name, str_cat("must hold numbers ", float_range_rule("as 32-bit floats"), ", got ", x));
    out[c] = static_cast<float>(x);
  }
  return out;
}

constexpr const char* kChannelNames[3] = {"red", "green", "blue"};

const std::set<std::string>& known_keys() {
  static const std::set<std::string> keys = {
      "format_version", "frame_encoder", "image_size", "patch_size", "image_mean", "image_std", "encoder_dim",
      "encoder_layers", "encoder_heads", "encoder_registers", "encoder_mlp_dim", "encoder_rope_base",
      "encoder_rope_bf16_periods", "layer_norm_eps", "lora_rank", "lora_alpha", "pool_grid",
      "clip_length", "frame_stride", "temporal_dim", "temporal_heads", "temporal_mlp_dim",
      "temporal_rope_base", "comparator_heads", "comparator_proj_dim", "gate_slack", "gate_slack_unit"};
  return keys;
}

// The shortest decimal that reads back as the same float, so the JSON says 0.485, not 0.48500001430511475.
double shortest_decimal(float x) {
  char buf[32];
  const auto result = std::to_chars(buf, buf + sizeof buf, x);
  return std::strtod(std::string(buf, result.ptr).c_str(), nullptr);
}

std::array<double, 3> shortest_decimals(const std::array<float, 3>& v) {
  return {shortest_decimal(v[0]), shortest_decimal(v[1]), shortest_decimal(v[2])};
}

}  // namespace

const char* slack_unit_name(SlackUnit unit) noexcept {
  switch (unit) {
    case SlackUnit::kScore: return "score";
    case SlackUnit::kSpread: return "spread";
    case SlackUnit::kStep: return "step";
  }
  return "unknown";
}

SlackUnit parse_slack_unit(const std::string& name) {
  for (SlackUnit unit : {SlackUnit::kScore, SlackUnit::kSpread, SlackUnit::kStep}) {
    if (name == slack_unit_name(unit)) return unit;
  }
  fail(ErrorCode::kArgument, "slack unit must be \"score\", \"spread\" or \"step\", got \"", name, "\"");
}

ModelConfig ModelConfig::from_json(const std::string& text) {
  Json j = Json::parse(text, nullptr, /*allow_exceptions=*/false);
  RARM_CHECK(!j.is_discarded() && j.is_object(), ErrorCode::kConfig,
             "rarm.config is not a JSON object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    RARM_CHECK(known_keys().count(it.key()), ErrorCode::kConfig, "rarm.config: unknown key '",
               it.key(), "'");
  }
  ModelConfig c;
  c.format_version = get_int(j, "format_version", 1, 1);
  if (j.contains("frame_encoder")) {  // optional: checkpoints from before the key are all "dinov3_vit"
    need(j["frame_encoder"].is_string(), "frame_encoder", "must be a string");
    c.frame_encoder = j["frame_encoder"].get<std::string>();
  }
  c.image_size = get_int(j, "image_size", 16, 4096);
  c.patch_size = get_int(j, "patch_size", 1, 64);
  c.image_mean = get_rgb(j, "image_mean");
  c.image_std = get_rgb(j, "image_std");
  c.encoder_dim = get_int(j, "encoder_dim", 1, 8192);
  c.encoder_layers = get_int(j, "encoder_layers", 0, 64);
  c.encoder_heads = get_int(j, "encoder_heads", 1, 256);
  c.encoder_registers = get_int(j, "encoder_registers", 0, 64);
  c.encoder_mlp_dim = get_int(j, "encoder_mlp_dim", 1, 65536);
  c.encoder_rope_base = get_double(j, "encoder_rope_base");
  const Json& bf16 = field(j, "encoder_rope_bf16_periods");
  need(bf16.is_boolean(), "encoder_rope_bf16_periods", "must be true or false");
  c.encoder_rope_bf16_periods = bf16.get<bool>();
  c.layer_norm_eps = get_double(j, "layer_norm_eps");
  c.lora_rank = get_int(j, "lora_rank", 0, 256);
  c.lora_alpha = get_double(j, "lora_alpha");
  c.pool_grid = get_int(j, "pool_grid", 1, 4096);
  c.clip_length = get_int(j, "clip_length", 1, 64);
  c.frame_stride = get_int(j, "frame_stride", 1, 1000);
  c.temporal_dim = get_int(j, "temporal_dim", 1, 8192);
  c.temporal_heads = get_int(j, "temporal_heads", 1, 256);
  c.temporal_mlp_dim = get_int(j, "temporal_mlp_dim", 1, 65536);
  c.temporal_rope_base = get_double(j, "temporal_rope_base");
  c.comparator_heads = get_int(j, "comparator_heads", 1, 256);
  c.comparator_proj_dim = get_int(j, "comparator_proj_dim", 1, 8192);
  c.gate_slack = get_double(j, "gate_slack");
  const Json& unit = field(j, "gate_slack_unit");
  need(unit.is_string(), "gate_slack_unit", "must be a string");
  try {
    c.gate_slack_unit = parse_slack_unit(unit.get<std::string>());  // the one list of unit names
  } catch (const Error& e) {
    need(false, "gate_slack_unit", e.message());
  }
  c.validate();
  return c;
}

void ModelConfig::validate() const {
  const std::vector<std::string>& encoders = frame_encoder_names();
  if (std::find(encoders.begin(), encoders.end(), frame_encoder) == encoders.end()) {
    std::string known;
    for (const std::string& name : encoders) known += (known.empty() ? "\"" : ", \"") + name + "\"";
    need(false, "frame_encoder",
         str_cat("names \"", frame_encoder, "\", an architecture this build has no encoder for (it has ", known, ")"));
  }
  need(image_size % patch_size == 0, "image_size",
       str_cat("must be a multiple of patch_size ", patch_size, ", got ", image_size));
  for (int ch = 0; ch < 3; ++ch) {
    need(std::isfinite(image_mean[ch]), "image_mean", str_cat("must hold finite numbers, got ", image_mean[ch]));
    need(std::isfinite(image_std[ch]), "image_std", str_cat("must hold finite numbers, got ", image_std[ch]));
    need(image_std[ch] > 0, "image_std", "must be positive (as 32-bit floats)");
    // Preprocessing computes (level / 255 − mean) / std in float: every level must stay finite.
    for (const float level : {0.0f, 1.0f}) {
      const float normalised = (level - image_mean[ch]) / image_std[ch];
      RARM_CHECK(std::isfinite(normalised), ErrorCode::kConfig, "rarm.config: 'image_mean' and 'image_std' send ",
                 kChannelNames[ch], " level ", level * 255, " to ", normalised, ", not a finite 32-bit float");
    }
  }
  need(encoder_dim % encoder_heads == 0 && (encoder_dim / encoder_heads) % 4 == 0, "encoder_heads",
       str_cat("must split encoder_dim ", encoder_dim, " into heads of a multiple of 4 dims"));
  need(encoder_rope_base > 1, "encoder_rope_base", "must be > 1");
  // The norms take eps as a float, where a tiny double is 0.
  need(layer_norm_eps > 0 && layer_norm_eps <= 0.1 && static_cast<float>(layer_norm_eps) > 0, "layer_norm_eps",
       str_cat("must be in (0, 0.1] as a 32-bit float, got ", layer_norm_eps));
  need(fits_float(lora_alpha), "lora_alpha", str_cat("must be ", float_range_rule(), ", got ", lora_alpha));
  need(lora_rank == 0 || lora_alpha != 0, "lora_alpha", "must be non-zero when lora_rank > 0");
  need(fits_float(encoder_rope_base), "encoder_rope_base",
       str_cat("must be ", float_range_rule(), ", got ", encoder_rope_base));
  need(fits_float(temporal_rope_base), "temporal_rope_base",
       str_cat("must be ", float_range_rule(), ", got ", temporal_rope_base));
  need(fits_float(gate_slack), "gate_slack", str_cat("must be ", float_range_rule(), ", got ", gate_slack));
  need(pool_grid <= grid(), "pool_grid",
       str_cat("must be at most the patch grid ", grid(), ", got ", pool_grid));
  need(temporal_dim % temporal_heads == 0 && (temporal_dim / temporal_heads) % 2 == 0,
       "temporal_heads", str_cat("must split temporal_dim ", temporal_dim, " into even heads"));
  need(temporal_dim % comparator_heads == 0 && (temporal_dim / comparator_heads) % 2 == 0,
       "comparator_heads", str_cat("must split temporal_dim ", temporal_dim, " into even heads"));
  need(int64_t{comparator_heads} * clip_tokens() <= kernels::kMaxFoldedWidth, "comparator_heads",
       str_cat("times the clip's tokens (clip_length · pool_grid²) must be at most ", kernels::kMaxFoldedWidth,
               ", got ", comparator_heads, " × ", clip_tokens()));
  need(temporal_rope_base > 1, "temporal_rope_base", "must be > 1");
  need(gate_slack >= 0, "gate_slack", "must be >= 0");
}

std::string ModelConfig::to_json() const {
  Json j = {{"format_version", format_version},
            {"frame_encoder", frame_encoder},
            {"image_size", image_size},
            {"patch_size", patch_size},
            {"image_mean", shortest_decimals(image_mean)},
            {"image_std", shortest_decimals(image_std)},
            {"encoder_dim", encoder_dim},
            {"encoder_layers", encoder_layers},
            {"encoder_heads", encoder_heads},
            {"encoder_registers", encoder_registers},
            {"encoder_mlp_dim", encoder_mlp_dim},
            {"encoder_rope_base", encoder_rope_base},
            {"encoder_rope_bf16_periods", encoder_rope_bf16_periods},
            {"layer_norm_eps", layer_norm_eps},
            {"lora_rank", lora_rank},
            {"lora_alpha", lora_alpha},
            {"pool_grid", pool_grid},
            {"clip_length", clip_length},
            {"frame_stride", frame_stride},
            {"temporal_dim", temporal_dim},
            {"temporal_heads", temporal_heads},
            {"temporal_mlp_dim", temporal_mlp_dim},
            {"temporal_rope_base", temporal_rope_base},
            {"comparator_heads", comparator_heads},
            {"comparator_proj_dim", comparator_proj_dim},
            {"gate_slack", gate_slack},
            {"gate_slack_unit", slack_unit_name(gate_slack_unit)}};
  return j.dump();
}

}  // namespace rarm
