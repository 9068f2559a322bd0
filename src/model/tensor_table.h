// SPDX-License-Identifier: Apache-2.0
// The declarative list of every checkpoint tensor for a config: the single source of truth for names
// and shapes on the C++ side (tools/rarm_ref/tensor_table.py is its Python twin).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rarm/config.h"

namespace rarm {

struct TensorSpec {
  std::string name;
  std::vector<int64_t> shape;
  bool required = true;  ///< optional tensors (DINOv3's mask token) may be absent
};

/// Every tensor a checkpoint of `config` holds, in the exporter's order.
std::vector<TensorSpec> tensor_table(const ModelConfig& config);

}  // namespace rarm
