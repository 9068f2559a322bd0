// SPDX-License-Identifier: Apache-2.0
// Reading a benchmark set's manifest.json (as `rarm-sim benchmark` writes it) into RolloutSets, and the
// manifest of a collection of videos (`rarm-sim play`, ../shared/data/videos) into their folders.
#pragma once

#include <string>
#include <vector>

#include "evaluation.h"

namespace rarm::eval {

/// The manifest lists episodes as {"task", "role": "reference" | "success" | "failure", "video" or
/// "frames_dir"}, paths relative to the manifest's folder (other keys are ignored). Every task needs
/// exactly one reference. Throws rarm::Error naming the manifest and the entry that is wrong.
std::vector<RolloutSet> read_benchmark_manifest(const std::string& path);

/// The sequences of `folder`/manifest.json, an array of {"id": sub-folder of image frames, ...} (other keys
/// are ignored), as paths in manifest order. Throws rarm::Error naming the manifest and a bad entry.
std::vector<std::string> read_video_collection(const std::string& folder);

}  // namespace rarm::eval
