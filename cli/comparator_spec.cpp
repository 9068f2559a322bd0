// SPDX-License-Identifier: Apache-2.0
#include "comparator_spec.h"

#include <algorithm>
#include <filesystem>
#include <vector>

#include "args.h"
#include "mixture_comparator.h"
#include "model_comparator.h"
#include "pipeline.h"
#include "pixel_comparator.h"

namespace rarm::cli {
namespace {

eval::NamedComparator single_comparator(const std::string& spec, const Model& model, Precision precision) {
  if (spec == "pixels") return eval::pixel_comparator(model.config());
  return eval::model_comparator(std::filesystem::path(spec).stem().string(), load_model(spec, precision));
}

}  // namespace

bool is_mixture(const std::string& spec) { return spec.find('+') != std::string::npos; }

eval::NamedComparator comparator_from_spec(const std::string& spec, const Model& model, Precision precision) {
  if (!is_mixture(spec)) return single_comparator(spec, model, precision);
  std::vector<eval::NamedComparator> members;
  std::string name;
  for (size_t begin = 0; begin <= spec.size();) {
    const size_t end = std::min(spec.find('+', begin), spec.size());
    const std::string part = spec.substr(begin, end - begin);
    if (part.empty()) throw UsageError("the mixture '" + spec + "' has an empty part");
    members.push_back(single_comparator(part, model, precision));
    name += (name.empty() ? "" : "+") + members.back().name;
    begin = end + 1;
  }
  return eval::mixture_comparator(name, std::move(members), model.config());
}

eval::NamedComparator with_slack(eval::NamedComparator comparator, double slack, SlackUnit unit) {
  comparator.calibrate = [calibrate = comparator.calibrate, slack, unit](
                             const std::vector<const std::vector<Image>*>& references, eval::ScoringOptions options) {
    options.reference.slack = slack;
    options.reference.slack_unit = unit;
    return calibrate(references, options);
  };
  return comparator;
}

}  // namespace rarm::cli
