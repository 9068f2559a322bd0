// SPDX-License-Identifier: Apache-2.0
// Where the sim tests find Meta-World's assets, and the skip when they are absent.
#pragma once

#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>

namespace rarm::sim::test {

/// $RARM_METAWORLD_ASSETS as a folder: as given, else relative to the repository root (CI sets
/// ../shared/data/metaworld/assets, relative to the root). Empty when unset or not a folder.
inline std::filesystem::path metaworld_assets() {
  const char* value = std::getenv("RARM_METAWORLD_ASSETS");
  if (!value || !*value) return {};
  const std::filesystem::path given(value);
  if (std::filesystem::is_directory(given)) return given;
  const std::filesystem::path from_root = std::filesystem::path(RARM_SOURCE_DIR) / given;
  if (given.is_relative() && std::filesystem::is_directory(from_root)) return from_root;
  return {};
}

inline constexpr const char* kNoAssets =
    "Meta-World assets not found: set RARM_METAWORLD_ASSETS to Meta-World's assets folder "
    "(CI: ../shared/data/metaworld/assets)";

}  // namespace rarm::sim::test

/// Declares `dir` as the assets folder, or skips the test with a message saying how to provide one.
#define RARM_SIM_ASSETS_OR_SKIP(dir)                                       \
  const std::filesystem::path dir = ::rarm::sim::test::metaworld_assets(); \
  if (dir.empty()) GTEST_SKIP() << ::rarm::sim::test::kNoAssets
