// SPDX-License-Identifier: Apache-2.0
// Which instruction set rarm's kernels use. One build carries a generic set and, on x86-64, AVX2+FMA and
// AVX-512 sets; the best one the CPU runs is chosen when the first model computes. $RARM_ISA (generic,
// avx2, avx512) forces a set, e.g. to compare them or to reproduce a result from another machine.
#pragma once

#include <string>
#include <vector>

namespace rarm {

/// The kernel set in use. Throws rarm::Error(kArgument) when $RARM_ISA names one this CPU cannot run.
std::string active_isa();
/// Every kernel set this CPU can run, slowest first.
std::vector<std::string> supported_isas();

}  // namespace rarm
