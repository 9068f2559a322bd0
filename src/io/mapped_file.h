// SPDX-License-Identifier: Apache-2.0
// A read-only view of a whole file: memory-mapped, or read into memory as a fallback.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace rarm::io {

/// How `MappedFile::open` gets the bytes. `kAuto` maps and falls back to reading if mapping fails.
enum class MapMode { kAuto, kMap, kRead };

/// Owns the bytes of one file for its lifetime. Movable, not copyable. Thread-safe to read.
class MappedFile {
 public:
  /// Throws rarm::Error(kIo) naming the path if the file cannot be opened, mapped or read.
  static MappedFile open(const std::string& path, MapMode mode = MapMode::kAuto);

  MappedFile(MappedFile&&) noexcept;
  MappedFile& operator=(MappedFile&&) noexcept;
  ~MappedFile();

  const uint8_t* data() const noexcept;
  size_t size() const noexcept;
  const std::string& path() const noexcept;
  bool is_mapped() const noexcept;

 private:
  struct Impl;
  explicit MappedFile(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace rarm::io
