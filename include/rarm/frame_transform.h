// SPDX-License-Identifier: Apache-2.0
// rarm::FrameTransform: the extension point through which options beyond the paper (rarm/experimental/) change
// every frame of an episode before the model sees it. A transform is set from the episode's first frame and
// applied to each frame a scored clip will hold; a session applies its transforms in order.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "rarm/frame.h"

namespace rarm {

class Reference;

/// Immutable and shareable: `open` gives each session its own episode state.
class FrameTransform {
 public:
  /// One session's state. Not thread-safe, like the session.
  class Episode {
   public:
    virtual ~Episode() = default;
    /// Sets the map from the episode's first frame (as the transforms before this one left it). Throws
    /// rarm::Error naming the frame when no map can be set from it.
    virtual void start(const FrameView& first_frame) = 0;
    /// `frame` transformed, in `buffer` (resized as needed) or pointing into `frame` itself.
    virtual FrameView apply(const FrameView& frame, std::vector<uint8_t>& buffer) const = 0;
  };

  virtual ~FrameTransform() = default;
  /// The state of one session rewarded against `reference`. Throws rarm::Error naming the reference when
  /// the transform cannot work with it (e.g. a reference frame without contrast).
  virtual std::unique_ptr<Episode> open(const Reference& reference) const = 0;
};

}  // namespace rarm
