// SPDX-License-Identifier: Apache-2.0
#include "args.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace rarm::cli {

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    if (!item.empty()) items.push_back(item);
  }
  return items;
}

std::string ParsedArgs::get(const std::string& name, const std::string& fallback) const {
  const auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

std::string ParsedArgs::require(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) throw UsageError("missing required option --" + name);
  return it->second;
}

int ParsedArgs::get_int(const std::string& name, int fallback, int min_value) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  const std::string& text = it->second;
  errno = 0;
  char* end = nullptr;
  const long value = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno == ERANGE || value < min_value || value > 1'000'000'000) {
    throw UsageError("--" + name + " needs an integer >= " + std::to_string(min_value) + ", not '" + text +
                     "'");
  }
  return static_cast<int>(value);
}

std::optional<double> ParsedArgs::get_double(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  const std::string& text = it->second;
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(value)) {
    throw UsageError("--" + name + " needs a number, not '" + text + "'");
  }
  return value;
}

ArgParser::ArgParser(std::string command, std::string summary, std::string usage, int positional_max)
    : command_(std::move(command)),
      summary_(std::move(summary)),
      usage_(std::move(usage)),
      positional_max_(positional_max) {}

void ArgParser::add_option(const std::string& name, const std::string& value_name, const std::string& help,
                           std::vector<std::string> choices) {
  options_.push_back({name, value_name, help, std::move(choices)});
}

void ArgParser::add_flag(const std::string& name, const std::string& help) {
  options_.push_back({name, "", help, {}});
}

const ArgParser::Option* ArgParser::find(const std::string& name) const {
  for (const Option& option : options_) {
    if (option.name == name) return &option;
  }
  return nullptr;
}

ParsedArgs ArgParser::parse(const std::vector<std::string>& args) const {
  ParsedArgs parsed;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "--help" || arg == "-h") {
      parsed.help_ = true;
      continue;
    }
    if (arg.size() < 3 || arg.compare(0, 2, "--") != 0) {
      // A lone "-" is a positional (conventionally stdin); other single-dash words are not options here.
      if (arg.size() > 1 && arg[0] == '-') throw UsageError("unknown option " + arg);
      if (static_cast<int>(parsed.positionals_.size()) >= positional_max_) {
        throw UsageError("unexpected argument '" + arg + "'");
      }
      parsed.positionals_.push_back(arg);
      continue;
    }
    const size_t equals = arg.find('=');
    const std::string name = arg.substr(2, equals == std::string::npos ? std::string::npos : equals - 2);
    const Option* option = find(name);
    if (!option) throw UsageError("unknown option --" + name);
    if (parsed.values_.count(name)) throw UsageError("--" + name + " given twice");
    if (option->value_name.empty()) {
      if (equals != std::string::npos) throw UsageError("--" + name + " takes no value");
      parsed.values_[name] = "";
      continue;
    }
    std::string value;
    if (equals != std::string::npos) {
      value = arg.substr(equals + 1);
    } else if (i + 1 < args.size()) {
      value = args[++i];
    } else {
      throw UsageError("--" + name + " needs a value (" + option->value_name + ")");
    }
    if (!option->choices.empty() &&
        std::find(option->choices.begin(), option->choices.end(), value) == option->choices.end()) {
      std::string allowed;
      for (const std::string& choice : option->choices) allowed += (allowed.empty() ? "" : ", ") + choice;
      throw UsageError("--" + name + " must be one of " + allowed + ", not '" + value + "'");
    }
    parsed.values_[name] = value;
  }
  return parsed;
}

std::string ArgParser::help() const {
  std::ostringstream out;
  out << "usage: rarm " << command_ << ' ' << usage_ << "\n\n" << summary_ << "\n\noptions:\n";
  std::vector<std::string> left;
  size_t width = std::string("--help").size();
  for (const Option& option : options_) {
    left.push_back("--" + option.name + (option.value_name.empty() ? "" : " " + option.value_name));
    width = std::max(width, left.back().size());
  }
  for (size_t i = 0; i < options_.size(); ++i) {
    out << "  " << left[i] << std::string(width - left[i].size() + 2, ' ') << options_[i].help << '\n';
  }
  out << "  --help" << std::string(width - 6 + 2, ' ') << "show this help and exit\n";
  if (!epilog_.empty()) out << '\n' << epilog_ << '\n';
  return out.str();
}

}  // namespace rarm::cli
