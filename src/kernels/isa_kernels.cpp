// SPDX-License-Identifier: Apache-2.0
// The kernels of kernel_set.h, written once and compiled once per instruction set. CMake compiles this
// file with -DRARM_ISA_NS=<set> and that set's -m flags. Eigen is header-only, so its templates would be
// instantiated here with AVX-512 code under the same symbol names as in the baseline build, and the
// linker could hand an AVX-512 copy to a CPU without it: renaming Eigen's namespace per set (the #define
// below) gives every copy a name of its own. tests/check_isa_symbols.cmake checks that nothing else leaks.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>

#if defined(__SSE2__)
#include <immintrin.h>
#elif defined(__ARM_NEON)
#include <arm_neon.h>
#endif

#define Eigen RARM_EIGEN_NS
#include <Eigen/Core>
#include <unsupported/Eigen/SpecialFunctions>

#include "kernels/kernel_set.h"

#ifndef RARM_ISA_NS
#error "compile with -DRARM_ISA_NS=<instruction set name>"
#endif
#define RARM_STRINGIFY2(x) #x
#define RARM_STRINGIFY(x) RARM_STRINGIFY2(x)

namespace rarm::kernels::RARM_ISA_NS {
namespace {

using Mat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Strided = Eigen::OuterStride<>;
using ConstView = Eigen::Map<const Mat, Eigen::Unaligned, Strided>;
using View = Eigen::Map<Mat, Eigen::Unaligned, Strided>;
using ConstRow = Eigen::Map<const Eigen::Array<float, 1, Eigen::Dynamic>>;
using Row = Eigen::Map<Eigen::Array<float, 1, Eigen::Dynamic>>;

// Independent accumulators: enough to cover the FMA latency times the number of FMA ports.
constexpr int kChains = 12;

#if defined(__AVX512F__)
using Vec = __m512;
constexpr int kLanes = 16, kFlopsPerLaneOp = 2;
inline Vec splat(float v) { return _mm512_set1_ps(v); }
inline Vec madd(Vec a, Vec b, Vec c) { return _mm512_fmadd_ps(a, b, c); }
inline float first_lane(Vec v) { return _mm512_cvtss_f32(v); }
inline Vec load(const float* p) { return _mm512_loadu_ps(p); }
inline void store(float* p, Vec v) { _mm512_storeu_ps(p, v); }
inline Vec add(Vec a, Vec b) { return _mm512_add_ps(a, b); }
#elif defined(__FMA__)
using Vec = __m256;
constexpr int kLanes = 8, kFlopsPerLaneOp = 2;
inline Vec splat(float v) { return _mm256_set1_ps(v); }
inline Vec madd(Vec a, Vec b, Vec c) { return _mm256_fmadd_ps(a, b, c); }
inline float first_lane(Vec v) { return _mm256_cvtss_f32(v); }
inline Vec load(const float* p) { return _mm256_loadu_ps(p); }
inline void store(float* p, Vec v) { _mm256_storeu_ps(p, v); }
inline Vec add(Vec a, Vec b) { return _mm256_add_ps(a, b); }
#elif defined(__SSE2__)
using Vec = __m128;
constexpr int kLanes = 4, kFlopsPerLaneOp = 2;  // one multiply and one add
inline Vec splat(float v) { return _mm_set1_ps(v); }
inline Vec madd(Vec a, Vec b, Vec c) { return _mm_add_ps(_mm_mul_ps(a, b), c); }
inline float first_lane(Vec v) { return _mm_cvtss_f32(v); }
inline Vec load(const float* p) { return _mm_loadu_ps(p); }
inline void store(float* p, Vec v) { _mm_storeu_ps(p, v); }
inline Vec add(Vec a, Vec b) { return _mm_add_ps(a, b); }
#elif defined(__ARM_NEON)
using Vec = float32x4_t;
constexpr int kLanes = 4, kFlopsPerLaneOp = 2;
inline Vec splat(float v) { return vdupq_n_f32(v); }
inline Vec madd(Vec a, Vec b, Vec c) { return vfmaq_f32(c, a, b); }
inline float first_lane(Vec v) { return vgetq_lane_f32(v, 0); }
inline Vec load(const float* p) { return vld1q_f32(p); }
inline void store(float* p, Vec v) { vst1q_f32(p, v); }
inline Vec add(Vec a, Vec b) { return vaddq_f32(a, b); }
#else
using Vec = float;
constexpr int kLanes = 1, kFlopsPerLaneOp = 2;
inline Vec splat(float v) { return v; }
inline Vec madd(Vec a, Vec b, Vec c) { return a * b + c; }
inline float first_lane(Vec v) { return v; }
inline Vec load(const float* p) { return *p; }
inline void store(float* p, Vec v) { *p = v; }
inline Vec add(Vec a, Vec b) { return a + b; }
#endif


// The packed GEMM's micro-kernel: kRows rows of a × kTilePanels 16-wide panels of w in vector
// accumulators (12 on the 16-register sets, 24 of AVX-512's 32), w streamed contiguously, each value of a
// broadcast once for every panel of the tile.
constexpr int kPanelVecs = static_cast<int>(kPanelWidth) / kLanes;
constexpr int kRows = kPanelVecs >= 12 ? 1 : 12 / kPanelVecs;
constexpr int kTilePanels = kLanes == 16 ? 2 : 1;

// Writes one row of one panel of a finished tile (kPanelVecs accumulators) to out: plus bias, or added to
// what out holds. Full panels go straight from the registers; a partial one (cols < 16) through the stack.
inline void write_row(const Vec* acc, const float* bias, int64_t cols, bool accumulate, float* out) {
  if (cols == kPanelWidth) {
    for (int v = 0; v < kPanelVecs; ++v) {
      Vec x = acc[v];
      if (accumulate) {
        x = add(x, load(out + v * kLanes));
      } else if (bias) {
        x = add(x, load(bias + v * kLanes));
      }
      store(out + v * kLanes, x);
    }
    return;
  }
  alignas(64) float tile[kPanelWidth];
  for (int v = 0; v < kPanelVecs; ++v) store(tile + v * kLanes, acc[v]);
  for (int64_t l = 0; l < cols; ++l) out[l] = accumulate ? out[l] + tile[l] : (bias ? tile[l] + bias[l] : tile[l]);
}

// Where the values of b's panels lie: panel p, input q at b + p·panel_step + q·k_step (16 floats each).
struct PanelLayout {
  int64_t panel_step, k_step;
};

template <int Rows, int Panels>
void panel_tile(int64_t k, const float* a, int64_t lda, const float* panels, PanelLayout layout,
                const float* bias, int64_t n_left, float* c, int64_t ldc) {
  Vec acc[Rows][Panels * kPanelVecs];
  for (int r = 0; r < Rows; ++r) {
    for (int v = 0; v < Panels * kPanelVecs; ++v) acc[r][v] = splat(0.0f);
  }
  for (int64_t q = 0; q < k; ++q) {
    Vec w[Panels * kPanelVecs];
    for (int p = 0; p < Panels; ++p) {
      for (int v = 0; v < kPanelVecs; ++v) {
        w[p * kPanelVecs + v] = load(panels + p * layout.panel_step + q * layout.k_step + v * kLanes);
      }
    }
    for (int r = 0; r < Rows; ++r) {
      const Vec x = splat(a[r * lda + q]);
      for (int v = 0; v < Panels * kPanelVecs; ++v) acc[r][v] = madd(x, w[v], acc[r][v]);
    }
  }
  for (int p = 0; p < Panels; ++p) {
    const int64_t col = p * kPanelWidth;
    for (int r = 0; r < Rows; ++r) {
      write_row(&acc[r][p * kPanelVecs], bias ? bias + col : nullptr, std::min(kPanelWidth, n_left - col), false,
                c + r * ldc + col);
    }
  }
}

template <int Rows, int Panels>
void panel_rows(int64_t m, int64_t k, const float* a, int64_t lda, const float* panels, PanelLayout layout,
                const float* bias, int64_t n_left, float* c, int64_t ldc) {
  int64_t i = 0;
  for (; i + Rows <= m; i += Rows) {
    panel_tile<Rows, Panels>(k, a + i * lda, lda, panels, layout, bias, n_left, c + i * ldc, ldc);
  }
  if constexpr (Rows > 1) {
    if (i < m) {
      panel_rows<Rows - 1, Panels>(m - i, k, a + i * lda, lda, panels, layout, bias, n_left, c + i * ldc, ldc);
    }
  }
}

// c = a·bᵀ for b given as 16-column panels (every panel readable in full, even past n).
void gemm_panels(int64_t m, int64_t n, int64_t k, const float* a, int64_t lda, const float* b, PanelLayout layout,
                 const float* bias, float* c, int64_t ldc) {
  // Panel-outer: a tile's panels (16 × k floats each) stay in L1 while every row of a passes them.
  const int64_t panels = (n + kPanelWidth - 1) / kPanelWidth;
  for (int64_t p = 0; p < panels; p += kTilePanels) {
    const int64_t col = p * kPanelWidth;
    const float* w = b + p * layout.panel_step;
    const float* bias_here = bias ? bias + col : nullptr;
    if (p + kTilePanels <= panels) {
      panel_rows<kRows, kTilePanels>(m, k, a, lda, w, layout, bias_here, n - col, c + col, ldc);
    } else {
      panel_rows<kRows, 1>(m, k, a, lda, w, layout, bias_here, n - col, c + col, ldc);
    }
  }
}

void gemm_packed(int64_t m, int64_t n, int64_t k, const float* a, int64_t lda, const float* packed,
                 const float* bias, float* c, int64_t ldc) {
  gemm_panels(m, n, k, a, lda, packed, PanelLayout{kPanelWidth * k, kPanelWidth}, bias, c, ldc);
}

#if defined(__AVX512BF16__)
// The bf16 GEMM: like gemm_packed, with each 32-bit lane of a vpdpbf16ps step adding the products of one
// input pair, so a step does twice the work of an f32 FMA. Rows of a are rounded to bf16 pairs in
// chunks small enough for the stack; the output accumulates across chunks.
constexpr int kBf16Rows = 12;
constexpr int64_t kPairChunk = 512;

inline uint32_t bf16_pair(float lo, float hi) {
  return static_cast<uint32_t>(to_bf16(lo)) | static_cast<uint32_t>(to_bf16(hi)) << 16;
}

template <int Rows, int Panels>
void bf16_tile(int64_t pairs, int64_t k_pairs, const uint32_t* a, const uint16_t* panels, const float* bias,
               int64_t n_left, bool accumulate, float* c, int64_t ldc) {
  __m512 acc[Rows][Panels];
  for (int r = 0; r < Rows; ++r) {
    for (int p = 0; p < Panels; ++p) acc[r][p] = _mm512_setzero_ps();
  }
  for (int64_t q = 0; q < pairs; ++q) {
    __m512bh w[Panels];
    for (int p = 0; p < Panels; ++p) {
      w[p] = reinterpret_cast<__m512bh>(_mm512_loadu_si512(panels + (p * k_pairs + q) * 2 * kPanelWidth));
    }
    for (int r = 0; r < Rows; ++r) {
      const __m512bh x = reinterpret_cast<__m512bh>(_mm512_set1_epi32(static_cast<int>(a[r * kPairChunk + q])));
      for (int p = 0; p < Panels; ++p) acc[r][p] = _mm512_dpbf16_ps(acc[r][p], x, w[p]);
    }
  }
  for (int p = 0; p < Panels; ++p) {
    const int64_t col = p * kPanelWidth;
    for (int r = 0; r < Rows; ++r) {
      write_row(&acc[r][p], bias ? bias + col : nullptr, std::min(kPanelWidth, n_left - col), accumulate,
                c + r * ldc + col);
    }
  }
}

template <int Rows, int Panels>
void bf16_tile_rows(int rows, int64_t pairs, int64_t k_pairs, const uint32_t* a, const uint16_t* panels,
                    const float* bias, int64_t n_left, bool accumulate, float* c, int64_t ldc) {
  if constexpr (Rows > 1) {
    if (rows < Rows) {
      return bf16_tile_rows<Rows - 1, Panels>(rows, pairs, k_pairs, a, panels, bias, n_left, accumulate, c, ldc);
    }
  }
  bf16_tile<Rows, Panels>(pairs, k_pairs, a, panels, bias, n_left, accumulate, c, ldc);
}

void gemm_packed_bf16(int64_t m, int64_t n, int64_t k, const float* a, int64_t lda, const uint16_t* packed,
                      const float* bias, float* c, int64_t ldc) {
  const int64_t pairs = (k + 1) / 2, panels = (n + kPanelWidth - 1) / kPanelWidth;
  alignas(64) uint32_t a16[kBf16Rows * kPairChunk];
  for (int64_t i0 = 0; i0 < m; i0 += kBf16Rows) {
    const int rows = static_cast<int>(std::min<int64_t>(kBf16Rows, m - i0));
    for (int64_t q0 = 0; q0 < pairs; q0 += kPairChunk) {
      const int64_t chunk = std::min(kPairChunk, pairs - q0);
      for (int r = 0; r < rows; ++r) {
        const float* row = a + (i0 + r) * lda;
        uint32_t* dst = a16 + r * kPairChunk;
        int64_t q = 0;
        // 32 floats → 16 pairs at once; in element order the bf16 results are exactly the pair layout.
        for (; q + 16 <= chunk && 2 * (q0 + q) + 32 <= k; q += 16) {
          const float* src = row + 2 * (q0 + q);
          _mm512_storeu_si512(dst + q, reinterpret_cast<__m512i>(
                                           _mm512_cvtne2ps_pbh(_mm512_loadu_ps(src + 16), _mm512_loadu_ps(src))));
        }
        for (; q < chunk; ++q) {
          const int64_t col = 2 * (q0 + q);
          dst[q] = bf16_pair(row[col], col + 1 < k ? row[col + 1] : 0.0f);
        }
      }
      for (int64_t p = 0; p < panels; p += 2) {
        const int64_t col = p * kPanelWidth;
        const uint16_t* w = packed + (p * pairs + q0) * 2 * kPanelWidth;
        const float* b = bias ? bias + col : nullptr;
        if (p + 2 <= panels) {
          bf16_tile_rows<kBf16Rows, 2>(rows, chunk, pairs, a16, w, b, n - col, q0 > 0, c + i0 * ldc + col, ldc);
        } else {
          bf16_tile_rows<kBf16Rows, 1>(rows, chunk, pairs, a16, w, b, n - col, q0 > 0, c + i0 * ldc + col, ldc);
        }
      }
    }
  }
}
#else
constexpr auto gemm_packed_bf16 = nullptr;
#endif


// Σ term(x[i]) in an order fixed by n alone. Eigen's own reductions start at the first aligned element,
// so their rounding would change with where the allocator put the row.
template <typename Term>
float ordered_sum(const float* x, int64_t n, Term term) {
  using Block = Eigen::Array<float, 16, 1>;
  Block acc = Block::Zero();
  int64_t i = 0;
  for (; i + 16 <= n; i += 16) acc += term(Eigen::Map<const Block>(x + i));
  float total = acc.sum();
  for (; i < n; ++i) total += term(Eigen::Array<float, 1, 1>::Constant(x[i]))(0);
  return total;
}

void layer_norm(int64_t rows, int64_t cols, const float* x, int64_t ldx, const float* gamma,
                const float* beta, float eps, float* out, int64_t ldo) {
  const ConstRow g(gamma, cols), b(beta, cols);
  const float inv_n = 1.0f / static_cast<float>(cols);
  for (int64_t r = 0; r < rows; ++r) {
    const ConstRow in(x + r * ldx, cols);
    const float mean = ordered_sum(in.data(), cols, [](const auto& v) { return v; }) * inv_n;
    const float var =
        ordered_sum(in.data(), cols, [mean](const auto& v) { return (v - mean).square(); }) * inv_n;
    const float inv_std = 1.0f / std::sqrt(var + eps);
    Row(out + r * ldo, cols) = (in - mean) * inv_std * g + b;
  }
}

void gelu(int64_t n, float* x) {
  constexpr float kInvSqrt2 = 0.70710678118654752f;
  Row v(x, n);
  v = 0.5f * v * (1.0f + (v * kInvSqrt2).erf());
}

void add_scaled(int64_t rows, int64_t cols, float* x, int64_t ldx, const float* y, int64_t ldy,
                const float* scale) {
  for (int64_t r = 0; r < rows; ++r) {
    Row dst(x + r * ldx, cols);
    const ConstRow src(y + r * ldy, cols);
    if (scale) {
      dst += src * ConstRow(scale, cols);
    } else {
      dst += src;
    }
  }
}

void rope(int64_t rows, int heads, int head_dim, float* x, int64_t ldx, const float* cos,
          const float* sin, int64_t ld_table) {
  const int half = head_dim / 2;
  for (int64_t r = 0; r < rows; ++r) {
    const float* cs = cos + r * ld_table;
    const float* sn = sin + r * ld_table;
    for (int h = 0; h < heads; ++h) {
      float* v = x + r * ldx + static_cast<int64_t>(h) * head_dim;
      for (int d = 0; d < half; ++d) {
        const float first = v[d], second = v[d + half];
        v[d] = first * cs[d] - second * sn[d];
        v[d + half] = second * cs[d + half] + first * sn[d + half];
      }
    }
  }
}

// Query rows and keys per tile of the fused attention: a 16×256 score tile is 16 KiB, inside L1.
constexpr int64_t kQueryTile = 16;
constexpr int64_t kKeyTile = 256;

void attention(const AttentionArgs& p) {
  alignas(64) float score_buf[kQueryTile * kKeyTile];
  alignas(64) float acc_buf[kQueryTile * kMaxHeadDim];
  float row_max[kQueryTile], row_sum[kQueryTile];
  for (int64_t q0 = 0; q0 < p.n_q; q0 += kQueryTile) {
    const int64_t nq = std::min(kQueryTile, p.n_q - q0);
    const ConstView q(p.q + q0 * p.ldq, nq, p.head_dim, Strided(p.ldq));
    View acc(acc_buf, nq, p.head_dim, Strided(p.head_dim));
    acc.setZero();
    std::fill(row_max, row_max + nq, -std::numeric_limits<float>::infinity());
    std::fill(row_sum, row_sum + nq, 0.0f);
    for (int64_t k0 = 0; k0 < p.n_k; k0 += kKeyTile) {
      const int64_t nk = std::min(kKeyTile, p.n_k - k0);
      View s(score_buf, nq, nk, Strided(nk));
      s.noalias() = q * ConstView(p.k + k0 * p.ldk, nk, p.head_dim, Strided(p.ldk)).transpose();
      for (int64_t r = 0; r < nq; ++r) {
        auto row = s.row(r).array();
        row *= p.scale;
        const float new_max = std::max(row_max[r], row.maxCoeff());
        const float rescale = std::exp(row_max[r] - new_max);  // 0 on the first tile
        row = (row - new_max).exp();
        row_sum[r] = row_sum[r] * rescale + ordered_sum(row.data(), nk, [](const auto& v) { return v; });
        acc.row(r) *= rescale;
        row_max[r] = new_max;
      }
      acc.noalias() += s * ConstView(p.v + k0 * p.ldv, nk, p.head_dim, Strided(p.ldv));
    }
    View out(p.out + q0 * p.ldo, nq, p.head_dim, Strided(p.ldo));
    for (int64_t r = 0; r < nq; ++r) out.row(r) = acc.row(r) / row_sum[r];
  }
}

double measure_peak_gflops(double seconds) {
  Vec acc[kChains];
  for (int i = 0; i < kChains; ++i) acc[i] = splat(1.0f + 1e-3f * static_cast<float>(i));
  const Vec mul = splat(0.999999f), add = splat(1e-7f);
  constexpr int64_t kInner = 1 << 16;
  int64_t rounds = 0;
  const auto start = std::chrono::steady_clock::now();
  double elapsed = 0.0;
  do {
    for (int64_t it = 0; it < kInner; ++it) {
      for (int i = 0; i < kChains; ++i) acc[i] = madd(acc[i], mul, add);
    }
    ++rounds;
    elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  } while (elapsed < seconds);
  float sink = 0.0f;
  for (int i = 0; i < kChains; ++i) sink += first_lane(acc[i]);
  // Keeps the loop from being optimised away; the value never matters.
  if (sink == 12345.678f) return 0.0;
  return static_cast<double>(rounds) * kInner * kChains * kLanes * kFlopsPerLaneOp / elapsed * 1e-9;
}


// Rows of one attention score tile: softmax(scale · row) in place, each row normalised to sum 1. Written on
// Eigen's packet functions rather than its array expressions, which peel scalar elements up to the next
// aligned address: the order of every sum then depends on the row's length alone, and no element takes the
// scalar exp unless it lies past the last whole vector.
void softmax_rows(float* scores, int64_t rows, int64_t cols, int64_t ld, float scale) {
  namespace packet = Eigen::internal;
  const int64_t whole = cols / kLanes * kLanes;
  for (int64_t r = 0; r < rows; ++r) {
    float* row = scores + r * ld;
    Vec top_lanes = splat(-std::numeric_limits<float>::infinity());
    for (int64_t i = 0; i < whole; i += kLanes) top_lanes = packet::pmax(top_lanes, load(row + i));
    float top = packet::predux_max(top_lanes);
    for (int64_t i = whole; i < cols; ++i) top = std::max(top, row[i]);
    // exp(scale·x − scale·max): the largest term is exp(0) = 1, so nothing overflows.
    const Vec factor = splat(scale), shift = splat(-scale * top);
    Vec sum_lanes = splat(0.0f);
    for (int64_t i = 0; i < whole; i += kLanes) {
      const Vec e = packet::pexp(madd(load(row + i), factor, shift));
      store(row + i, e);
      sum_lanes = add(sum_lanes, e);
    }
    float sum = packet::predux(sum_lanes);
    for (int64_t i = whole; i < cols; ++i) sum += (row[i] = std::exp(row[i] * scale - scale * top));
    const Vec inverse = splat(1.0f / sum);
    for (int64_t i = 0; i < whole; i += kLanes) store(row + i, packet::pmul(load(row + i), inverse));
    for (int64_t i = whole; i < cols; ++i) row[i] *= 1.0f / sum;
  }
}

// Attention whose keys were packed by pack_weights (as an [n_k, head_dim] weight), as the encoder's
// attention() packs a layer's keys once per call for all its query tiles. Both products run on the GEMM
// micro-kernel; with all keys in one tile the softmax needs no rescaling. Needs n_k ≤ kMaxPackedKeys and
// head_dim % 16 == 0 (v is read 16 columns at a time).
void attention_packed_keys(const AttentionArgs& p, const float* k_packed) {
  // Query rows per tile: more rows share each pass over k and v; 16 and 24 measured alike, 12 and 48 slower.
  constexpr int64_t kRowsPerTile = 16;
  alignas(64) float score_buf[kRowsPerTile * kMaxPackedKeys];
  for (int64_t q0 = 0; q0 < p.n_q; q0 += kRowsPerTile) {
    const int64_t nq = std::min(kRowsPerTile, p.n_q - q0);
    gemm_panels(nq, p.n_k, p.head_dim, p.q + q0 * p.ldq, p.ldq, k_packed, PanelLayout{kPanelWidth * p.head_dim, kPanelWidth},
                nullptr, score_buf, p.n_k);
    softmax_rows(score_buf, nq, p.n_k, p.n_k, p.scale);
    gemm_panels(nq, p.head_dim, p.n_k, score_buf, p.n_k, p.v, PanelLayout{kPanelWidth, p.ldv}, nullptr,
                p.out + q0 * p.ldo, p.ldo);
  }
}

// Both folded attentions (kernel_set.h): `product` is the GEMM on the packed operands, f32 or bf16.
template <typename Packed, typename Product>
void folded_attention_with(const FoldedAttentionArgs& p, const Packed* k_packed, int64_t key_panel_size,
                           const Packed* f_packed, Product product) {
  // Query rows per tile: 48 (four of the micro-kernel's 12-row tiles) measured at least as fast as 16, 32 and
  // 80 on the comparator's 80 rows; fewer when a row of probabilities is wider than 64 KiB / 48.
  const int64_t width = p.heads * p.n_k;
  const int64_t rows_per_tile = std::clamp<int64_t>(kMaxFoldedWidth / width, 1, 48);
  alignas(64) float prob[kMaxFoldedWidth];
  for (int64_t q0 = 0; q0 < p.n_q; q0 += rows_per_tile) {
    const int64_t nq = std::min(rows_per_tile, p.n_q - q0);
    for (int64_t h = 0; h < p.heads; ++h) {
      product(nq, p.n_k, p.head_dim, p.q + q0 * p.ldq + h * p.head_dim, p.ldq, k_packed + h * key_panel_size, nullptr,
              prob + h * p.n_k, width);
      softmax_rows(prob + h * p.n_k, nq, p.n_k, width, p.scale);
    }
    product(nq, p.out_dim, width, prob, width, f_packed, p.bias, p.out + q0 * p.ldo, p.ldo);
  }
}

void folded_attention(const FoldedAttentionArgs& p, const float* k_packed, const float* f_packed) {
  folded_attention_with(p, k_packed, packed_size(p.n_k, p.head_dim), f_packed, gemm_packed);
}

#if defined(__AVX512BF16__)
void folded_attention_bf16(const FoldedAttentionArgs& p, const uint16_t* k_packed, const uint16_t* f_packed) {
  folded_attention_with(p, k_packed, packed_size_bf16(p.n_k, p.head_dim), f_packed, gemm_packed_bf16);
}
#else
constexpr auto folded_attention_bf16 = nullptr;
#endif
}  // namespace

extern const KernelSet kKernels;
const KernelSet kKernels = {RARM_STRINGIFY(RARM_ISA_NS), gemm_packed, gemm_packed_bf16, layer_norm, gelu, add_scaled,
                            rope, attention, attention_packed_keys, folded_attention, folded_attention_bf16,
                            measure_peak_gflops};

}  // namespace rarm::kernels::RARM_ISA_NS
