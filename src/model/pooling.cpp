// SPDX-License-Identifier: Apache-2.0
#include "model/pooling.h"

namespace rarm {

void adaptive_avg_pool(const Eigen::Ref<const Mat, 0, Eigen::OuterStride<>>& x, int grid, int G, Mat& out) {
  out.setZero(G * G, x.cols());
  auto begin = [&](int i) { return (i * grid) / G; };
  auto end = [&](int i) { return ((i + 1) * grid + G - 1) / G; };
  for (int cy = 0; cy < G; ++cy) {
    for (int cx = 0; cx < G; ++cx) {
      auto cell = out.row(cy * G + cx);
      for (int y = begin(cy); y < end(cy); ++y) {
        for (int xx = begin(cx); xx < end(cx); ++xx) cell += x.row(y * grid + xx);
      }
      cell /= static_cast<float>((end(cy) - begin(cy)) * (end(cx) - begin(cx)));
    }
  }
}

Mat adaptive_avg_pool(const Mat& x, int grid, int G) {
  Mat out;
  adaptive_avg_pool(x, grid, G, out);
  return out;
}

}  // namespace rarm
