// SPDX-License-Identifier: Apache-2.0
// Every kernel set this CPU runs against naive double-precision loops: odd sizes, rows wider than their
// contents (leading dimension > columns) and pointers one float off any alignment.
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "kernels/kernel_set.h"
#include "rarm/cpu.h"

namespace rarm::kernels {
namespace {

// A rows × cols matrix stored with leading dimension ld inside a buffer, starting one float past the
// buffer's (aligned) start, so no row is aligned.
struct Strided {
  int64_t rows, cols, ld;
  std::vector<float> buffer;
  Strided(int64_t r, int64_t c, unsigned seed, int64_t pad = 3)
      : rows(r), cols(c), ld(c + pad), buffer(static_cast<size_t>(r * (c + pad) + 1)) {
    std::mt19937 rng(seed);
    std::normal_distribution<float> dist(0.0f, 1.0f);
    for (float& v : buffer) v = dist(rng);
  }
  float* data() { return buffer.data() + 1; }
  const float* data() const { return buffer.data() + 1; }
  float& at(int64_t r, int64_t c) { return data()[r * ld + c]; }
  float at(int64_t r, int64_t c) const { return data()[r * ld + c]; }
};

std::vector<float> random_vector(int64_t n, unsigned seed) {
  std::vector<float> v = Strided(1, n, seed, 0).buffer;
  v.resize(static_cast<size_t>(n));
  return v;
}

// Kernels may fuse a multiply and an add (FMA), which rounds once instead of twice.
void expect_fused_equal(float got, double want) { ASSERT_NEAR(got, want, 1e-6 * (1 + std::abs(want))); }

class Kernels : public ::testing::TestWithParam<const KernelSet*> {
 protected:
  const KernelSet& k() const { return *GetParam(); }
};

TEST_P(Kernels, PackedGemmMatchesNaiveForOddShapes) {
  // Row counts across the micro-kernel's row tiles, widths across the 16-column panels.
  for (int64_t m : {1, 5, 12, 13, 32}) {
    for (int64_t n : {1, 15, 16, 17, 70}) {
      for (int64_t depth : {1, 9, 130}) {
        const Strided a(m, depth, 31), w(n, depth, 32);
        std::vector<float> packed(static_cast<size_t>(packed_size(n, depth)) + 1);
        pack_weights(n, depth, w.data(), w.ld, packed.data() + 1);  // misaligned, like the rest
        Strided c(m, n, 33);
        const Strided untouched = c;
        const std::vector<float> bias = random_vector(n, 34);
        const float* bias_ptr = (m + depth) % 2 ? bias.data() : nullptr;
        k().gemm_packed(m, n, depth, a.data(), a.ld, packed.data() + 1, bias_ptr, c.data(), c.ld);
        for (int64_t r = 0; r < m; ++r) {
          for (int64_t o = 0; o < n; ++o) {
            double want = bias_ptr ? bias_ptr[o] : 0.0;
            for (int64_t i = 0; i < depth; ++i) want += double{a.at(r, i)} * w.at(o, i);
            ASSERT_NEAR(c.at(r, o), want, 1e-5 * (1.0 + std::sqrt(double(depth)) * 3))
                << k().name << " m " << m << " n " << n << " k " << depth;
          }
          for (int64_t pad = n; pad < c.ld && r + 1 < m; ++pad) ASSERT_EQ(c.at(r, pad), untouched.at(r, pad));
        }
      }
    }
  }
}

float bf16_value(uint16_t bits) {
  const uint32_t wide = static_cast<uint32_t>(bits) << 16;
  float f;
  std::memcpy(&f, &wide, sizeof f);
  return f;
}

TEST_P(Kernels, Bf16GemmIsExactOnBf16InputsAndNearOnOthers) {
  if (!k().gemm_packed_bf16) GTEST_SKIP() << k().name << " has no bf16 GEMM";
  // Depths across the 16-pair conversion step, odd ones (a zero-padded last pair) and across the 512-pair
  // chunk (the output accumulates over chunks).
  for (int64_t m : {1, 7, 12, 13, 32}) {
    for (int64_t n : {1, 16, 17, 40}) {
      for (int64_t depth : {1, 31, 33, 64, 1100}) {
        Strided a(m, depth, 41), w(n, depth, 42);
        const Strided a_float = a;
        for (int64_t r = 0; r < m; ++r) {
          for (int64_t c = 0; c < depth; ++c) a.at(r, c) = bf16_value(to_bf16(a.at(r, c)));
        }
        std::vector<uint16_t> packed(static_cast<size_t>(packed_size_bf16(n, depth)));
        pack_weights_bf16(n, depth, w.data(), w.ld, packed.data());
        const std::vector<float> bias = random_vector(n, 43);
        Strided c(m, n, 44), c_float(m, n, 45);
        k().gemm_packed_bf16(m, n, depth, a.data(), a.ld, packed.data(), bias.data(), c.data(), c.ld);
        k().gemm_packed_bf16(m, n, depth, a_float.data(), a_float.ld, packed.data(), nullptr, c_float.data(),
                             c_float.ld);
        for (int64_t r = 0; r < m; ++r) {
          for (int64_t o = 0; o < n; ++o) {
            // bf16 × bf16 products are exact in f32, so only the f32 sums round.
            double exact = bias[o], magnitude = 0, unrounded = 0;
            for (int64_t i = 0; i < depth; ++i) {
              const double wi = bf16_value(to_bf16(w.at(o, i)));
              exact += double{a.at(r, i)} * wi;
              unrounded += double{a_float.at(r, i)} * w.at(o, i);
              magnitude += std::abs(double{a_float.at(r, i)} * w.at(o, i));
            }
            ASSERT_NEAR(c.at(r, o), exact, 1e-5 * (1.0 + std::sqrt(double(depth)) * 3))
                << k().name << " m " << m << " n " << n << " k " << depth;
            // Unrounded inputs: bf16 keeps 8 significant bits, so each operand is off by at most 2^-8 relative
            // and each product by 2^-7.
            ASSERT_NEAR(c_float.at(r, o), unrounded, magnitude / 128 + 1e-5) << k().name << " k " << depth;
          }
        }
      }
    }
  }
}

TEST(Packing, Bf16RoundsToNearestEven) {
  EXPECT_EQ(to_bf16(1.0f), 0x3f80);
  EXPECT_EQ(to_bf16(bf16_value(0x3f80) + std::ldexp(1.0f, -8)), 0x3f80);  // tie, even stays
  EXPECT_EQ(to_bf16(bf16_value(0x3f81) + std::ldexp(1.0f, -8)), 0x3f82);  // tie, odd rounds up
  EXPECT_EQ(to_bf16(-2.5f), 0xc020);
  EXPECT_TRUE(std::isnan(bf16_value(to_bf16(std::nanf("")))));
  const float w[2 * 3] = {1, 2, 3, 4, 5, 6};  // [n = 2, k = 3]: two input pairs, the second padded
  std::vector<uint16_t> packed(static_cast<size_t>(packed_size_bf16(2, 3)), 0xffff);
  ASSERT_EQ(packed.size(), 16u * 4u);
  pack_weights_bf16(2, 3, w, 3, packed.data());
  EXPECT_EQ(bf16_value(packed[0]), 1.0f);   // output 0, inputs 0 and 1
  EXPECT_EQ(bf16_value(packed[1]), 2.0f);
  EXPECT_EQ(bf16_value(packed[2]), 4.0f);   // output 1
  EXPECT_EQ(bf16_value(packed[3]), 5.0f);
  EXPECT_EQ(packed[4], 0);                   // output 2 does not exist
  EXPECT_EQ(bf16_value(packed[32]), 3.0f);  // second pair: input 2, then padding
  EXPECT_EQ(packed[33], 0);
}

TEST(Packing, PanelsAreKMajorAndZeroPadded) {
  const float w[2 * 3] = {1, 2, 3, 4, 5, 6};  // [n = 2, k = 3]
  std::vector<float> packed(static_cast<size_t>(packed_size(2, 3)), -1.0f);
  ASSERT_EQ(packed.size(), 16u * 3u);
  pack_weights(2, 3, w, 3, packed.data());
  for (int q = 0; q < 3; ++q) {
    EXPECT_EQ(packed[q * 16 + 0], w[q]);
    EXPECT_EQ(packed[q * 16 + 1], w[3 + q]);
    for (int l = 2; l < 16; ++l) EXPECT_EQ(packed[q * 16 + l], 0.0f);
  }
}

TEST_P(Kernels, LayerNormMatchesDefinitionAndIgnoresAlignment) {
  for (int64_t cols : {1, 15, 16, 33, 384}) {
    const Strided x(5, cols, 5);
    const std::vector<float> gamma = random_vector(cols, 6), beta = random_vector(cols, 7);
    Strided out(5, cols, 8);
    k().layer_norm(5, cols, x.data(), x.ld, gamma.data(), beta.data(), 1e-6f, out.data(), out.ld);
    for (int64_t r = 0; r < 5; ++r) {
      double mean = 0, var = 0;
      for (int64_t c = 0; c < cols; ++c) mean += x.at(r, c);
      mean /= cols;
      for (int64_t c = 0; c < cols; ++c) var += (x.at(r, c) - mean) * (x.at(r, c) - mean);
      var /= cols;
      for (int64_t c = 0; c < cols; ++c) {
        const double want = (x.at(r, c) - mean) / std::sqrt(var + 1e-6) * gamma[c] + beta[c];
        ASSERT_NEAR(out.at(r, c), want, 2e-5 * (1 + std::abs(want))) << k().name << " cols " << cols;
      }
    }
    // The same row at another alignment gives bit-identical results.
    std::vector<float> shifted(static_cast<size_t>(cols) + 7), shifted_out(static_cast<size_t>(cols) + 7);
    std::copy(x.data(), x.data() + cols, shifted.data() + 2);
    k().layer_norm(1, cols, shifted.data() + 2, cols, gamma.data(), beta.data(), 1e-6f,
                   shifted_out.data() + 5, cols);
    for (int64_t c = 0; c < cols; ++c) ASSERT_EQ(shifted_out[c + 5], out.at(0, c)) << k().name;
  }
}

TEST_P(Kernels, LayerNormInPlace) {
  Strided x(3, 37, 9);
  const Strided copy = x;
  const std::vector<float> gamma = random_vector(37, 10), beta = random_vector(37, 11);
  Strided expected(3, 37, 12);
  k().layer_norm(3, 37, copy.data(), copy.ld, gamma.data(), beta.data(), 1e-5f, expected.data(), expected.ld);
  k().layer_norm(3, 37, x.data(), x.ld, gamma.data(), beta.data(), 1e-5f, x.data(), x.ld);
  for (int64_t r = 0; r < 3; ++r) {
    for (int64_t c = 0; c < 37; ++c) ASSERT_EQ(x.at(r, c), expected.at(r, c));
  }
}

TEST_P(Kernels, GeluIsTheErfForm) {
  std::vector<float> x = random_vector(1 + 101, 13);
  for (size_t i = 0; i < x.size(); ++i) x[i] *= 4.0f;  // reach the tails
  x[3] = 0.0f;
  x[4] = -9.0f;
  x[5] = 9.0f;
  const std::vector<float> input = x;
  k().gelu(101, x.data() + 1);
  EXPECT_EQ(x[0], input[0]);  // outside the range: untouched
  for (size_t i = 1; i < x.size(); ++i) {
    const double v = input[i], want = 0.5 * v * (1.0 + std::erf(v / std::sqrt(2.0)));
    ASSERT_NEAR(x[i], want, 2e-6 * (1 + std::abs(want))) << k().name << " at " << v;
  }
}

TEST_P(Kernels, AddScaledWithAndWithoutScale) {
  Strided x(4, 19, 14);
  const Strided y(4, 19, 15), start = x;
  const std::vector<float> scale = random_vector(19, 16);
  k().add_scaled(4, 19, x.data(), x.ld, y.data(), y.ld, scale.data());
  for (int64_t r = 0; r < 4; ++r) {
    for (int64_t c = 0; c < 19; ++c) {
      expect_fused_equal(x.at(r, c), start.at(r, c) + double{y.at(r, c)} * scale[c]);
    }
  }
  k().add_scaled(4, 19, x.data(), x.ld, y.data(), y.ld, nullptr);
  for (int64_t c = 0; c < 19; ++c) {
    expect_fused_equal(x.at(2, c), start.at(2, c) + double{y.at(2, c)} * scale[c] + y.at(2, c));
  }
}

TEST_P(Kernels, RopeRotatesEachHeadsHalves) {
  const int heads = 3, head_dim = 10;
  Strided x(7, heads * head_dim, 17);
  const Strided start = x, cos(7, head_dim, 18), sin(7, head_dim, 19);
  k().rope(7, heads, head_dim, x.data(), x.ld, cos.data(), sin.data(), cos.ld);
  for (int64_t r = 0; r < 7; ++r) {
    for (int h = 0; h < heads; ++h) {
      for (int d = 0; d < head_dim / 2; ++d) {
        const int64_t i = h * head_dim + d, j = i + head_dim / 2;
        expect_fused_equal(x.at(r, i),
                           double{start.at(r, i)} * cos.at(r, d) - double{start.at(r, j)} * sin.at(r, d));
        expect_fused_equal(x.at(r, j), double{start.at(r, j)} * cos.at(r, d + head_dim / 2) +
                                           double{start.at(r, i)} * sin.at(r, d + head_dim / 2));
      }
    }
  }
}

// Checks out [n_q, d] against softmax(q·kᵀ·scale)·v computed in double, to `tolerance`.
void expect_attention(const Strided& q, const Strided& keys, const Strided& values, const Strided& out, double scale,
                      const char* set, double tolerance = 2e-5) {
  const int64_t n_q = q.rows, n_k = keys.rows, d = q.cols;
  for (int64_t r = 0; r < n_q; ++r) {
    std::vector<double> logits(static_cast<size_t>(n_k));
    double top = -1e300, total = 0;
    for (int64_t j = 0; j < n_k; ++j) {
      double dot = 0;
      for (int64_t c = 0; c < d; ++c) dot += double{q.at(r, c)} * keys.at(j, c);
      logits[j] = dot * scale;
      top = std::max(top, logits[j]);
    }
    for (double& l : logits) total += (l = std::exp(l - top));
    for (int64_t c = 0; c < d; ++c) {
      double want = 0;
      for (int64_t j = 0; j < n_k; ++j) want += logits[j] / total * values.at(j, c);
      ASSERT_NEAR(out.at(r, c), want, tolerance) << set << " n_q " << n_q << " n_k " << n_k << " d " << d;
    }
  }
}

AttentionArgs attention_args(const Strided& q, const Strided& keys, const Strided& values, Strided& out, float scale) {
  AttentionArgs args;
  args.n_q = q.rows;
  args.n_k = keys.rows;
  args.head_dim = q.cols;
  args.q = q.data();
  args.ldq = q.ld;
  args.k = keys.data();
  args.ldk = keys.ld;
  args.v = values.data();
  args.ldv = values.ld;
  args.out = out.data();
  args.ldo = out.ld;
  args.scale = scale;
  return args;
}

TEST_P(Kernels, AttentionMatchesNaiveSoftmaxAcrossTiles) {
  // Key counts below, at and across the 256-key tile; query counts across the 16-row tile.
  for (int64_t n_k : {1, 5, 256, 517}) {
    for (int64_t n_q : {1, 16, 37}) {
      const Strided q(n_q, 24, 20), keys(n_k, 24, 21), values(n_k, 24, 22);
      Strided out(n_q, 24, 23);
      // Large logits (scale 0.7): the online softmax must rescale between tiles.
      k().attention(attention_args(q, keys, values, out, 0.7f));
      expect_attention(q, keys, values, out, 0.7f, k().name);
    }
  }
}

TEST_P(Kernels, AttentionWithPackedKeysMatchesNaiveSoftmax) {
  for (int64_t d : {16, 64}) {
    for (int64_t n_k : {int64_t{1}, int64_t{5}, int64_t{80}, int64_t{581}, kMaxPackedKeys}) {
      for (int64_t n_q : {1, 16, 37, 80}) {
        const Strided q(n_q, d, 24), keys(n_k, d, 25), values(n_k, d, 26);
        Strided out(n_q, d, 27);
        std::vector<float> packed(static_cast<size_t>(packed_size(n_k, d)));
        pack_weights(n_k, d, keys.data(), keys.ld, packed.data());
        k().attention_packed_keys(attention_args(q, keys, values, out, 0.3f), packed.data());
        expect_attention(q, keys, values, out, 0.3f, k().name);
      }
    }
  }
}

// Multi-head attention and its output projection, as the comparator defines them, in double precision.
struct FoldedCase {
  int64_t n_q, n_k, head_dim, heads, out_dim;
};

class FoldedAttentionCheck {
 public:
  explicit FoldedAttentionCheck(const FoldedCase& c)
      : c_(c),
        q_(c.n_q, c.heads * c.head_dim, 40),
        keys_(c.n_k, c.heads * c.head_dim, 41),
        values_(c.n_k, c.heads * c.head_dim, 42),
        projection_(c.out_dim, c.heads * c.head_dim, 43),
        bias_(random_vector(c.out_dim, 44)),
        folded_(static_cast<size_t>(c.out_dim * c.heads * c.n_k)) {
    // Scaled like a trained projection (variance 1/fan-in), so F and the outputs have unit scale.
    for (float& w : projection_.buffer) w /= std::sqrt(static_cast<float>(c.heads * c.head_dim));
    // F = [v_0·W_0ᵀ | v_1·W_1ᵀ | …], [out_dim, heads·n_k], as the comparator folds it.
    const int64_t width = c.heads * c.n_k;
    for (int64_t o = 0; o < c.out_dim; ++o) {
      for (int64_t h = 0; h < c.heads; ++h) {
        for (int64_t t = 0; t < c.n_k; ++t) {
          double sum = 0;
          for (int64_t d = 0; d < c.head_dim; ++d) {
            sum += double{projection_.at(o, h * c.head_dim + d)} * values_.at(t, h * c.head_dim + d);
          }
          folded_[static_cast<size_t>(o * width + h * c.n_k + t)] = static_cast<float>(sum);
        }
      }
    }
  }

  FoldedAttentionArgs args(Strided& out) const {
    FoldedAttentionArgs a;
    a.n_q = c_.n_q;
    a.n_k = c_.n_k;
    a.head_dim = c_.head_dim;
    a.heads = c_.heads;
    a.out_dim = c_.out_dim;
    a.q = q_.data();
    a.ldq = q_.ld;
    a.bias = bias_.data();
    a.out = out.data();
    a.ldo = out.ld;
    a.scale = kScale;
    return a;
  }
  // Each head's keys and F, packed by pack_fn (pack_weights or pack_weights_bf16) into size(n, k) elements each.
  template <typename Pack, typename Size, typename T>
  void pack(Pack pack_fn, Size size, std::vector<T>& keys, std::vector<T>& folded) const {
    const int64_t per_head = size(c_.n_k, c_.head_dim), width = c_.heads * c_.n_k;
    keys.resize(static_cast<size_t>(per_head * c_.heads));
    for (int64_t h = 0; h < c_.heads; ++h) {
      pack_fn(c_.n_k, c_.head_dim, keys_.data() + h * c_.head_dim, keys_.ld, keys.data() + h * per_head);
    }
    folded.resize(static_cast<size_t>(size(c_.out_dim, width)));
    pack_fn(c_.out_dim, width, folded_.data(), width, folded.data());
  }

  // The naive product: softmax per head, then the projection of the concatenated heads (unfolded).
  void expect_matches(const Strided& out, double tolerance, const std::string& set) const {
    for (int64_t r = 0; r < c_.n_q; ++r) {
      std::vector<double> attended(static_cast<size_t>(c_.heads * c_.head_dim), 0.0);
      for (int64_t h = 0; h < c_.heads; ++h) {
        std::vector<double> logits(static_cast<size_t>(c_.n_k));
        double top = -1e300, total = 0;
        for (int64_t j = 0; j < c_.n_k; ++j) {
          double dot = 0;
          for (int64_t d = 0; d < c_.head_dim; ++d) dot += double{q_.at(r, h * c_.head_dim + d)} * keys_.at(j, h * c_.head_dim + d);
          top = std::max(top, logits[j] = dot * kScale);
        }
        for (double& l : logits) total += (l = std::exp(l - top));
        for (int64_t d = 0; d < c_.head_dim; ++d) {
          for (int64_t j = 0; j < c_.n_k; ++j) attended[h * c_.head_dim + d] += logits[j] / total * values_.at(j, h * c_.head_dim + d);
        }
      }
      for (int64_t o = 0; o < c_.out_dim; ++o) {
        double want = bias_[o];
        for (int64_t i = 0; i < c_.heads * c_.head_dim; ++i) want += attended[i] * projection_.at(o, i);
        ASSERT_NEAR(out.at(r, o), want, tolerance * (1 + std::abs(want)))
            << set << " n_q " << c_.n_q << " n_k " << c_.n_k << " head_dim " << c_.head_dim << " heads " << c_.heads
            << " out_dim " << c_.out_dim << " row " << r << " column " << o;
      }
    }
  }

 private:
  static constexpr float kScale = 0.3f;
  FoldedCase c_;
  Strided q_, keys_, values_, projection_;
  std::vector<float> bias_, folded_;
};

// Query rows across the 16-row tile, keys across panels, head sizes that are and are not panel multiples.
const FoldedCase kFoldedCases[] = {{1, 1, 16, 1, 16},  {16, 7, 24, 2, 17},   {37, 80, 64, 2, 128},
                                   {80, 80, 64, 2, 128}, {5, 300, 32, 3, 96}, {17, 33, 8, 4, 40}};

TEST_P(Kernels, FoldedAttentionMatchesNaiveAttentionAndProjection) {
  for (const FoldedCase& c : kFoldedCases) {
    const FoldedAttentionCheck check(c);
    std::vector<float> keys, folded;
    check.pack(pack_weights, packed_size, keys, folded);
    Strided out(c.n_q, c.out_dim, 45);
    k().folded_attention(check.args(out), keys.data(), folded.data());
    // Sums over heads·n_k probabilities times unit-variance values: f32 rounding stays near 1e-5.
    check.expect_matches(out, 1e-4, k().name);
  }
}

TEST_P(Kernels, Bf16FoldedAttentionIsNearTheExactResult) {
  if (!k().folded_attention_bf16) GTEST_SKIP() << k().name << " has no bf16 attention";
  for (const FoldedCase& c : kFoldedCases) {
    const FoldedAttentionCheck check(c);
    std::vector<uint16_t> keys, folded;
    check.pack(pack_weights_bf16, packed_size_bf16, keys, folded);
    Strided out(c.n_q, c.out_dim, 46);
    k().folded_attention_bf16(check.args(out), keys.data(), folded.data());
    // bf16's 2^-8 relative rounding of q and k moves the logits (sums of head_dim unit products, times 0.3) by
    // up to ~0.02, and the rounding of the probabilities and F adds as much again; on unit-scale outputs
    // 3 % of 1 + |out| bounds that with room.
    check.expect_matches(out, 0.03, k().name);
  }
}

TEST_P(Kernels, PeakMeasurementIsPositive) { EXPECT_GT(k().measure_peak_gflops(0.01), 0.1); }

std::string set_name(const ::testing::TestParamInfo<const KernelSet*>& info) { return info.param->name; }

INSTANTIATE_TEST_SUITE_P(EverySetThisCpuRuns, Kernels, ::testing::ValuesIn(supported()), set_name);

TEST(Dispatch, ActiveSetIsTheBestSupportedOrTheRequestedOne) {
  const std::vector<std::string> names = supported_isas();
  ASSERT_FALSE(names.empty());
  EXPECT_EQ(names.front(), "generic");
  const char* forced = std::getenv("RARM_ISA");
  EXPECT_EQ(active_isa(), forced && *forced ? std::string(forced) : names.back());
}

}  // namespace
}  // namespace rarm::kernels
