// SPDX-License-Identifier: Apache-2.0
// A small command-line option parser: `--name value`, `--name=value` and flags. Unknown options, missing
// values and values outside their declared choices are usage errors, never ignored.
#pragma once

#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace rarm::cli {

/// A mistake in the command line (the tool exits with status 2).
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The non-empty items of a comma-separated option value ("a,,b" gives a and b).
std::vector<std::string> split_list(const std::string& text);

/// The options and positional arguments given to one subcommand.
class ParsedArgs {
 public:
  bool help_requested() const { return help_; }
  bool has(const std::string& name) const { return values_.count(name) > 0; }
  /// The option's value, or `fallback` when it was not given.
  std::string get(const std::string& name, const std::string& fallback = "") const;
  /// The option's value; a UsageError if it was not given.
  std::string require(const std::string& name) const;
  /// The option's value as an integer >= `min_value`, or `fallback` when it was not given.
  int get_int(const std::string& name, int fallback, int min_value) const;
  /// The option's value as a finite number, or nothing when it was not given.
  std::optional<double> get_double(const std::string& name) const;
  const std::vector<std::string>& positionals() const { return positionals_; }

 private:
  friend class ArgParser;
  bool help_ = false;
  std::map<std::string, std::string> values_;  // flags hold ""
  std::vector<std::string> positionals_;
};

/// Declares one subcommand's options, parses its arguments and writes its --help text.
class ArgParser {
 public:
  /// `usage` is what follows "rarm <command>" in the synopsis; `positional_max` caps positional arguments.
  ArgParser(std::string command, std::string summary, std::string usage, int positional_max = 0);

  /// An option taking a value, shown as `--name VALUE`; `choices`, when given, are its only valid values.
  void add_option(const std::string& name, const std::string& value_name, const std::string& help,
                  std::vector<std::string> choices = {});
  /// An option without a value.
  void add_flag(const std::string& name, const std::string& help);
  /// Free text printed after the option list in --help.
  void set_epilog(std::string epilog) { epilog_ = std::move(epilog); }

  /// Parses `args` (without the program and command names). Throws UsageError.
  ParsedArgs parse(const std::vector<std::string>& args) const;
  std::string help() const;
  const std::string& command() const { return command_; }

 private:
  struct Option {
    std::string name;
    std::string value_name;  // empty for a flag
    std::string help;
    std::vector<std::string> choices;
  };
  const Option* find(const std::string& name) const;

  std::string command_;
  std::string summary_;
  std::string usage_;
  std::string epilog_;
  int positional_max_;
  std::vector<Option> options_;
};

}  // namespace rarm::cli
