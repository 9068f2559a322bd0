// SPDX-License-Identifier: Apache-2.0
#include "options.h"

#include <cstdlib>

namespace rarm::sim::tool {
namespace {

long long parse_integer(const std::string& name, const std::string& text) {
  size_t used = 0;
  long long value = 0;
  try {
    value = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size()) throw UsageError("--" + name + " wants an integer, got '" + text + "'");
  return value;
}

}  // namespace

Options::Options(int argc, char** argv, int first, const std::set<std::string>& valued,
                 const std::set<std::string>& flags) {
  for (int i = first; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("--", 0) != 0) throw UsageError("unexpected argument '" + arg + "'");
    const std::string name = arg.substr(2);
    if (flags.count(name)) {
      flags_.insert(name);
    } else if (valued.count(name)) {
      if (i + 1 >= argc) throw UsageError(arg + " needs a value");
      values_[name] = argv[++i];
    } else {
      throw UsageError("unknown option " + arg);
    }
  }
}

std::string Options::get(const std::string& name, const std::string& fallback) const {
  const auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

std::string Options::require(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) throw UsageError("--" + name + " is required");
  return it->second;
}

int Options::get_int(const std::string& name, int fallback) const {
  if (!has(name)) return fallback;
  const long long value = parse_integer(name, get(name, ""));
  if (value < 0 || value > 1'000'000) throw UsageError("--" + name + " is out of range: " + get(name, ""));
  return static_cast<int>(value);
}

std::uint64_t Options::get_seed(const std::string& name, std::uint64_t fallback) const {
  if (!has(name)) return fallback;
  const long long value = parse_integer(name, get(name, ""));
  if (value < 0) throw UsageError("--" + name + " must be >= 0");
  return static_cast<std::uint64_t>(value);
}

double Options::get_fraction(const std::string& name, double fallback) const {
  if (!has(name)) return fallback;
  const std::string text = get(name, "");
  size_t used = 0;
  double value = -1;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !(value >= 0.0 && value <= 1.0))
    throw UsageError("--" + name + " must be a number from 0 to 1, got '" + text + "'");
  return value;
}

std::filesystem::path assets_dir(const Options& options) {
  std::string dir = options.get("assets", "");
  if (dir.empty()) {
    const char* env = std::getenv("RARM_METAWORLD_ASSETS");
    if (env) dir = env;
  }
  if (dir.empty()) throw UsageError("no Meta-World assets: pass --assets DIR or set RARM_METAWORLD_ASSETS");
  if (!std::filesystem::is_directory(dir)) throw UsageError("Meta-World assets folder not found: " + dir);
  return dir;
}

RenderOptions render_options(const Options& options, RenderOptions defaults) {
  defaults.camera = options.get("camera", defaults.camera);
  defaults.width = options.get_int("width", defaults.width);
  defaults.height = options.get_int("height", defaults.height);
  defaults.msaa_samples = options.get_int("msaa", defaults.msaa_samples);
  defaults.shadows = defaults.shadows || options.flag("shadows");
  defaults.reflections = defaults.reflections || options.flag("reflections");
  return defaults;
}

OutputFormat output_format(const Options& options) {
  const std::string format = options.get("format", "mp4");
  if (format == "mp4") return OutputFormat::kMp4;
  if (format == "frames") return OutputFormat::kFrames;
  if (format == "both") return OutputFormat::kBoth;
  throw UsageError("--format must be mp4, frames or both, got '" + format + "'");
}

}  // namespace rarm::sim::tool
