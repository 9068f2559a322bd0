// SPDX-License-Identifier: Apache-2.0
#include "rarm/experimental/overlay_repair.h"

#include <algorithm>
#include <cstdlib>

#include <opencv2/imgproc.hpp>

#include "model/preprocess.h"
#include "util/check.h"

namespace rarm {
namespace {

// `mask` (CV_8U, 0/1) with every region it encloses added: what the border cannot reach through zeros.
void fill_holes(cv::Mat& mask) {
  cv::Mat outside;
  cv::copyMakeBorder(mask, outside, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::floodFill(outside, cv::Point(0, 0), cv::Scalar(2));
  const cv::Mat inner = outside(cv::Rect(1, 1, mask.cols, mask.rows));
  mask.setTo(1, inner == 0);
}

void check_options(const OverlayRepairOptions& o) {
  RARM_CHECK(o.level >= 0 && o.level < 255, ErrorCode::kArgument, "overlay repair: level must be in [0, 255), got ",
             o.level);
  RARM_CHECK(o.grow >= 0 && o.grow <= 64, ErrorCode::kArgument, "overlay repair: grow must be in [0, 64], got ",
             o.grow);
  RARM_CHECK(o.min_area >= 0 && o.min_area <= 1, ErrorCode::kArgument,
             "overlay repair: min_area must be in [0, 1], got ", o.min_area);
}

// `frame` with every pixel under `mask` taken from `fill` (RGB, the frame's size), packed, in the frame's channel
// order, into `buffer`.
FrameView repaired(const FrameView& frame, const std::vector<uint8_t>& mask, const Image& fill,
                   std::vector<uint8_t>& buffer) {
  const size_t packed = static_cast<size_t>(frame.width) * 3;
  const size_t stride = frame.row_stride ? frame.row_stride : packed;
  buffer.resize(packed * frame.height);
  const bool bgr = frame.format == PixelFormat::kBGR;
  for (int y = 0; y < frame.height; ++y) {
    const uint8_t* in = frame.data + static_cast<size_t>(y) * stride;
    uint8_t* out = buffer.data() + static_cast<size_t>(y) * packed;
    std::copy(in, in + packed, out);
    for (int x = 0; x < frame.width; ++x) {
      const size_t p = static_cast<size_t>(y) * frame.width + x;
      if (!mask[p]) continue;
      for (int c = 0; c < 3; ++c) out[3 * x + c] = fill.rgb[3 * p + (bgr ? 2 - c : c)];
    }
  }
  return FrameView{buffer.data(), frame.width, frame.height, 0, frame.format};
}

}  // namespace

std::vector<uint8_t> find_overlay(const std::vector<Image>& demonstration, const FrameView& first_frame,
                                  const OverlayRepairOptions& options) {
  check_options(options);
  validate_frame(first_frame);
  RARM_CHECK(!demonstration.empty(), ErrorCode::kArgument, "overlay repair: the demonstration has no frames");
  const int w = first_frame.width, h = first_frame.height;
  for (size_t t = 0; t < demonstration.size(); ++t) {
    RARM_CHECK(demonstration[t].width == w && demonstration[t].height == h, ErrorCode::kArgument,
               "overlay repair: demonstration frame ", t, " is ", demonstration[t].width, "x",
               demonstration[t].height, " but the episode's first frame is ", w, "x", h);
  }
  const Image first = image_of(first_frame);
  // Per pixel, the least difference (its largest channel's) to any demonstration frame.
  std::vector<uint8_t> unlike(static_cast<size_t>(w) * h, 255);
  for (const Image& frame : demonstration) {
    for (size_t p = 0; p < unlike.size(); ++p) {
      int d = 0;
      for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(frame.rgb[3 * p + c] - first.rgb[3 * p + c]));
      unlike[p] = static_cast<uint8_t>(std::min<int>(unlike[p], d));
    }
  }
  cv::Mat mask(h, w, CV_8U);
  for (size_t p = 0; p < unlike.size(); ++p) mask.data[p] = unlike[p] > options.level ? 1 : 0;
  cv::morphologyEx(mask, mask, cv::MORPH_OPEN, cv::Mat::ones(3, 3, CV_8U));   // specks
  cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, cv::Mat::ones(5, 5, CV_8U));  // cracks
  fill_holes(mask);
  if (options.grow > 0) {
    const int side = 2 * options.grow + 1;
    cv::dilate(mask, mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(side, side)));
  }
  const double area = static_cast<double>(cv::countNonZero(mask)) / (static_cast<double>(w) * h);
  if (area < options.min_area || area == 0) return {};
  return std::vector<uint8_t>(mask.data, mask.data + unlike.size());
}

struct OverlayRepairSession::State {
  std::shared_ptr<const Model> model;
  std::vector<Image> demonstration;  // RGB copies
  ReferenceOptions reference_options;
  SessionOptions session_options;
  OverlayRepairOptions repair;
  std::unique_ptr<ThreadPool> own_pool;
  std::shared_ptr<const Reference> plain;  // the demonstration as it is
  // This episode's: the mask (empty: none), the reference scored against and its session.
  std::vector<uint8_t> mask;
  std::shared_ptr<const Reference> reference;
  std::unique_ptr<RewardSession> session;
  std::vector<uint8_t> buffer;

  // Sets the episode's overlay, reference and session from its first frame (the reset session stays where the
  // reference does); changes nothing when it throws.
  void start(const FrameView& first) {
    std::vector<uint8_t> found = find_overlay(demonstration, first, repair);
    std::shared_ptr<const Reference> chosen = plain;
    if (!found.empty()) {
      std::vector<Image> repaired_demonstration;
      for (const Image& frame : demonstration) {
        Image& copy = repaired_demonstration.emplace_back(Image{frame.width, frame.height, {}});
        repaired(frame.view(), found, demonstration.front(), copy.rgb);
      }
      chosen = Reference::from_frames(model, views_of(repaired_demonstration), reference_options);
    }
    if (chosen != reference) {
      auto fresh = std::make_unique<RewardSession>(chosen, session_options);
      reference = std::move(chosen);
      session = std::move(fresh);
    }
    mask = std::move(found);
  }

  // `frame` (valid) as the session gets it: repaired under the mask. Throws, naming the sizes, for a frame of another
  // size.
  FrameView as_given(const FrameView& frame, std::vector<uint8_t>& out) const {
    const Image& first = demonstration.front();
    RARM_CHECK(frame.width == first.width && frame.height == first.height, ErrorCode::kArgument,
               "overlay repair: the frame is ", frame.width, "x", frame.height, " but the demonstration's frames are ",
               first.width, "x", first.height);
    return mask.empty() ? frame : repaired(frame, mask, first, out);
  }
};

OverlayRepairSession::OverlayRepairSession(std::shared_ptr<const Model> model,
                                           const std::vector<FrameView>& demonstration,
                                           const ReferenceOptions& reference_options,
                                           const SessionOptions& session_options, const OverlayRepairOptions& repair)
    : state_(std::make_unique<State>()) {
  check_options(repair);
  RARM_CHECK(!demonstration.empty(), ErrorCode::kArgument, "overlay repair: the demonstration has no frames");
  State& s = *state_;
  for (size_t f = 0; f < demonstration.size(); ++f) {
    validate_numbered_frame(demonstration[f], f, "reference frame");
    RARM_CHECK(demonstration[f].width == demonstration[0].width && demonstration[f].height == demonstration[0].height,
               ErrorCode::kArgument, "overlay repair: reference frame ", f, " is ", demonstration[f].width, "x",
               demonstration[f].height, " but frame 0 is ", demonstration[0].width, "x", demonstration[0].height);
    s.demonstration.push_back(image_of(demonstration[f]));
  }
  s.model = model;
  s.repair = repair;
  s.reference_options = reference_options;
  s.session_options = session_options;
  if (!session_options.pool) {  // one pool for every episode's session and repaired reference
    s.own_pool = std::make_unique<ThreadPool>(session_options.n_threads);
    s.session_options.pool = s.own_pool.get();
  }
  if (!reference_options.pool) s.reference_options.pool = s.session_options.pool;
  s.reference_options.progress = nullptr;  // reported for the demonstration's encoding only
  ReferenceOptions first = s.reference_options;
  first.progress = reference_options.progress;
  s.plain = Reference::from_frames(std::move(model), demonstration, first);
  s.reference = s.plain;
  s.session = std::make_unique<RewardSession>(s.plain, s.session_options);
}

OverlayRepairSession::~OverlayRepairSession() = default;
OverlayRepairSession::OverlayRepairSession(OverlayRepairSession&&) noexcept = default;
OverlayRepairSession& OverlayRepairSession::operator=(OverlayRepairSession&&) noexcept = default;

Step OverlayRepairSession::push(const FrameView& frame) {
  State& s = *state_;
  validate_frame(frame);
  if (s.session->frames_seen() == 0) s.start(frame);
  return s.session->push(s.as_given(frame, s.buffer));
}

std::vector<Step> OverlayRepairSession::push_all(const std::vector<FrameView>& frames) {
  State& s = *state_;
  if (frames.empty()) return {};
  for (size_t f = 0; f < frames.size(); ++f) validate_numbered_frame(frames[f], f, "frame");
  if (s.session->frames_seen() == 0) s.start(frames.front());
  std::vector<std::vector<uint8_t>> buffers(frames.size());
  std::vector<FrameView> given;
  for (size_t f = 0; f < frames.size(); ++f) given.push_back(s.as_given(frames[f], buffers[f]));
  return s.session->push_all(given);
}

void OverlayRepairSession::reset() { state_->session->reset(); }

float OverlayRepairSession::progress() const noexcept { return state_->session->progress(); }
int64_t OverlayRepairSession::frames_seen() const noexcept { return state_->session->frames_seen(); }
double OverlayRepairSession::overlay_area() const noexcept {
  const std::vector<uint8_t>& mask = state_->mask;
  if (state_->session->frames_seen() == 0 || mask.empty()) return 0.0;
  return static_cast<double>(std::count(mask.begin(), mask.end(), 1)) / static_cast<double>(mask.size());
}
const std::shared_ptr<const Reference>& OverlayRepairSession::reference() const noexcept {
  return state_->reference;
}

}  // namespace rarm
