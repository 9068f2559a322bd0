// SPDX-License-Identifier: Apache-2.0
// Google Benchmark micro-benchmarks of every kernel, for every kernel set this CPU runs, at the shapes
// the models use (rarm-tiny's encoder and comparator, ViT-S/16's encoder). Counters give GFLOP/s where a
// kernel has a FLOP count.
//
//   build/bench/kernel_bench [--benchmark_filter=gemm] [--benchmark_min_time=0.2]
#include <benchmark/benchmark.h>

#include <random>
#include <string>
#include <vector>

#include "kernels/kernel_set.h"

namespace rarm::kernels {
namespace {

std::vector<float> random_values(size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> dist(0.0f, 1.0f);
  std::vector<float> v(n);
  for (float& x : v) x = dist(rng);
  return v;
}

void set_flops(benchmark::State& state, double flops_per_call) {
  state.counters["GFLOP/s"] = benchmark::Counter(flops_per_call * 1e-9 * static_cast<double>(state.iterations()),
                                                 benchmark::Counter::kIsRate);
}

struct GemmShape {
  const char* name;
  int64_t m, n, k;
};

// Row counts are those of one 32-row task of linear(); n and k those of real layers.
const GemmShape kGemmShapes[] = {{"tiny_qkv", 32, 192, 192},     {"tiny_mlp_up", 32, 768, 192},
                                 {"tiny_mlp_down", 32, 192, 768}, {"vits_mlp_up", 32, 1536, 384},
                                 {"comparator_down", 32, 64, 128}};

void gemm_packed(benchmark::State& state, const KernelSet* k, GemmShape s) {
  const auto a = random_values(s.m * s.k, 1), b = random_values(s.n * s.k, 2), bias = random_values(s.n, 3);
  std::vector<float> packed(static_cast<size_t>(packed_size(s.n, s.k))), c(s.m * s.n);
  pack_weights(s.n, s.k, b.data(), s.k, packed.data());
  for (auto _ : state) {
    k->gemm_packed(s.m, s.n, s.k, a.data(), s.k, packed.data(), bias.data(), c.data(), s.n);
    benchmark::DoNotOptimize(c.data());
  }
  set_flops(state, 2.0 * s.m * s.n * s.k);
}

void gemm_bf16(benchmark::State& state, const KernelSet* k, GemmShape s) {
  const auto a = random_values(s.m * s.k, 1), b = random_values(s.n * s.k, 2), bias = random_values(s.n, 3);
  std::vector<uint16_t> packed(static_cast<size_t>(packed_size_bf16(s.n, s.k)));
  std::vector<float> c(s.m * s.n);
  pack_weights_bf16(s.n, s.k, b.data(), s.k, packed.data());
  for (auto _ : state) {
    k->gemm_packed_bf16(s.m, s.n, s.k, a.data(), s.k, packed.data(), bias.data(), c.data(), s.n);
    benchmark::DoNotOptimize(c.data());
  }
  set_flops(state, 2.0 * s.m * s.n * s.k);
}

enum class KeyLayout { kAsIs, kPacked };

void attention(benchmark::State& state, const KernelSet* k, int64_t n_q, int64_t n_k, int64_t head_dim,
               KeyLayout layout) {
  const auto q = random_values(n_q * head_dim, 4), keys = random_values(n_k * head_dim, 5),
             values = random_values(n_k * head_dim, 6);
  std::vector<float> out(n_q * head_dim);
  AttentionArgs args;
  args.n_q = n_q;
  args.n_k = n_k;
  args.head_dim = head_dim;
  args.q = q.data();
  args.ldq = head_dim;
  args.k = keys.data();
  args.ldk = head_dim;
  args.v = values.data();
  args.ldv = head_dim;
  args.out = out.data();
  args.ldo = head_dim;
  args.scale = 0.125f;
  std::vector<float> packed(static_cast<size_t>(packed_size(n_k, head_dim)));
  pack_weights(n_k, head_dim, keys.data(), head_dim, packed.data());
  for (auto _ : state) {
    if (layout == KeyLayout::kPacked) {
      k->attention_packed_keys(args, packed.data());
    } else {
      k->attention(args);
    }
    benchmark::DoNotOptimize(out.data());
  }
  set_flops(state, 4.0 * n_q * n_k * head_dim);
}

// One comparator pair: every head's attention and the output projection folded into the values, in f32 or bf16.
void folded_attention(benchmark::State& state, const KernelSet* k, int64_t tokens, int64_t heads, int64_t head_dim,
                      bool bf16) {
  const int64_t dim = heads * head_dim, width = heads * tokens;
  const auto q = random_values(tokens * dim, 4), keys = random_values(tokens * dim, 5),
             folded = random_values(dim * width, 6), bias = random_values(dim, 7);
  std::vector<float> out(tokens * dim);
  FoldedAttentionArgs args;
  args.n_q = args.n_k = tokens;
  args.head_dim = head_dim;
  args.heads = heads;
  args.out_dim = dim;
  args.q = q.data();
  args.ldq = dim;
  args.bias = bias.data();
  args.out = out.data();
  args.ldo = dim;
  args.scale = 0.125f;
  std::vector<float> k32(static_cast<size_t>(heads * packed_size(tokens, head_dim))),
      f32(static_cast<size_t>(packed_size(dim, width)));
  std::vector<uint16_t> k16(static_cast<size_t>(heads * packed_size_bf16(tokens, head_dim))),
      f16(static_cast<size_t>(packed_size_bf16(dim, width)));
  for (int64_t h = 0; h < heads; ++h) {
    pack_weights(tokens, head_dim, keys.data() + h * head_dim, dim, k32.data() + h * packed_size(tokens, head_dim));
    pack_weights_bf16(tokens, head_dim, keys.data() + h * head_dim, dim,
                      k16.data() + h * packed_size_bf16(tokens, head_dim));
  }
  pack_weights(dim, width, folded.data(), width, f32.data());
  pack_weights_bf16(dim, width, folded.data(), width, f16.data());
  for (auto _ : state) {
    if (bf16) {
      k->folded_attention_bf16(args, k16.data(), f16.data());
    } else {
      k->folded_attention(args, k32.data(), f32.data());
    }
    benchmark::DoNotOptimize(out.data());
  }
  set_flops(state, 2.0 * tokens * width * (head_dim + dim));
}

void layer_norm(benchmark::State& state, const KernelSet* k, int64_t rows, int64_t cols) {
  auto x = random_values(rows * cols, 7);
  const auto gamma = random_values(cols, 8), beta = random_values(cols, 9);
  for (auto _ : state) {
    k->layer_norm(rows, cols, x.data(), cols, gamma.data(), beta.data(), 1e-6f, x.data(), cols);
    benchmark::DoNotOptimize(x.data());
  }
}

void gelu(benchmark::State& state, const KernelSet* k, int64_t n) {
  auto x = random_values(n, 10);
  for (auto _ : state) {
    k->gelu(n, x.data());
    benchmark::DoNotOptimize(x.data());
  }
}

void rope(benchmark::State& state, const KernelSet* k, int64_t rows, int heads, int head_dim) {
  auto x = random_values(rows * heads * head_dim, 11);
  const auto cos = random_values(rows * head_dim, 12), sin = random_values(rows * head_dim, 13);
  for (auto _ : state) {
    k->rope(rows, heads, head_dim, x.data(), heads * head_dim, cos.data(), sin.data(), head_dim);
    benchmark::DoNotOptimize(x.data());
  }
}

void register_all() {
  for (const KernelSet* k : supported()) {
    const std::string set = k->name;
    for (const GemmShape& s : kGemmShapes) {
      benchmark::RegisterBenchmark(("gemm_packed/" + set + "/" + s.name).c_str(), gemm_packed, k, s);
      if (k->gemm_packed_bf16) {
        benchmark::RegisterBenchmark(("gemm_bf16/" + set + "/" + s.name).c_str(), gemm_bf16, k, s);
      }
    }
    // rarm-tiny's encoder (69 tokens, head 64), ViT-S/16 (201), ViT-B/16@384 (581), one comparator pair (80),
    // with keys as they are (online softmax over key tiles) and packed (both products on the GEMM kernel).
    const struct {
      const char* name;
      int64_t tokens;
    } attention_shapes[] = {{"tiny_encoder", 69}, {"vits_encoder", 201}, {"vitb384_encoder", 581},
                            {"comparator_pair", 80}};
    for (const auto& a : attention_shapes) {
      benchmark::RegisterBenchmark(("attention/" + set + "/" + a.name).c_str(), attention, k, a.tokens, a.tokens,
                                   64, KeyLayout::kAsIs);
      benchmark::RegisterBenchmark(("attention_packed_keys/" + set + "/" + a.name).c_str(), attention, k, a.tokens,
                                   a.tokens, 64, KeyLayout::kPacked);
    }
    // rarm-tiny's comparator pair: 80 tokens, 2 heads of 64, its output projection folded in.
    benchmark::RegisterBenchmark(("folded_attention/" + set + "/tiny_pair").c_str(), folded_attention, k, 80, 2, 64,
                                 false);
    if (k->folded_attention_bf16) {
      benchmark::RegisterBenchmark(("folded_attention_bf16/" + set + "/tiny_pair").c_str(), folded_attention, k, 80,
                                   2, 64, true);
    }
    benchmark::RegisterBenchmark(("layer_norm/" + set + "/69x192").c_str(), layer_norm, k, 69, 192);
    benchmark::RegisterBenchmark(("gelu/" + set + "/69x768").c_str(), gelu, k, 69 * 768);
    benchmark::RegisterBenchmark(("rope/" + set + "/64x3x64").c_str(), rope, k, 64, 3, 64);
  }
}

}  // namespace
}  // namespace rarm::kernels

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  rarm::kernels::register_all();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
