// SPDX-License-Identifier: Apache-2.0
#include "progress_bar.h"

#include <algorithm>
#include <cstdio>

#ifdef _WIN32
#include <io.h>
#define RARM_ISATTY(f) _isatty(_fileno(f))
#else
#include <unistd.h>
#define RARM_ISATTY(f) isatty(fileno(f))
#endif

namespace rarm::cli {
namespace {

constexpr std::chrono::milliseconds kSilentStart{1000};
constexpr std::chrono::milliseconds kRedrawInterval{100};
constexpr int kBarWidth = 24;

std::string minutes_seconds(double seconds) {
  const long s = static_cast<long>(seconds + 0.5);
  char text[32];
  std::snprintf(text, sizeof text, "%ld:%02ld", s / 60, s % 60);
  return text;
}

}  // namespace

ProgressBar::ProgressBar(std::string label, std::string unit, bool enabled)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      enabled_(enabled),
      terminal_(RARM_ISATTY(stderr) != 0),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

ProgressBar::~ProgressBar() { finish(); }

std::string ProgressBar::line(int64_t done, int64_t total, double elapsed_s) const {
  const double fraction = total > 0 ? std::min(1.0, static_cast<double>(done) / total) : 1.0;
  const int filled = static_cast<int>(fraction * kBarWidth);
  const double rate = elapsed_s > 0 ? done / elapsed_s : 0.0;
  const std::string eta = rate > 0 ? minutes_seconds((total - done) / rate) : "?";
  char text[256];
  std::snprintf(text, sizeof text, "%s [%s%s] %lld/%lld %3d%% %.1f %s/s ETA %s", label_.c_str(),
                std::string(filled, '#').c_str(), std::string(kBarWidth - filled, '.').c_str(),
                static_cast<long long>(done), static_cast<long long>(total),
                static_cast<int>(fraction * 100), rate, unit_.c_str(), eta.c_str());
  return text;
}

void ProgressBar::update(int64_t done, int64_t total) {
  if (!enabled_ || finished_) return;
  done_ = done;
  total_ = total;
  const auto now = std::chrono::steady_clock::now();
  if (now - start_ < kSilentStart) return;
  const double elapsed_s = std::chrono::duration<double>(now - start_).count();
  if (terminal_) {
    if (drawn_ && done < total && now - last_draw_ < kRedrawInterval) return;
    std::fprintf(stderr, "\r%s\033[K", line(done, total, elapsed_s).c_str());
    drawn_ = true;
    last_draw_ = now;
  } else {
    const int quarter = total > 0 ? static_cast<int>(std::min<int64_t>(4, done * 4 / total)) : 4;
    if (quarter < next_quarter_) return;
    std::fprintf(stderr, "%s\n", line(done, total, elapsed_s).c_str());
    next_quarter_ = quarter + 1;
  }
  std::fflush(stderr);
}

void ProgressBar::finish() {
  if (finished_) return;
  if (drawn_ && terminal_) {
    // Redraw the final state: the last throttled update may not have been shown.
    const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    std::fprintf(stderr, "\r%s\033[K\n", line(done_, total_, elapsed_s).c_str());
    std::fflush(stderr);
  }
  finished_ = true;
}

}  // namespace rarm::cli
