// SPDX-License-Identifier: Apache-2.0
// encoder_latency: milliseconds per frame of Model::encode_frame (preprocess, ViT, pooling) for the
// standard encoder shapes with synthetic weights, on 1..N threads. Median of --runs after a warm-up.
//
//   build/bench/encoder_latency [--shapes vits16,rarm-tiny,vitb16-384] [--threads 1,2] [--runs 15]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "model/synthetic_checkpoint.h"
#include "rarm/error.h"
#include "rarm/model.h"

namespace {

struct Shape {
  const char* name;
  int image_size, dim, layers, heads, mlp_dim;
};

// DINOv3 ViT-S/16 at 224, the project's CPU-sized model, and the paper's ViT-B/16 at 384.
const Shape kShapes[] = {{"vits16", 224, 384, 12, 6, 1536},
                         {"rarm-tiny", 128, 192, 6, 3, 768},
                         {"vitb16-384", 384, 768, 12, 12, 3072}};

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');) out.push_back(item);
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> shapes = {"vits16"};
  std::vector<std::string> threads = {"1", "2"};
  int runs = 15;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--shapes")) shapes = split(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--threads")) threads = split(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--runs")) runs = std::max(1, std::atoi(argv[i + 1]));
    else {
      std::fprintf(stderr, "unknown option %s\n", argv[i]);
      return 2;
    }
  }
  try {
    std::printf("| shape | image | threads | ms/frame (median of %d) | min |\n|---|---|---|---|---|\n", runs);
    for (const std::string& wanted : shapes) {
      const Shape* shape = nullptr;
      for (const Shape& s : kShapes) {
        if (wanted == s.name) shape = &s;
      }
      if (!shape) {
        std::fprintf(stderr, "unknown shape %s\n", wanted.c_str());
        return 2;
      }
      rarm::ModelConfig config;
      config.image_size = shape->image_size;
      config.patch_size = 16;
      config.encoder_dim = shape->dim;
      config.encoder_layers = shape->layers;
      config.encoder_heads = shape->heads;
      config.encoder_mlp_dim = shape->mlp_dim;
      const std::string path =
          (std::filesystem::temp_directory_path() / ("rarm_bench_" + wanted + ".safetensors")).string();
      rarm::write_synthetic_checkpoint(path, config, 1);
      const auto model = rarm::Model::load(path);
      std::filesystem::remove(path);

      // A 480×640 camera frame, resized by the preprocessing like a real one.
      std::vector<uint8_t> pixels(480 * 640 * 3);
      for (size_t p = 0; p < pixels.size(); ++p) pixels[p] = static_cast<uint8_t>((p * 2654435761u) >> 24);
      const rarm::FrameView frame{pixels.data(), 640, 480, 0, rarm::PixelFormat::kRGB};
      for (const std::string& t : threads) {
        rarm::ThreadPool pool(std::stoi(t));
        for (int w = 0; w < 2; ++w) model->encode_frame(frame, pool);
        std::vector<double> ms;
        for (int r = 0; r < runs; ++r) {
          const auto start = std::chrono::steady_clock::now();
          model->encode_frame(frame, pool);
          ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                           .count());
        }
        std::printf("| %s | %d | %s | %.2f | %.2f |\n", shape->name, shape->image_size, t.c_str(),
                    median(ms), *std::min_element(ms.begin(), ms.end()));
        std::fflush(stdout);
      }
    }
  } catch (const rarm::Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
