// SPDX-License-Identifier: Apache-2.0
// A one-line progress bar on stderr, redrawn at most ten times a second.
#pragma once

#include <chrono>
#include <string>

namespace rarm::sim::tool {

class ProgressBar {
 public:
  /// `total` units of work (e.g. frames); a disabled bar prints nothing.
  ProgressBar(long total, bool enabled);

  /// `done` units finished, working on `label`.
  void update(long done, const std::string& label);
  /// Draws the final state and ends the line.
  void finish();

 private:
  void draw(const std::string& label);

  long total_;
  bool enabled_;
  long done_ = 0;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
};

}  // namespace rarm::sim::tool
