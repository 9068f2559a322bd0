// SPDX-License-Identifier: Apache-2.0
#include "progress_bar.h"

#include <cstdio>

namespace rarm::sim::tool {

ProgressBar::ProgressBar(long total, bool enabled)
    : total_(total > 0 ? total : 1), enabled_(enabled), start_(std::chrono::steady_clock::now()), last_draw_() {}

void ProgressBar::update(long done, const std::string& label) {
  done_ = done;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  draw(label);
}

void ProgressBar::finish() {
  if (!enabled_) return;
  draw("done");
  std::fputc('\n', stderr);
}

void ProgressBar::draw(const std::string& label) {
  if (!enabled_) return;
  constexpr int kWidth = 30;
  const double fraction = static_cast<double>(done_) / static_cast<double>(total_);
  const int filled = static_cast<int>(fraction * kWidth);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double eta = fraction > 0.0 ? elapsed * (1.0 - fraction) / fraction : 0.0;
  std::fprintf(stderr, "\r%3d%% [%s%s] %ld/%ld  %4.0fs elapsed, %4.0fs left  %-44.44s", static_cast<int>(100 * fraction),
               std::string(filled, '#').c_str(), std::string(kWidth - filled, ' ').c_str(), done_, total_, elapsed, eta,
               label.c_str());
  std::fflush(stderr);
}

}  // namespace rarm::sim::tool
