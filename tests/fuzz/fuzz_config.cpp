// SPDX-License-Identifier: Apache-2.0
// libFuzzer target for the model config (the checkpoint's "rarm.config" JSON): any text must give a
// range-checked ModelConfig or throw rarm::Error, never crash; a config that passes must read back from its own
// JSON (an exception escaping here aborts the run, which libFuzzer reports).
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "rarm/config.h"
#include "rarm/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::optional<rarm::ModelConfig> config;
  try {
    config = rarm::ModelConfig::from_json(std::string(data, data + size));
  } catch (const rarm::Error&) {
    return 0;  // rejected: the expected outcome for most inputs
  }
  rarm::ModelConfig::from_json(config->to_json());
  return 0;
}
