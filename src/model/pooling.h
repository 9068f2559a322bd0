// SPDX-License-Identifier: Apache-2.0
// Spatial pooling of the patch grid (model.md §2.3), PyTorch adaptive_avg_pool2d semantics.
#pragma once

#include "model/layers.h"

namespace rarm {

/// patch tokens [grid·grid, D] (row-major grid) → [G², D]; cell i covers rows
/// floor(i·grid/G) … ceil((i+1)·grid/G) − 1, and the same for columns, so cells overlap when G ∤ grid.
Mat adaptive_avg_pool(const Mat& patch_tokens, int grid, int pooled_grid);
/// The same into `out` (resized to [G², D]; no allocation when it has that size already).
void adaptive_avg_pool(const Eigen::Ref<const Mat, 0, Eigen::OuterStride<>>& patch_tokens, int grid,
                       int pooled_grid, Mat& out);

}  // namespace rarm
