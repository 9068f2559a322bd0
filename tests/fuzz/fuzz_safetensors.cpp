// SPDX-License-Identifier: Apache-2.0
// libFuzzer target for the safetensors reader: any input must parse or throw rarm::Error, never crash.
// Seed corpora: tests/data/malformed/ and corpus/safetensors/ (see run.sh).
#include <cstddef>
#include <cstdint>

#include "io/safetensors.h"
#include "rarm/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using rarm::io::DType;
  try {
    const rarm::io::SafetensorsFile file = rarm::io::SafetensorsFile::from_bytes(data, size, "fuzz");
    // Reading every float tensor lets the sanitizers check the offsets the parser accepted.
    for (const rarm::io::TensorInfo& tensor : file.tensors()) {
      if (tensor.dtype == DType::kF32 || tensor.dtype == DType::kF16 || tensor.dtype == DType::kBF16) {
        file.to_f32(tensor);
      }
    }
  } catch (const rarm::Error&) {
    // Rejecting the input is the expected outcome for most of them.
  }
  return 0;
}
