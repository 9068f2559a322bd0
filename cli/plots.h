// SPDX-License-Identifier: Apache-2.0
// PNG figures of a reward run, drawn with OpenCV: a progress/reward chart and score heatmaps.
// Each function throws rarm::Error(kIo) naming the path when the image cannot be written.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace rarm::cli {

/// Progress p_t (left axis, 0..1) and the cumulative reward (right axis) at every frame of a rollout.
void write_progress_plot(const std::string& path, const std::vector<float>& progress,
                         const std::vector<double>& cumulative_reward, const std::string& title);

/// A row-major matrix of scores to draw as a heatmap with a colour bar.
struct Heatmap {
  int rows = 0;
  int cols = 0;
  std::vector<float> values;
  std::string title;
  std::string row_label;
  std::string col_label;
  std::vector<int64_t> row_names;  ///< the tick label of each row; empty = the row index
};

/// One cell of a matched path drawn over a heatmap: confident matches and gated ones look different.
struct PathPoint {
  int row = 0;
  int col = 0;
  bool confident = false;
};

void write_heatmap(const std::string& path, const Heatmap& heatmap,
                   const std::vector<PathPoint>& matched_path = {});

/// One rollout's cumulative reward over its frames, drawn green for a success and red for a failure.
struct RewardCurve {
  std::vector<float> cumulative_reward;
  bool success = false;
};

/// Every curve on one chart, like the paper's success-versus-failure figure.
void write_reward_curves(const std::string& path, const std::vector<RewardCurve>& curves,
                         const std::string& title);

}  // namespace rarm::cli
