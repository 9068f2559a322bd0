// SPDX-License-Identifier: Apache-2.0
// Loads a checkpoint, encodes two clips of a synthetic moving-bar video and compares them.
//   rarm_consumer MODEL.safetensors
#include <cstdio>
#include <vector>

#include <rarm/error.h>
#include <rarm/model.h>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s MODEL.safetensors\n", argv[0]);
    return 2;
  }
  try {
    const auto model = rarm::Model::load(argv[1]);
    const rarm::ModelConfig& c = model->config();
    std::printf("%s: %lld parameters, %dx%d input, clips of %d frames\n", argv[1],
                static_cast<long long>(model->parameter_count()), c.image_size, c.image_size,
                c.clip_length);
    rarm::ThreadPool pool(2);
    const int width = 96, height = 64, frames = c.clip_length + 1;
    std::vector<std::vector<float>> pooled;
    for (int t = 0; t < frames; ++t) {
      std::vector<uint8_t> rgb(width * height * 3, 30);
      for (int y = 0; y < height; ++y) {
        for (int x = t * 8; x < t * 8 + 12 && x < width; ++x) rgb[(y * width + x) * 3] = 220;
      }
      pooled.push_back(model->encode_frame({rgb.data(), width, height, 0, rarm::PixelFormat::kRGB}, pool));
    }
    const std::vector<std::vector<float>> first(pooled.begin(), pooled.end() - 1);
    const std::vector<std::vector<float>> second(pooled.begin() + 1, pooled.end());
    const std::vector<float> x = model->encode_clip(second, pool), y = model->encode_clip(first, pool);
    std::printf("g(later clip, earlier clip) = %.6f\ng(earlier clip, itself) = %.6f\n",
                model->compare(x, y, pool), model->compare(y, y, pool));
  } catch (const rarm::Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
