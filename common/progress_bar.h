// SPDX-License-Identifier: Apache-2.0
// Progress bars on stderr for work that may take longer than about a second, shared by the rarm and
// rarm-sim tools.
//
// Nothing is drawn during the first second, so quick work stays silent. On a terminal the bar is redrawn in
// place (carriage return) at most ten times a second and shows done/total, percent, rate and ETA. When
// stderr is not a terminal (a log file, CI, a pipe) the same text is printed as whole lines, only when
// 25 %, 50 %, 75 % and 100 % are reached, so logs get a few lines rather than thousands. --quiet turns the
// bars off.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace rarm::cli {

class ProgressBar {
 public:
  /// `label` names the work ("rollout"), `unit` what is counted ("frames").
  ProgressBar(std::string label, std::string unit, bool enabled);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  void update(int64_t done, int64_t total);
  /// Ends the bar's line; called by the destructor too.
  void finish();

 private:
  std::string line(int64_t done, int64_t total, double elapsed_s) const;

  std::string label_;
  std::string unit_;
  bool enabled_;
  bool terminal_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  bool drawn_ = false;
  bool finished_ = false;
  int next_quarter_ = 1;  // non-terminal output: the next quarter (1..4) to print a line at
  int64_t done_ = 0;
  int64_t total_ = 0;
};

}  // namespace rarm::cli
