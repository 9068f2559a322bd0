// SPDX-License-Identifier: Apache-2.0
// Change rebasing (beyond the paper): every frame of an episode becomes the reference's first frame plus what
// has changed since the episode's own first frame. An episode starts where the demonstration starts, so a
// change of appearance that stays put for the whole episode — a highlight on the table, a tint, an object
// left in view — is in the episode's first frame too and cancels out, while what moves is kept. What the
// change covers cannot come back: inside a saturated highlight or behind an occluder the frame shows the
// reference's first frame. Objects that start elsewhere than in the demonstration leave a faint copy where
// they started.
#pragma once

#include <memory>

#include "rarm/frame_transform.h"

namespace rarm {

/// Change rebasing as a frame transform (ReferenceOptions::transforms): frame' = clamp(reference_first +
/// frame − episode_first), per channel and pixel, the reference's first frame resized to the episode's frames
/// (which must all have its first frame's size). Put it after view alignment and before focus.
std::shared_ptr<const FrameTransform> change_rebasing();

}  // namespace rarm
