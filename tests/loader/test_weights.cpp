// SPDX-License-Identifier: Apache-2.0
// Model::load: the tensor table checked both ways, dtypes, the config in the metadata, LoRA merging.
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <utility>

#include <gtest/gtest.h>

#include "model/model_impl.h"
#include "model/tensor_table.h"
#include "rarm/model.h"
#include "rarm/error.h"
#include "model/synthetic_checkpoint.h"
#include "util/impl_access.h"

namespace rarm {
namespace {

const std::string kTinyModel = std::string(RARM_TEST_DATA_DIR) + "/tiny_model.safetensors";

std::string tmp_path(const std::string& name) { return std::string(RARM_TEST_TMP_DIR) + "/" + name; }

// The tiny model's tensors and metadata, to be edited and written back out.
struct Checkpoint {
  std::map<std::string, std::string> metadata;
  std::vector<io::TensorToWrite> tensors;

  static Checkpoint tiny() { return of(kTinyModel); }
  static Checkpoint of(const std::string& path) {
    const io::SafetensorsFile file = io::SafetensorsFile::open(path);
    Checkpoint c{file.metadata(), {}};
    for (const io::TensorInfo& t : file.tensors()) {
      c.tensors.push_back({t.name, t.dtype, t.shape, std::vector<uint8_t>(t.data, t.data + t.nbytes)});
    }
    return c;
  }
  io::TensorToWrite& find(const std::string& name) {
    for (auto& t : tensors) {
      if (t.name == name) return t;
    }
    throw std::out_of_range(name);
  }
  void erase(const std::string& name) {
    tensors.erase(std::remove_if(tensors.begin(), tensors.end(),
                                 [&](const io::TensorToWrite& t) { return t.name == name; }),
                  tensors.end());
  }
  std::string write(const std::string& name) const {
    const std::string path = tmp_path(name);
    io::write_safetensors(path, metadata, tensors);
    return path;
  }
};

// Expects Model::load(path) to throw `code` with every phrase in the message.
void expect_load_error(const std::string& path, ErrorCode code, const std::vector<std::string>& phrases,
                       const LoadOptions& options = {}) {
  try {
    Model::load(path, options);
    ADD_FAILURE() << "loaded " << path;
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), code) << e.what();
    for (const std::string& p : phrases) {
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << "'" << p << "' not in: " << e.what();
    }
  }
}

TEST(Weights, TinyModelLoads) {
  const auto model = Model::load(kTinyModel);
  EXPECT_EQ(model->config().encoder_dim, 32);
  EXPECT_EQ(model->config().lora_rank, 2);
  int64_t expected = 0;
  for (const TensorSpec& s : tensor_table(model->config())) {
    if (s.name == "encoder.embeddings.mask_token") continue;
    int64_t n = 1;
    for (int64_t d : s.shape) n *= d;
    expected += n;
  }
  EXPECT_EQ(model->parameter_count(), expected);
  EXPECT_EQ(model->tensors().size(), tensor_table(model->config()).size());
}

TEST(Weights, MapAndReadGiveTheSameModel) {
  const auto mapped = Model::load(kTinyModel, {FileAccess::kMap});
  const auto read = Model::load(kTinyModel, {FileAccess::kRead});
  EXPECT_EQ(detail::impl_of(*mapped).weights.encoder.layers[1].up.weight,
            detail::impl_of(*read).weights.encoder.layers[1].up.weight);
}

TEST(Weights, MissingTensorIsNamed) {
  Checkpoint c = Checkpoint::tiny();
  c.erase("temporal.norm2.bias");
  expect_load_error(c.write("missing.safetensors"), ErrorCode::kFormat,
                    {"missing.safetensors", "missing tensor 'temporal.norm2.bias'", "[24]"});
}

TEST(Weights, UnknownTensorIsNamed) {
  Checkpoint c = Checkpoint::tiny();
  c.tensors.push_back({"encoder.layer.9.norm1.weight", io::DType::kF32, {32}, std::vector<uint8_t>(128)});
  expect_load_error(c.write("unknown.safetensors"), ErrorCode::kFormat,
                    {"unknown.safetensors", "unknown tensor 'encoder.layer.9.norm1.weight'"});
}

TEST(Weights, WrongShapeNamesBothShapes) {
  Checkpoint c = Checkpoint::tiny();
  io::TensorToWrite& t = c.find("comparator.down_proj.weight");  // [16, 24]
  t.shape = {24, 16};
  expect_load_error(c.write("shape.safetensors"), ErrorCode::kShape,
                    {"shape.safetensors", "'comparator.down_proj.weight'", "shape [24, 16]",
                     "expected [16, 24]"});
}

TEST(Weights, NonFloatDtypeIsRejected) {
  Checkpoint c = Checkpoint::tiny();
  c.find("comparator.head.bias").dtype = io::DType::kI32;
  expect_load_error(c.write("dtype.safetensors"), ErrorCode::kShape,
                    {"'comparator.head.bias'", "dtype I32", "F32, F16 or BF16"});
}

TEST(Weights, ConfigMustBePresentAndValid) {
  Checkpoint c = Checkpoint::tiny();
  c.metadata.erase("rarm.config");
  expect_load_error(c.write("noconfig.safetensors"), ErrorCode::kConfig,
                    {"noconfig.safetensors", "rarm.config"});
  c = Checkpoint::tiny();
  c.metadata["rarm.config"] = "{\"format_version\": 1}";
  expect_load_error(c.write("badconfig.safetensors"), ErrorCode::kConfig,
                    {"badconfig.safetensors", "is missing"});
}

TEST(Weights, ConfigThatDisagreesWithTheTensorsIsCaught) {
  Checkpoint c = Checkpoint::tiny();
  ModelConfig config = ModelConfig::from_json(c.metadata["rarm.config"]);
  config.encoder_layers = 3;
  c.metadata["rarm.config"] = config.to_json();
  expect_load_error(c.write("layers.safetensors"), ErrorCode::kFormat,
                    {"missing tensor 'encoder.layer.2."});
}

TEST(Weights, AnUnknownFrameEncoderIsRefusedNamingIt) {
  Checkpoint c = Checkpoint::tiny();
  ModelConfig config = ModelConfig::from_json(c.metadata["rarm.config"]);
  config.frame_encoder = "resnet18";
  c.metadata["rarm.config"] = config.to_json();
  expect_load_error(c.write("resnet.safetensors"), ErrorCode::kConfig,
                    {"resnet.safetensors", "'frame_encoder' names \"resnet18\"", "it has \"dinov3_vit\""});
}

TEST(Weights, MaskTokenIsOptional) {
  Checkpoint c = Checkpoint::tiny();
  c.erase("encoder.embeddings.mask_token");
  EXPECT_NO_THROW(Model::load(c.write("nomask.safetensors")));
}

TEST(Weights, LoraIsMergedIntoTheBaseWeight) {
  const io::SafetensorsFile file = io::SafetensorsFile::open(kTinyModel);
  auto matrix = [&](const std::string& name) {
    const io::TensorInfo& t = file.get(name);
    const std::vector<float> v = file.to_f32(t);
    return Mat(Eigen::Map<const Mat>(v.data(), t.shape[0], t.shape[1]));
  };
  const auto model = Model::load(kTinyModel);
  const ModelConfig& c = model->config();
  const std::string p = "encoder.layer.1.attention.v_proj";
  const Mat expected = matrix(p + ".weight") + static_cast<float>(c.lora_alpha / c.lora_rank) *
                                                   (matrix(p + ".lora_B") * matrix(p + ".lora_A"));
  const Mat& merged = detail::impl_of(*model).weights.encoder.layers[1].v.weight;
  EXPECT_LT((merged - expected).cwiseAbs().maxCoeff(), 1e-6f);
  EXPECT_GT((merged - matrix(p + ".weight")).cwiseAbs().maxCoeff(), 1e-3f);  // LoRA did change it
}

// Half-precision checkpoints load, converted exactly to f32 at load (the error is the storage rounding;
// below 0.125 it is measured relative to 0.125, because F16 flushes tiny values here).
TEST(Weights, Bf16AndF16CheckpointsLoad) {
  ModelConfig config = Model::load(kTinyModel)->config();
  config.lora_rank = 0;
  config.lora_alpha = 0;
  const std::string name = "temporal.mlp.up_proj.weight";
  const std::vector<float> exact = synthetic_tensor(name, {48, 24}, 7);
  for (io::DType dtype : {io::DType::kBF16, io::DType::kF16}) {
    const std::string path = tmp_path(std::string("half_") + io::dtype_name(dtype) + ".safetensors");
    write_synthetic_checkpoint(path, config, 7, dtype);
    const auto model = Model::load(path);
    const Mat& w = detail::impl_of(*model).weights.temporal.up.weight;
    const float tolerance = dtype == io::DType::kBF16 ? 1.0f / 256 : 1.0f / 1024;
    double worst = 0;
    for (int i = 0; i < w.size(); ++i) {
      worst = std::max(worst, static_cast<double>(std::abs(w.data()[i] - exact[i]) /
                                                  std::max(std::abs(exact[i]), 0.125f)));
    }
    EXPECT_GT(worst, 0.0) << io::dtype_name(dtype) << " values are rounded";
    EXPECT_LE(worst, tolerance) << io::dtype_name(dtype);
  }
}

// Element `index` of an F32 tensor set to `value`.
void set_f32(io::TensorToWrite& tensor, size_t index, float value) {
  std::memcpy(tensor.bytes.data() + 4 * index, &value, sizeof value);
}

// A NaN or Inf weight is refused at load, naming the tensor, rather than showing up as NaN scores later.
TEST(Weights, NonFiniteWeightIsRefusedNamingTheTensor) {
  Checkpoint c = Checkpoint::tiny();
  set_f32(c.find("temporal.mlp.up_proj.weight"), 5, std::numeric_limits<float>::quiet_NaN());
  const std::string path = c.write("nan_weight.safetensors");
  expect_load_error(path, ErrorCode::kFormat,
                    {"nan_weight.safetensors: tensor 'temporal.mlp.up_proj.weight' holds a non-finite value",
                     "nan at element 5 of 1152"});
  // For a trusted file the check can be skipped; the NaN then reaches the weights as it is.
  LoadOptions trusted;
  trusted.check_finite = false;
  const auto model = Model::load(path, trusted);
  EXPECT_TRUE(std::isnan(detail::impl_of(*model).weights.temporal.up.weight.data()[5]));

  c = Checkpoint::tiny();
  set_f32(c.find("comparator.head.bias"), 0, -std::numeric_limits<float>::infinity());
  expect_load_error(c.write("inf_weight.safetensors"), ErrorCode::kFormat,
                    {"tensor 'comparator.head.bias' holds a non-finite value (-inf at element 0 of 1)"});
}

TEST(Weights, NonFiniteHalfPrecisionWeightsAreRefused) {
  ModelConfig config = Model::load(kTinyModel)->config();
  config.lora_rank = 0;
  config.lora_alpha = 0;
  // Inf in F16 and NaN in BF16, written as bit patterns.
  for (const auto& [dtype, bits] : {std::pair{io::DType::kF16, uint16_t{0x7C00}},
                                    std::pair{io::DType::kBF16, uint16_t{0x7FC1}}}) {
    SCOPED_TRACE(io::dtype_name(dtype));
    const std::string clean = tmp_path(std::string("finite_") + io::dtype_name(dtype) + ".safetensors");
    write_synthetic_checkpoint(clean, config, 7, dtype);
    Checkpoint c = Checkpoint::of(clean);
    io::TensorToWrite& tensor = c.find("encoder.layer.1.mlp.down_proj.weight");
    tensor.bytes[2 * 9] = static_cast<uint8_t>(bits & 0xFF);
    tensor.bytes[2 * 9 + 1] = static_cast<uint8_t>(bits >> 8);
    expect_load_error(c.write(std::string("nonfinite_") + io::dtype_name(dtype) + ".safetensors"),
                      ErrorCode::kFormat,
                      {"tensor 'encoder.layer.1.mlp.down_proj.weight' holds a non-finite value",
                       dtype == io::DType::kF16 ? "(inf at element 9 " : "(nan at element 9 "});
  }
}

// Finite adapters whose product overflows make the merged weight non-finite: refused the same way.
TEST(Weights, LoraThatOverflowsWhenMergedIsRefused) {
  Checkpoint c = Checkpoint::tiny();
  const std::string p = "encoder.layer.0.attention.v_proj";
  for (const char* part : {".lora_A", ".lora_B"}) {
    io::TensorToWrite& t = c.find(p + part);
    for (size_t i = 0; i < t.bytes.size() / 4; ++i) set_f32(t, i, 1e30f);
  }
  expect_load_error(c.write("lora_overflow.safetensors"), ErrorCode::kFormat,
                    {"lora_overflow.safetensors", "LoRA adapters of '" + p + "'", "non-finite"});
}

}  // namespace
}  // namespace rarm
