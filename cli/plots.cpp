// SPDX-License-Identifier: Apache-2.0
#include "plots.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "rarm/error.h"

namespace rarm::cli {
namespace {

// Colours are BGR, as OpenCV draws them.
const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kGrid(225, 225, 225);
const cv::Scalar kProgressColour(180, 100, 20);  // blue
const cv::Scalar kRewardColour(20, 130, 240);    // orange
const cv::Scalar kGatedColour(40, 40, 230);      // red: absent from the viridis map, so it stands out
const cv::Scalar kSuccessColour(60, 160, 40);    // green
const cv::Scalar kFailureColour(40, 40, 220);    // red

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTickScale = 0.4;
constexpr double kLabelScale = 0.5;
constexpr double kTitleScale = 0.6;

enum class Align { kLeft, kCenter, kRight };

// Draws `text` with its vertical middle at anchor.y, aligned horizontally to anchor.x.
void put_text(cv::Mat& canvas, const std::string& text, cv::Point anchor, Align align, double scale,
              const cv::Scalar& colour = kBlack) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, 1, &baseline);
  int x = anchor.x;
  if (align == Align::kCenter) x -= size.width / 2;
  if (align == Align::kRight) x -= size.width;
  cv::putText(canvas, text, {x, anchor.y + size.height / 2}, kFont, scale, colour, 1, cv::LINE_AA);
}

// Text reading bottom to top, centred on `centre` (axis labels of vertical axes).
void put_vertical_text(cv::Mat& canvas, const std::string& text, cv::Point centre, double scale,
                       const cv::Scalar& colour = kBlack) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, 1, &baseline);
  cv::Mat horizontal(size.height + baseline + 2, size.width + 2, CV_8UC3, kWhite);
  cv::putText(horizontal, text, {1, size.height + 1}, kFont, scale, colour, 1, cv::LINE_AA);
  cv::Mat vertical;
  cv::rotate(horizontal, vertical, cv::ROTATE_90_COUNTERCLOCKWISE);
  const cv::Rect target =
      cv::Rect(centre.x - vertical.cols / 2, centre.y - vertical.rows / 2, vertical.cols, vertical.rows) &
      cv::Rect(0, 0, canvas.cols, canvas.rows);
  if (target.area() == 0) return;
  const cv::Rect source(target.x - (centre.x - vertical.cols / 2), target.y - (centre.y - vertical.rows / 2),
                        target.width, target.height);
  cv::Mat mask;
  cv::inRange(vertical(source), kWhite, kWhite, mask);
  cv::bitwise_not(mask, mask);
  vertical(source).copyTo(canvas(target), mask);
}

std::string format_number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", std::abs(value) < 1e-12 ? 0.0 : value);
  return text;
}

// A 1-2-5 step giving about `target` intervals over `span`.
double nice_step(double span, int target) {
  if (!(span > 0)) return 1.0;
  const double raw = span / target;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double normalised = raw / magnitude;
  const double factor = normalised < 1.5 ? 1 : normalised < 3 ? 2 : normalised < 7 ? 5 : 10;
  return factor * magnitude;
}

std::vector<double> ticks_between(double lo, double hi, double step) {
  std::vector<double> ticks;
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step) ticks.push_back(v);
  return ticks;
}

// Integer ticks for the indices 0..count-1.
std::vector<int> index_ticks(int count, int target) {
  const int step = std::max(1, static_cast<int>(std::lround(nice_step(std::max(1, count - 1), target))));
  std::vector<int> ticks;
  for (int i = 0; i < count; i += step) ticks.push_back(i);
  return ticks;
}

void write_png(const std::string& path, const cv::Mat& image) {
  bool written = false;
  try {
    written = cv::imwrite(path, image);
  } catch (const cv::Exception& e) {
    throw Error(ErrorCode::kIo, "cannot write image " + path + ": " + e.what());
  }
  if (!written) throw Error(ErrorCode::kIo, "cannot write image " + path);
}

// A short line segment and its name, one legend entry.
void legend_line(cv::Mat& canvas, cv::Point at, const cv::Scalar& colour, const std::string& name) {
  cv::line(canvas, at, at + cv::Point(22, 0), colour, 2, cv::LINE_AA);
  put_text(canvas, name, at + cv::Point(28, 0), Align::kLeft, kTickScale);
}

void draw_match_marker(cv::Mat& canvas, cv::Point2d centre, double radius, bool confident) {
  const cv::Point c(static_cast<int>(std::lround(centre.x)), static_cast<int>(std::lround(centre.y)));
  const int r = std::max(2, static_cast<int>(std::lround(radius)));
  if (confident) {
    cv::circle(canvas, c, r, kWhite, cv::FILLED, cv::LINE_AA);
    cv::circle(canvas, c, r, kBlack, 1, cv::LINE_AA);
  } else {
    cv::line(canvas, c + cv::Point(-r, -r), c + cv::Point(r, r), kGatedColour, 2, cv::LINE_AA);
    cv::line(canvas, c + cv::Point(-r, r), c + cv::Point(r, -r), kGatedColour, 2, cv::LINE_AA);
  }
}

}  // namespace

void write_progress_plot(const std::string& path, const std::vector<float>& progress,
                         const std::vector<double>& cumulative_reward, const std::string& title) {
  const int width = 800, height = 480;
  const cv::Rect area(70, 60, width - 70 - 80, height - 60 - 55);
  cv::Mat canvas(height, width, CV_8UC3, kWhite);

  const int frames = static_cast<int>(progress.size());
  const double x_span = std::max(1, frames - 1);
  double reward_lo = 0.0, reward_hi = 1.0;
  for (double r : cumulative_reward) {
    reward_lo = std::min(reward_lo, r);
    reward_hi = std::max(reward_hi, r);
  }
  const double reward_step = nice_step(reward_hi - reward_lo, 5);
  reward_lo = std::floor(reward_lo / reward_step) * reward_step;
  reward_hi = std::ceil(reward_hi / reward_step) * reward_step;

  const auto x_of = [&](double frame) { return area.x + frame / x_span * area.width; };
  const auto y_of = [&](double value, double lo, double hi) {
    return area.y + area.height - (value - lo) / (hi - lo) * area.height;
  };

  // Grid and ticks: left axis progress, right axis cumulative reward, bottom axis frames.
  for (double v : ticks_between(0.0, 1.0, 0.2)) {
    const int y = static_cast<int>(std::lround(y_of(v, 0.0, 1.0)));
    cv::line(canvas, {area.x, y}, {area.x + area.width, y}, kGrid, 1);
    cv::line(canvas, {area.x - 4, y}, {area.x, y}, kBlack, 1);
    put_text(canvas, format_number(v), {area.x - 7, y}, Align::kRight, kTickScale, kProgressColour);
  }
  for (double v : ticks_between(reward_lo, reward_hi, reward_step)) {
    const int y = static_cast<int>(std::lround(y_of(v, reward_lo, reward_hi)));
    const int right = area.x + area.width;
    cv::line(canvas, {right, y}, {right + 4, y}, kBlack, 1);
    put_text(canvas, format_number(v), {right + 7, y}, Align::kLeft, kTickScale, kRewardColour);
  }
  for (int frame : index_ticks(std::max(frames, 2), 8)) {
    const int x = static_cast<int>(std::lround(x_of(frame)));
    const int bottom = area.y + area.height;
    cv::line(canvas, {x, area.y}, {x, bottom}, kGrid, 1);
    cv::line(canvas, {x, bottom}, {x, bottom + 4}, kBlack, 1);
    put_text(canvas, std::to_string(frame), {x, bottom + 14}, Align::kCenter, kTickScale);
  }

  const auto polyline = [&](const auto& values, double lo, double hi, const cv::Scalar& colour,
                            int thickness) {
    std::vector<cv::Point> points;
    for (size_t t = 0; t < values.size(); ++t) {
      points.emplace_back(static_cast<int>(std::lround(x_of(static_cast<double>(t)))),
                          static_cast<int>(std::lround(y_of(values[t], lo, hi))));
    }
    if (points.size() == 1) points.push_back(points[0] + cv::Point(area.width, 0));
    cv::polylines(canvas, points, false, colour, thickness, cv::LINE_AA);
  };
  if (frames > 0) {
    // The reward is drawn wider and underneath: in delta mode both curves coincide and stay visible.
    polyline(cumulative_reward, reward_lo, reward_hi, kRewardColour, 4);
    polyline(progress, 0.0, 1.0, kProgressColour, 2);
  }
  cv::rectangle(canvas, area, kBlack, 1);

  // The legend sits between the title and the plot, where it can hide no data.
  legend_line(canvas, {area.x + area.width / 2 - 190, 42}, kProgressColour, "progress p_t (left axis)");
  legend_line(canvas, {area.x + area.width / 2 + 20, 42}, kRewardColour, "cumulative reward (right axis)");

  put_text(canvas, title, {width / 2, 20}, Align::kCenter, kTitleScale);
  put_text(canvas, "frame", {area.x + area.width / 2, height - 18}, Align::kCenter, kLabelScale);
  put_vertical_text(canvas, "progress", {18, area.y + area.height / 2}, kLabelScale, kProgressColour);
  put_vertical_text(canvas, "cumulative reward", {width - 16, area.y + area.height / 2}, kLabelScale,
                    kRewardColour);
  write_png(path, canvas);
}

void write_heatmap(const std::string& path, const Heatmap& heatmap,
                   const std::vector<PathPoint>& matched_path) {
  if (heatmap.rows <= 0 || heatmap.cols <= 0 ||
      heatmap.values.size() != static_cast<size_t>(heatmap.rows) * heatmap.cols) {
    throw Error(ErrorCode::kInternal, "heatmap " + path + " has no cells or a wrong number of values");
  }
  // Cells are drawn at up to 24 px; the matrix area stays between 240 and 640 px on each side.
  const int area_width = std::clamp(heatmap.cols * 24, 240, 640);
  const int area_height = std::clamp(heatmap.rows * 24, 240, 640);
  const int legend_height = matched_path.empty() ? 0 : 40;
  const int width = 80 + area_width + 110;
  const int height = 45 + area_height + 55 + legend_height;
  const cv::Rect area(80, 45, area_width, area_height);
  cv::Mat canvas(height, width, CV_8UC3, kWhite);

  float lo = INFINITY, hi = -INFINITY;
  for (float v : heatmap.values) {
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  if (!(lo <= hi)) {  // no finite value at all
    lo = 0.0f;
    hi = 1.0f;
  }
  if (hi == lo) hi = lo + 1.0f;

  cv::Mat levels(heatmap.rows, heatmap.cols, CV_8U);
  for (int r = 0; r < heatmap.rows; ++r) {
    for (int c = 0; c < heatmap.cols; ++c) {
      const float v = heatmap.values[static_cast<size_t>(r) * heatmap.cols + c];
      const float unit = std::isfinite(v) ? (v - lo) / (hi - lo) : 0.0f;
      levels.at<uint8_t>(r, c) = static_cast<uint8_t>(std::lround(std::clamp(unit, 0.0f, 1.0f) * 255));
    }
  }
  cv::Mat coloured, cells;
  cv::applyColorMap(levels, coloured, cv::COLORMAP_VIRIDIS);
  cv::resize(coloured, cells, area.size(), 0, 0, cv::INTER_NEAREST);
  cells.copyTo(canvas(area));
  cv::rectangle(canvas, area, kBlack, 1);

  const double cell_width = static_cast<double>(area_width) / heatmap.cols;
  const double cell_height = static_cast<double>(area_height) / heatmap.rows;
  for (int c : index_ticks(heatmap.cols, 8)) {
    const int x = static_cast<int>(std::lround(area.x + (c + 0.5) * cell_width));
    const int bottom = area.y + area.height;
    cv::line(canvas, {x, bottom}, {x, bottom + 4}, kBlack, 1);
    put_text(canvas, std::to_string(c), {x, bottom + 14}, Align::kCenter, kTickScale);
  }
  for (int r : index_ticks(heatmap.rows, 8)) {
    const int y = static_cast<int>(std::lround(area.y + (r + 0.5) * cell_height));
    const int64_t name = heatmap.row_names.empty() ? r : heatmap.row_names[r];
    cv::line(canvas, {area.x - 4, y}, {area.x, y}, kBlack, 1);
    put_text(canvas, std::to_string(name), {area.x - 7, y}, Align::kRight, kTickScale);
  }

  const double radius = std::clamp(0.35 * std::min(cell_width, cell_height), 2.0, 6.0);
  for (const PathPoint& point : matched_path) {
    const cv::Point2d centre(area.x + (point.col + 0.5) * cell_width,
                             area.y + (point.row + 0.5) * cell_height);
    draw_match_marker(canvas, centre, radius, point.confident);
  }

  // Colour bar: the map from `hi` (top) to `lo` (bottom), with value ticks.
  const cv::Rect bar(area.x + area.width + 20, area.y, 18, area.height);
  cv::Mat ramp(256, 1, CV_8U), ramp_coloured, ramp_scaled;
  for (int i = 0; i < 256; ++i) ramp.at<uint8_t>(i, 0) = static_cast<uint8_t>(255 - i);
  cv::applyColorMap(ramp, ramp_coloured, cv::COLORMAP_VIRIDIS);
  cv::resize(ramp_coloured, ramp_scaled, bar.size(), 0, 0, cv::INTER_LINEAR);
  ramp_scaled.copyTo(canvas(bar));
  cv::rectangle(canvas, bar, kBlack, 1);
  for (double v : ticks_between(lo, hi, nice_step(hi - lo, 5))) {
    const int y = static_cast<int>(std::lround(bar.y + (hi - v) / (hi - lo) * bar.height));
    cv::line(canvas, {bar.x + bar.width, y}, {bar.x + bar.width + 4, y}, kBlack, 1);
    put_text(canvas, format_number(v), {bar.x + bar.width + 7, y}, Align::kLeft, kTickScale);
  }
  put_text(canvas, "score", {bar.x + bar.width / 2, area.y - 12}, Align::kCenter, kTickScale);

  put_text(canvas, heatmap.title, {area.x + area.width / 2, 18}, Align::kCenter, kTitleScale);
  put_text(canvas, heatmap.col_label, {area.x + area.width / 2, area.y + area.height + 36}, Align::kCenter,
           kLabelScale);
  put_vertical_text(canvas, heatmap.row_label, {22, area.y + area.height / 2}, kLabelScale);
  if (!matched_path.empty()) {
    const int y = area.y + area.height + 58;
    draw_match_marker(canvas, {area.x + 6.0, static_cast<double>(y)}, 5, true);
    put_text(canvas, "confident match j*", {area.x + 16, y}, Align::kLeft, kTickScale);
    draw_match_marker(canvas, {area.x + 6.0, y + 18.0}, 5, false);
    put_text(canvas, "best match below its threshold (gated)", {area.x + 16, y + 18}, Align::kLeft,
             kTickScale);
  }
  write_png(path, canvas);
}

void write_reward_curves(const std::string& path, const std::vector<RewardCurve>& curves,
                         const std::string& title) {
  const int width = 800, height = 480;
  const cv::Rect area(70, 60, width - 70 - 30, height - 60 - 55);
  cv::Mat canvas(height, width, CV_8UC3, kWhite);
  size_t frames = 2;
  double hi = 1.0;
  int successes = 0;
  for (const RewardCurve& c : curves) {
    frames = std::max(frames, c.cumulative_reward.size());
    for (float v : c.cumulative_reward) hi = std::max(hi, static_cast<double>(v));
    successes += c.success;
  }
  const double step = nice_step(hi, 5);
  hi = std::ceil(hi / step) * step;
  const auto x_of = [&](double t) { return area.x + t / static_cast<double>(frames - 1) * area.width; };
  const auto y_of = [&](double v) { return area.y + area.height - v / hi * area.height; };
  for (double v : ticks_between(0.0, hi, step)) {
    const int y = static_cast<int>(std::lround(y_of(v)));
    cv::line(canvas, {area.x, y}, {area.x + area.width, y}, kGrid, 1);
    put_text(canvas, format_number(v), {area.x - 7, y}, Align::kRight, kTickScale);
  }
  for (int t : index_ticks(static_cast<int>(frames), 8)) {
    const int x = static_cast<int>(std::lround(x_of(t)));
    cv::line(canvas, {x, area.y}, {x, area.y + area.height}, kGrid, 1);
    put_text(canvas, std::to_string(t), {x, area.y + area.height + 14}, Align::kCenter, kTickScale);
  }
  // Failures first, so the successes they should stay below are drawn on top.
  for (bool success : {false, true}) {
    for (const RewardCurve& c : curves) {
      if (c.success != success || c.cumulative_reward.empty()) continue;
      std::vector<cv::Point> points;
      for (size_t t = 0; t < c.cumulative_reward.size(); ++t) {
        points.emplace_back(static_cast<int>(std::lround(x_of(static_cast<double>(t)))),
                            static_cast<int>(std::lround(y_of(c.cumulative_reward[t]))));
      }
      cv::polylines(canvas, points, false, success ? kSuccessColour : kFailureColour, 2, cv::LINE_AA);
    }
  }
  cv::rectangle(canvas, area, kBlack, 1);
  legend_line(canvas, {area.x + area.width / 2 - 150, 42}, kSuccessColour,
              "success rollouts (" + std::to_string(successes) + ")");
  legend_line(canvas, {area.x + area.width / 2 + 30, 42}, kFailureColour,
              "failure rollouts (" + std::to_string(curves.size() - successes) + ")");
  put_text(canvas, title, {width / 2, 20}, Align::kCenter, kTitleScale);
  put_text(canvas, "frame", {area.x + area.width / 2, height - 18}, Align::kCenter, kLabelScale);
  put_vertical_text(canvas, "cumulative reward", {18, area.y + area.height / 2}, kLabelScale);
  write_png(path, canvas);
}

}  // namespace rarm::cli
