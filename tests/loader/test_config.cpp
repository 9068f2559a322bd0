// SPDX-License-Identifier: Apache-2.0
// ModelConfig: parsing, range checks and the round trip through JSON.
#include <limits>
#include <tuple>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "rarm/config.h"
#include "rarm/error.h"

namespace rarm {
namespace {

nlohmann::json valid_json() { return nlohmann::json::parse(ModelConfig{}.to_json()); }

// Expects from_json to throw kConfig with `phrase` in the message.
void expect_rejected(const nlohmann::json& j, const std::string& phrase) {
  try {
    ModelConfig::from_json(j.dump());
    ADD_FAILURE() << "accepted: " << j.dump();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kConfig) << e.what();
    EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
  }
}

TEST(ModelConfig, RoundTripsThroughJson) {
  ModelConfig c;
  c.image_size = 224;
  c.lora_rank = 4;
  c.lora_alpha = 8;
  c.gate_slack_unit = SlackUnit::kSpread;
  const ModelConfig back = ModelConfig::from_json(c.to_json());
  EXPECT_EQ(back.to_json(), c.to_json());
  EXPECT_EQ(back.grid(), 14);
  EXPECT_EQ(back.clip_tokens(), 5 * 16);
  c.gate_slack_unit = SlackUnit::kStep;
  EXPECT_EQ(ModelConfig::from_json(c.to_json()).gate_slack_unit, SlackUnit::kStep);
}

TEST(ModelConfig, FrameEncoderIsOptionalAndChecked) {
  auto j = valid_json();
  EXPECT_EQ(j["frame_encoder"], "dinov3_vit");
  j.erase("frame_encoder");  // checkpoints from before the key
  EXPECT_EQ(ModelConfig::from_json(j.dump()).frame_encoder, "dinov3_vit");
  j["frame_encoder"] = "resnet18";
  expect_rejected(j, "'frame_encoder' names \"resnet18\", an architecture this build has no encoder for");
  j["frame_encoder"] = 3;
  expect_rejected(j, "'frame_encoder' must be a string");
}

TEST(ModelConfig, RejectsMalformedJson) {
  try {
    ModelConfig::from_json("{\"image_size\": ");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kConfig);
  }
  expect_rejected(nlohmann::json::array(), "not a JSON object");
}

TEST(ModelConfig, RejectsUnknownAndMissingKeys) {
  auto j = valid_json();
  j["image_sise"] = 128;
  expect_rejected(j, "unknown key 'image_sise'");
  j = valid_json();
  j.erase("clip_length");
  expect_rejected(j, "'clip_length' is missing");
}

TEST(ModelConfig, RejectsWrongTypes) {
  auto j = valid_json();
  j["image_size"] = 128.5;
  expect_rejected(j, "'image_size' must be an integer");
  j = valid_json();
  j["encoder_rope_bf16_periods"] = 1;
  expect_rejected(j, "'encoder_rope_bf16_periods' must be true or false");
  j = valid_json();
  j["image_mean"] = {0.5, 0.5};
  expect_rejected(j, "'image_mean' must be an array of 3 numbers");
  j = valid_json();
  j["gate_slack_unit"] = "percent";
  expect_rejected(j, "'gate_slack_unit'");
  expect_rejected(j, "got \"percent\"");
  j["gate_slack_unit"] = 3;
  expect_rejected(j, "'gate_slack_unit' must be a string");
}

TEST(ModelConfig, RejectsOutOfRangeValues) {
  const std::pair<const char*, nlohmann::json> cases[] = {
      {"format_version", 2},      {"image_size", 8},          {"patch_size", 0},
      {"encoder_layers", -1},     {"encoder_heads", 0},       {"clip_length", 0},
      {"frame_stride", 0},        {"temporal_dim", 100000},   {"lora_rank", 1000},
  };
  for (const auto& [key, value] : cases) {
    auto j = valid_json();
    j[key] = value;
    expect_rejected(j, std::string("'") + key + "' must be in");
  }
}

TEST(ModelConfig, RejectsInconsistentSizes) {
  auto j = valid_json();
  j["image_size"] = 130;  // not a multiple of 16
  expect_rejected(j, "multiple of patch_size");
  j = valid_json();
  j["encoder_heads"] = 5;  // 192 / 5 is not an integer
  expect_rejected(j, "'encoder_heads'");
  j = valid_json();
  j["encoder_dim"] = 192;
  j["encoder_heads"] = 32;  // heads of 6 dims: not a multiple of 4 (2D RoPE)
  expect_rejected(j, "multiple of 4");
  j = valid_json();
  j["comparator_heads"] = 3;  // 128 / 3
  expect_rejected(j, "'comparator_heads'");
  j = valid_json();
  j["pool_grid"] = 8;
  j["clip_length"] = 64;
  j["comparator_heads"] = 8;  // 8 heads × 64·8² tokens: wider than the comparator kernel's tile
  expect_rejected(j, "at most 16384");
  j = valid_json();
  j["pool_grid"] = 9;  // grid is 128 / 16 = 8
  expect_rejected(j, "at most the patch grid 8");
  j = valid_json();
  j["layer_norm_eps"] = 0;
  expect_rejected(j, "'layer_norm_eps'");
  j = valid_json();
  j["lora_rank"] = 4;
  j["lora_alpha"] = 0;
  expect_rejected(j, "'lora_alpha'");
  j = valid_json();
  j["image_std"] = {0.2, 0.0, 0.2};
  expect_rejected(j, "'image_std' must be positive");
  j = valid_json();
  j["gate_slack"] = -0.1;
  expect_rejected(j, "'gate_slack' must be >= 0");
}

// Numbers are checked in the type the runtime computes with: a double beyond float32's range would load as
// inf (an image_std of 1e39 makes every normalised pixel 0: a blind model), a tiny one as 0.
TEST(ModelConfig, RejectsNumbersBeyondFloat32) {
  const std::tuple<const char*, nlohmann::json, const char*> cases[] = {
      {"image_std", {0.2, 1e39, 0.2}, "'image_std' must hold numbers finite as 32-bit floats"},
      {"image_mean", {0.5, 0.5, 1e39}, "'image_mean' must hold numbers finite as 32-bit floats"},
      {"image_mean", {-1e38, 0.5, 0.5}, "'image_mean' and 'image_std' send red level"},
      {"image_std", {0.2, 1e-44, 0.2}, "'image_mean' and 'image_std' send green level"},
      {"image_std", {0.2, 0.2, 1e-50}, "'image_std' must be positive"},
      {"layer_norm_eps", 1e-50, "'layer_norm_eps' must be in (0, 0.1]"},
      {"gate_slack", 1e39, "'gate_slack' must be finite as a 32-bit float"},
      {"encoder_rope_base", 1e39, "'encoder_rope_base' must be finite as a 32-bit float"},
      {"temporal_rope_base", 1e300, "'temporal_rope_base' must be finite as a 32-bit float"},
  };
  for (const auto& [key, value, phrase] : cases) {
    SCOPED_TRACE(key);
    auto j = valid_json();
    j[key] = value;
    expect_rejected(j, phrase);
  }
  auto j = valid_json();
  j["lora_rank"] = 4;
  j["lora_alpha"] = -1e39;
  expect_rejected(j, "'lora_alpha' must be finite as a 32-bit float");

  // The largest float still loads where a field has no tighter range.
  j = valid_json();
  j["gate_slack"] = 3.4e38;
  EXPECT_EQ(ModelConfig::from_json(j.dump()).gate_slack, 3.4e38);
  // validate() checks a config built in code the same way.
  ModelConfig c;
  c.image_std[1] = std::numeric_limits<float>::infinity();
  EXPECT_THROW(c.validate(), Error);
  c = ModelConfig{};
  c.image_mean[0] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(c.validate(), Error);
}

}  // namespace
}  // namespace rarm
