// SPDX-License-Identifier: Apache-2.0
// The compute kernels behind every layer, one set per instruction set. src/kernels/isa_kernels.cpp is
// compiled once per set (generic, AVX2+FMA, AVX-512) and the best set the CPU runs is chosen at run time,
// so one binary runs on any x86-64 CPU and uses AVX-512 where it exists. All matrices are row-major f32
// with explicit leading dimensions (elements between rows); pointers need no alignment.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace rarm::kernels {

/// One head of one sequence: out = softmax(q·kᵀ·scale)·v, q [n_q, head_dim], k and v [n_k, head_dim].
struct AttentionArgs {
  int64_t n_q = 0, n_k = 0, head_dim = 0;
  const float* q = nullptr;
  int64_t ldq = 0;
  const float* k = nullptr;
  int64_t ldk = 0;
  const float* v = nullptr;
  int64_t ldv = 0;
  float* out = nullptr;
  int64_t ldo = 0;
  float scale = 1.0f;
};

/// Multi-head attention with its output projection folded into the values (the comparator's form):
/// out = bias + Σ_h softmax(q_h·k_hᵀ·scale)·(v_h·W_hᵀ), where q_h are columns [h·head_dim, (h+1)·head_dim) of
/// q [n_q, heads·head_dim] and W_h the same columns of the projection W [out_dim, heads·head_dim]. The folded
/// values F = [v_0·W_0ᵀ | … ] side by side form one [out_dim, heads·n_k] weight, so the sum over heads and keys
/// is a single GEMM over every head's probabilities laid side by side.
struct FoldedAttentionArgs {
  int64_t n_q = 0, n_k = 0, head_dim = 0, heads = 0, out_dim = 0;
  const float* q = nullptr;
  int64_t ldq = 0;
  const float* bias = nullptr;  ///< [out_dim] or null
  float* out = nullptr;
  int64_t ldo = 0;
  float scale = 1.0f;
};

/// Output columns per panel of a packed weight (pack_weights): the same for every kernel set.
constexpr int64_t kPanelWidth = 16;

/// Floats `pack_weights` writes for an [n, k] weight.
inline int64_t packed_size(int64_t n, int64_t k) { return (n + kPanelWidth - 1) / kPanelWidth * kPanelWidth * k; }
/// Reorders a weight w [n, k] (row = output) into panels of kPanelWidth outputs, each stored k-major
/// (panel p, input q: the 16 values w[16p .. 16p+15, q], zero past n), so a GEMM streams it contiguously.
void pack_weights(int64_t n, int64_t k, const float* w, int64_t ldw, float* packed);

/// Rounds to the nearest bfloat16 (ties to even) and returns its bits; NaN stays NaN.
inline uint16_t to_bf16(float x) {
  uint32_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  if ((bits & 0x7fffffffu) > 0x7f800000u) return static_cast<uint16_t>((bits >> 16) | 0x40u);  // quiet NaN
  bits += 0x7fffu + ((bits >> 16) & 1u);
  return static_cast<uint16_t>(bits >> 16);
}
/// uint16_t values `pack_weights_bf16` writes for an [n, k] weight.
inline int64_t packed_size_bf16(int64_t n, int64_t k) {
  return (n + kPanelWidth - 1) / kPanelWidth * kPanelWidth * ((k + 1) / 2 * 2);
}
/// pack_weights in bfloat16 for AVX512-BF16's pairwise dot product: panel p, input pair q holds, for each of
/// its 16 outputs o, bf16(w[o, 2q]) then bf16(w[o, 2q + 1]) (zero past n and k).
void pack_weights_bf16(int64_t n, int64_t k, const float* w, int64_t ldw, uint16_t* packed);

/// Largest head dimension the fused attention accepts (its accumulator tile lives on the stack).
constexpr int64_t kMaxHeadDim = 256;
/// Most keys attention_packed_keys takes (its 16-row score tile, 64 KiB, lives on the stack).
constexpr int64_t kMaxPackedKeys = 1024;

/// Most heads·n_k folded_attention takes (one row of its probability tile, 64 KiB, lives on the stack).
constexpr int64_t kMaxFoldedWidth = 16384;

struct KernelSet {
  const char* name;  ///< "generic", "avx2", "avx512", "avx512bf16"
  /// c = a·wᵀ (+ bias per column when not null) with w [n, k] packed by pack_weights; a [m, k], c [m, n].
  void (*gemm_packed)(int64_t m, int64_t n, int64_t k, const float* a, int64_t lda, const float* packed,
                      const float* bias, float* c, int64_t ldc);
  /// gemm_packed with bfloat16 operands and f32 accumulation: a is rounded to bf16 on the fly, w packed by
  /// pack_weights_bf16. Null in sets without AVX512-BF16.
  void (*gemm_packed_bf16)(int64_t m, int64_t n, int64_t k, const float* a, int64_t lda,
                           const uint16_t* packed, const float* bias, float* c, int64_t ldc);
  /// Row-wise LayerNorm with biased variance; out may equal x (same leading dimension).
  void (*layer_norm)(int64_t rows, int64_t cols, const float* x, int64_t ldx, const float* gamma,
                     const float* beta, float eps, float* out, int64_t ldo);
  /// Exact (erf) GELU of n contiguous values, in place.
  void (*gelu)(int64_t n, float* x);
  /// x[r, :] += y[r, :] ⊙ scale (scale may be null: plain sum), rows × cols.
  void (*add_scaled)(int64_t rows, int64_t cols, float* x, int64_t ldx, const float* y, int64_t ldy,
                     const float* scale);
  /// Rotate-half RoPE on every head of `rows` rows, in place; cos/sin rows [rows, head_dim].
  void (*rope)(int64_t rows, int heads, int head_dim, float* x, int64_t ldx, const float* cos,
               const float* sin, int64_t ld_table);
  /// Fused attention over key tiles with an online softmax: no score tile larger than a few KiB.
  void (*attention)(const AttentionArgs& args);
  /// `attention` with the keys given packed by pack_weights as an [n_k, head_dim] weight (args.k unused).
  /// Needs n_k ≤ kMaxPackedKeys and head_dim a multiple of kPanelWidth.
  void (*attention_packed_keys)(const AttentionArgs& args, const float* k_packed);
  /// FoldedAttentionArgs' product: each head's keys packed by pack_weights as an [n_k, head_dim] weight, one
  /// head after another (packed_size(n_k, head_dim) floats each), and the folded values F packed by
  /// pack_weights as an [out_dim, heads·n_k] weight. Needs heads·n_k ≤ kMaxFoldedWidth.
  void (*folded_attention)(const FoldedAttentionArgs& args, const float* k_packed, const float* f_packed);
  /// folded_attention on the bf16 GEMM (f32 softmax and accumulation): keys and F packed by pack_weights_bf16
  /// the same way. Null in sets without AVX512-BF16.
  void (*folded_attention_bf16)(const FoldedAttentionArgs& args, const uint16_t* k_packed, const uint16_t* f_packed);
  /// Peak f32 multiply-add rate of one core in GFLOP/s, measured by a register-only FMA loop.
  double (*measure_peak_gflops)(double seconds);
};

/// The set every layer uses: $RARM_ISA (generic, avx2, avx512) when set, else the best this CPU runs.
/// Throws rarm::Error(kArgument) when $RARM_ISA names a set that is unknown or that this CPU cannot run.
const KernelSet& active();
/// Every compiled set this CPU can run, slowest first.
std::vector<const KernelSet*> supported();

}  // namespace rarm::kernels
