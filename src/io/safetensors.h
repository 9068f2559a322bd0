// SPDX-License-Identifier: Apache-2.0
// A strict safetensors reader (and a small writer for tools and tests).
// Rules enforced: docs/checkpoint-format.md, "File rules the loader enforces".
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "io/mapped_file.h"

namespace rarm::io {

enum class DType { kBool, kU8, kI8, kU16, kI16, kU32, kI32, kU64, kI64, kF16, kBF16, kF32, kF64,
                   kF8E4M3, kF8E5M2 };

/// Bytes per element.
size_t dtype_size(DType dtype) noexcept;
/// The safetensors spelling: "F32", "BF16", ...
const char* dtype_name(DType dtype) noexcept;

/// One tensor of an opened file. `data` points into the file's bytes (not necessarily aligned).
struct TensorInfo {
  std::string name;
  DType dtype = DType::kF32;
  std::vector<int64_t> shape;
  const uint8_t* data = nullptr;
  size_t nbytes = 0;

  int64_t numel() const noexcept;
};

inline constexpr size_t kMaxHeaderSize = 100'000'000;
inline constexpr size_t kMaxRank = 8;
/// Most tensors a header may list (its __metadata__ not counted). A rarm checkpoint has fewer than 2 000 (at
/// most 64 encoder layers of 25 tensors with LoRA, and about 40 more); 65 536 leaves room for any other
/// safetensors file a tool opens, and bounds the memory a hostile header can make the parser ask for. More
/// tensors are refused, naming the file and the count.
inline constexpr size_t kMaxTensors = 65'536;

/// A validated safetensors file. Immutable and thread-safe after `open`.
class SafetensorsFile {
 public:
  /// Opens and validates `path`. Throws rarm::Error (kIo or kFormat) naming the file and the broken rule
  /// (and the tensor, where one is involved).
  static SafetensorsFile open(const std::string& path, MapMode mode = MapMode::kAuto);
  /// Validates bytes already in memory (copied); `label` stands for the file name in messages.
  static SafetensorsFile from_bytes(const uint8_t* data, size_t size, const std::string& label);

  const std::string& path() const noexcept { return path_; }
  /// `__metadata__`, empty if the file has none.
  const std::map<std::string, std::string>& metadata() const noexcept { return metadata_; }
  /// Tensors in file order (sorted by offset).
  const std::vector<TensorInfo>& tensors() const noexcept { return tensors_; }
  /// nullptr if absent.
  const TensorInfo* find(const std::string& name) const noexcept;
  /// Throws rarm::Error(kFormat) naming the file and the tensor if absent.
  const TensorInfo& get(const std::string& name) const;
  /// The tensor's values as f32 (from F32, F16 or BF16); throws rarm::Error(kShape) for other dtypes.
  std::vector<float> to_f32(const TensorInfo& tensor) const;

 private:
  SafetensorsFile() = default;
  void parse();

  std::string path_;
  std::shared_ptr<MappedFile> file_;       // set by open()
  std::shared_ptr<std::vector<uint8_t>> bytes_;  // set by from_bytes()
  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
  std::map<std::string, std::string> metadata_;
  std::vector<TensorInfo> tensors_;
  std::map<std::string, size_t> index_;
};

/// A tensor to write: `bytes` holds exactly numel × dtype_size bytes, little-endian, row-major.
struct TensorToWrite {
  std::string name;
  DType dtype = DType::kF32;
  std::vector<int64_t> shape;
  std::vector<uint8_t> bytes;
};

/// Writes a valid safetensors file (header padded with spaces to a multiple of 8, tensors in the given
/// order). Throws rarm::Error(kIo) if the file cannot be written, kArgument if a byte count is wrong.
void write_safetensors(const std::string& path, const std::map<std::string, std::string>& metadata,
                       const std::vector<TensorToWrite>& tensors);

/// f16 / bf16 bit patterns to f32, exactly.
float f16_to_f32(uint16_t bits) noexcept;
float bf16_to_f32(uint16_t bits) noexcept;

}  // namespace rarm::io
