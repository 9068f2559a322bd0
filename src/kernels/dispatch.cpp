// SPDX-License-Identifier: Apache-2.0
// Chooses the kernel set at run time from what the CPU reports (or $RARM_ISA).
#include <cstdlib>
#include <string>

#include "kernels/kernel_set.h"
#include "rarm/cpu.h"
#include "util/check.h"

namespace rarm::kernels {

// One per compiled set (src/CMakeLists.txt lists which are built on this architecture).
namespace generic { extern const KernelSet kKernels; }
#if defined(RARM_HAVE_X86_SETS)
namespace avx2 { extern const KernelSet kKernels; }
namespace avx512 { extern const KernelSet kKernels; }
namespace avx512bf16 { extern const KernelSet kKernels; }
#endif

namespace {

std::vector<const KernelSet*> runnable_sets() {
  std::vector<const KernelSet*> sets{&generic::kKernels};
#if defined(RARM_HAVE_X86_SETS)
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) sets.push_back(&avx2::kKernels);
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
      __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl")) {
    sets.push_back(&avx512::kKernels);
    if (__builtin_cpu_supports("avx512bf16")) sets.push_back(&avx512bf16::kKernels);
  }
#endif
  return sets;
}

const KernelSet& choose() {
  const std::vector<const KernelSet*> sets = runnable_sets();
  const char* wanted = std::getenv("RARM_ISA");
  if (!wanted || !*wanted) return *sets.back();
  std::string names;
  for (const KernelSet* set : sets) {
    if (set->name == std::string(wanted)) return *set;
    names += (names.empty() ? "" : ", ") + std::string(set->name);
  }
  fail(ErrorCode::kArgument, "RARM_ISA=", wanted, " is not a kernel set this CPU runs (it runs: ", names,
       ")");
}

}  // namespace

void pack_weights(int64_t n, int64_t k, const float* w, int64_t ldw, float* packed) {
  for (int64_t p = 0; p * kPanelWidth < n; ++p) {
    for (int64_t q = 0; q < k; ++q) {
      for (int64_t l = 0; l < kPanelWidth; ++l) {
        const int64_t row = p * kPanelWidth + l;
        *packed++ = row < n ? w[row * ldw + q] : 0.0f;
      }
    }
  }
}

void pack_weights_bf16(int64_t n, int64_t k, const float* w, int64_t ldw, uint16_t* packed) {
  const int64_t pairs = (k + 1) / 2;
  for (int64_t p = 0; p * kPanelWidth < n; ++p) {
    for (int64_t q = 0; q < pairs; ++q) {
      for (int64_t l = 0; l < kPanelWidth; ++l) {
        const int64_t row = p * kPanelWidth + l;
        for (int64_t e = 0; e < 2; ++e) {
          const int64_t col = 2 * q + e;
          *packed++ = row < n && col < k ? to_bf16(w[row * ldw + col]) : 0;
        }
      }
    }
  }
}

const KernelSet& active() {
  static const KernelSet& chosen = choose();
  return chosen;
}

std::vector<const KernelSet*> supported() { return runnable_sets(); }

}  // namespace rarm::kernels

namespace rarm {

std::string active_isa() { return kernels::active().name; }

std::vector<std::string> supported_isas() {
  std::vector<std::string> names;
  for (const kernels::KernelSet* set : kernels::supported()) names.emplace_back(set->name);
  return names;
}

}  // namespace rarm
