// SPDX-License-Identifier: Apache-2.0
// rarm::FrameTransform: the extension point through which options beyond the paper (rarm/experimental/) change
// frames before the model sees them. A Reference made with transforms (ReferenceOptions::transforms) prepares
// each from the demonstration's frames, and only then: a reference without them pays for none. Every session
// on that reference applies them, in order, to each frame a scored clip will hold, each set from the episode's
// first frame. A transform works on frames alone, so `rarm eval` applies the same transforms for every
// comparator, the pixel baseline included.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "rarm/frame.h"

namespace rarm {

/// Immutable and shareable.
class FrameTransform {
 public:
  /// What the transform keeps of one demonstration, computed once by `prepare`. Immutable, shared by every
  /// episode matched to that demonstration.
  class Demonstration {
   public:
    virtual ~Demonstration() = default;
    /// One of the demonstration's own frames as the model sees it through this transform, in `buffer` (resized
    /// as needed) or pointing into `frame` itself. Most transforms map rollouts to the demonstration and leave
    /// its frames as they are (the default); one that crops every frame crops these too.
    virtual FrameView demonstration_frame(const FrameView& frame, std::vector<uint8_t>& buffer) const;
  };

  /// One episode's state. Not thread-safe, like a session.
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
  /// What the transform does, for messages and listings: "colour matching". Its errors start with it.
  virtual const char* name() const = 0;
  /// What `open` needs of the demonstration `frames` (time order, already validated). Throws rarm::Error
  /// saying why when the transform cannot work with this demonstration (e.g. a first frame without contrast).
  virtual std::shared_ptr<const Demonstration> prepare(const std::vector<FrameView>& frames) const = 0;
  /// The state of one episode matched to `demonstration`, which this transform's `prepare` made and which
  /// outlives the episode.
  virtual std::unique_ptr<Episode> open(const Demonstration& demonstration) const = 0;
};

/// A transform with what it prepared of one demonstration: how a Reference keeps its transforms.
struct PreparedTransform {
  std::shared_ptr<const FrameTransform> transform;
  std::shared_ptr<const FrameTransform::Demonstration> demonstration;
};

/// Prepares each of `transforms` from `frames`, in order. Throws rarm::Error(kArgument) for a null transform,
/// and what a transform's `prepare` throws.
std::vector<PreparedTransform> prepare_transforms(const std::vector<std::shared_ptr<const FrameTransform>>& transforms,
                                                  const std::vector<FrameView>& frames);

/// One episode's states of `prepared`, in order, and the buffers between them: applies them all to each frame.
class EpisodeTransforms {
 public:
  explicit EpisodeTransforms(const std::vector<PreparedTransform>& prepared);

  bool empty() const noexcept { return episodes_.empty(); }
  size_t size() const noexcept { return episodes_.size(); }
  const FrameTransform::Episode& episode(size_t i) const { return *episodes_.at(i); }
  /// Frame `frame` through every transform in order, the last result in `out` or pointing into `frame`; with
  /// `first`, each transform is (re)set from the frame as the ones before it left it. Throws what a transform
  /// throws when it cannot be set from the frame.
  FrameView apply(const FrameView& frame, bool first, std::vector<uint8_t>& out);

 private:
  std::vector<std::unique_ptr<FrameTransform::Episode>> episodes_;
  std::vector<std::vector<uint8_t>> between_;
};

}  // namespace rarm
