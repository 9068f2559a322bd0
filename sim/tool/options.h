// SPDX-License-Identifier: Apache-2.0
// The rarm-sim command line: --name value options, --flag switches, and the settings several commands
// share (assets folder, render options, output format).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <set>
#include <stdexcept>
#include <string>

#include "rarm/sim/renderer.h"

namespace rarm::sim::tool {

/// A bad command line; main prints it with the usage text.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Options {
 public:
  /// Parses argv[first..argc). Names in `valued` take the next argument as their value, names in
  /// `flags` take none; anything else is a UsageError.
  Options(int argc, char** argv, int first, const std::set<std::string>& valued, const std::set<std::string>& flags);

  bool flag(const std::string& name) const { return flags_.count(name) > 0; }
  bool has(const std::string& name) const { return values_.count(name) > 0; }
  std::string get(const std::string& name, const std::string& fallback) const;
  std::string require(const std::string& name) const;
  int get_int(const std::string& name, int fallback) const;
  std::uint64_t get_seed(const std::string& name, std::uint64_t fallback) const;
  /// A fraction in [0, 1]; anything else is a UsageError.
  double get_fraction(const std::string& name, double fallback) const;

 private:
  std::map<std::string, std::string> values_;
  std::set<std::string> flags_;
};

/// --assets, else $RARM_METAWORLD_ASSETS; throws UsageError if neither names a folder.
std::filesystem::path assets_dir(const Options& options);

/// `defaults` overridden by --camera, --width, --height, --shadows, --reflections, --msaa.
RenderOptions render_options(const Options& options, RenderOptions defaults);

enum class OutputFormat { kMp4, kFrames, kBoth };
/// --format mp4|frames|both (default mp4).
OutputFormat output_format(const Options& options);

}  // namespace rarm::sim::tool
