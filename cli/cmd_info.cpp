// SPDX-License-Identifier: Apache-2.0
// rarm info: what a checkpoint holds: every config field, the parameter count and the tensor table.
#include <cstdio>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "pipeline.h"

namespace rarm::cli {
namespace {

// A config value as a reader wants it: floats stored as float print without float-to-double noise.
std::string format_value(const nlohmann::json& value) {
  if (value.is_string()) return value.get<std::string>();
  if (value.is_number_float()) {
    char text[32];
    std::snprintf(text, sizeof text, "%.7g", value.get<double>());
    return text;
  }
  if (value.is_array()) {
    std::string items;
    for (const nlohmann::json& item : value) items += (items.empty() ? "" : ", ") + format_value(item);
    return "[" + items + "]";
  }
  return value.dump();
}

}  // namespace

int run_info(const std::vector<std::string>& argv) {
  ArgParser parser("info", "Shows a model's config (every field), parameter count and tensors.", "[MODEL]",
                   1);
  parser.set_epilog("MODEL defaults to $RARM_MODEL, else the installed or source-tree default model.");
  const ParsedArgs args = parser.parse(argv);
  if (args.help_requested()) {
    std::fputs(parser.help().c_str(), stdout);
    return 0;
  }
  const auto model = load_model(args.positionals().empty() ? "" : args.positionals()[0]);

  std::printf("model       %s\n", model->path().c_str());
  std::printf("parameters  %lld\n\nconfig:\n", static_cast<long long>(model->parameter_count()));
  // The config's own JSON lists every field, so new fields show up here without a change.
  const nlohmann::json config = nlohmann::json::parse(model->config().to_json());
  for (const auto& [name, value] : config.items()) {
    std::printf("  %-26s %s\n", name.c_str(), format_value(value).c_str());
  }
  std::printf("\ntensors (%zu):\n", model->tensors().size());
  for (const TensorDescription& tensor : model->tensors()) {
    std::string shape;
    for (int64_t dim : tensor.shape) shape += (shape.empty() ? "" : ", ") + std::to_string(dim);
    std::printf("  %-60s %-5s [%s]\n", tensor.name.c_str(), tensor.dtype.c_str(), shape.c_str());
  }
  return 0;
}

}  // namespace rarm::cli
