// SPDX-License-Identifier: Apache-2.0
#include "model/synthetic_checkpoint.h"

#include <cmath>
#include <cstring>

#include "model/tensor_table.h"

namespace rarm {
namespace {

uint64_t fnv1a64(const std::string& text) {
  uint64_t h = 0xCBF29CE484222325ull;
  for (unsigned char c : text) h = (h ^ c) * 0x100000001B3ull;
  return h;
}

uint64_t mix(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

void offset_and_amplitude(const std::string& name, const std::vector<int64_t>& shape, double& offset,
                          double& amplitude) {
  offset = 0;
  if (ends_with(name, ".lambda1")) {
    offset = 0.25, amplitude = 0.125;
  } else if (shape.size() == 1 && name.find("norm") != std::string::npos && ends_with(name, ".weight")) {
    offset = 1.0, amplitude = 0.25;
  } else if (ends_with(name, ".bias")) {
    amplitude = 0.125;
  } else if (name.find("token") != std::string::npos) {
    amplitude = 1.0;
  } else {
    int64_t numel = 1;
    for (int64_t d : shape) numel *= d;
    const double fan_in = static_cast<double>(numel / shape[0]);
    // Python's round() rounds halves to even; log2 of these fan-ins is never exactly a half.
    amplitude = std::exp2(std::nearbyint(std::log2(std::sqrt(3.0 / fan_in))));
  }
}

std::vector<uint8_t> encode(const std::vector<float>& values, io::DType dtype) {
  std::vector<uint8_t> bytes;
  if (dtype == io::DType::kF32) {
    bytes.resize(values.size() * 4);
    std::memcpy(bytes.data(), values.data(), bytes.size());
    return bytes;
  }
  bytes.resize(values.size() * 2);
  for (size_t i = 0; i < values.size(); ++i) {
    uint16_t half;
    if (dtype == io::DType::kBF16) {
      uint32_t bits;
      std::memcpy(&bits, &values[i], 4);
      half = static_cast<uint16_t>((bits + 0x7fffu + ((bits >> 16) & 1u)) >> 16);
    } else {
      // F16 by truncation to 10 mantissa bits (tests compare with the same truncated values).
      uint32_t bits;
      std::memcpy(&bits, &values[i], 4);
      const uint32_t sign = (bits >> 16) & 0x8000u;
      const int exponent = static_cast<int>((bits >> 23) & 0xff) - 127 + 15;
      const uint32_t mantissa = bits & 0x7fffffu;
      if ((bits & 0x7fffffffu) == 0) {
        half = static_cast<uint16_t>(sign);
      } else if (exponent > 0 && exponent < 31) {
        half = static_cast<uint16_t>(sign | (exponent << 10) | (mantissa >> 13));
      } else {
        half = static_cast<uint16_t>(sign);  // out of f16's normal range: flushed (tests avoid it)
      }
    }
    std::memcpy(&bytes[2 * i], &half, 2);
  }
  return bytes;
}

}  // namespace

std::vector<float> synthetic_tensor(const std::string& name, const std::vector<int64_t>& shape,
                                    uint64_t seed) {
  int64_t numel = 1;
  for (int64_t d : shape) numel *= d;
  double offset, amplitude;
  offset_and_amplitude(name, shape, offset, amplitude);
  const uint64_t base = fnv1a64(name) ^ seed;
  std::vector<float> out(static_cast<size_t>(numel));
  for (int64_t i = 0; i < numel; ++i) {
    const uint64_t h = mix(base + static_cast<uint64_t>(i + 1) * 0x9E3779B97F4A7C15ull);
    const double u = static_cast<double>(static_cast<int64_t>(h >> 44) - (int64_t{1} << 19)) *
                     std::exp2(-19.0);
    out[i] = static_cast<float>(offset + amplitude * u);
  }
  return out;
}

void write_synthetic_checkpoint(const std::string& path, const ModelConfig& config, uint64_t seed,
                                io::DType dtype) {
  std::vector<io::TensorToWrite> tensors;
  for (const TensorSpec& spec : tensor_table(config)) {
    tensors.push_back({spec.name, dtype, spec.shape,
                       encode(synthetic_tensor(spec.name, spec.shape, seed), dtype)});
  }
  io::write_safetensors(path, {{"rarm.config", config.to_json()}}, tensors);
}

}  // namespace rarm
