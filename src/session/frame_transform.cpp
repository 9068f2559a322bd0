// SPDX-License-Identifier: Apache-2.0
#include "rarm/frame_transform.h"

#include "rarm/error.h"
#include "util/check.h"

namespace rarm {

FrameView FrameTransform::Demonstration::demonstration_frame(const FrameView& frame, std::vector<uint8_t>&) const {
  return frame;
}

std::vector<PreparedTransform> prepare_transforms(const std::vector<std::shared_ptr<const FrameTransform>>& transforms,
                                                  const std::vector<FrameView>& frames) {
  std::vector<PreparedTransform> prepared;
  for (size_t i = 0; i < transforms.size(); ++i) {
    RARM_CHECK(transforms[i] != nullptr, ErrorCode::kArgument, "frame transform ", i, " is null");
    prepared.push_back({transforms[i], transforms[i]->prepare(frames)});
  }
  return prepared;
}

EpisodeTransforms::EpisodeTransforms(const std::vector<PreparedTransform>& prepared) {
  for (const PreparedTransform& p : prepared) episodes_.push_back(p.transform->open(*p.demonstration));
  between_.resize(episodes_.size());
}

FrameView EpisodeTransforms::apply(const FrameView& frame, bool first, std::vector<uint8_t>& out) {
  FrameView view = frame;
  for (size_t i = 0; i < episodes_.size(); ++i) {
    std::vector<uint8_t>& buffer = i + 1 < episodes_.size() ? between_[i] : out;
    if (first) episodes_[i]->start(view);
    view = episodes_[i]->apply(view, buffer);
  }
  return view;
}

}  // namespace rarm
