// SPDX-License-Identifier: Apache-2.0
#include "benchmark_manifest.h"

#include <filesystem>
#include <fstream>
#include <map>

#include <nlohmann/json.hpp>

#include "rarm/error.h"

namespace rarm::eval {

std::vector<RolloutSet> read_benchmark_manifest(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(ErrorCode::kIo, path + ": cannot open the benchmark manifest");
  const nlohmann::json manifest = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (manifest.is_discarded() || !manifest.contains("episodes") || !manifest["episodes"].is_array()) {
    throw Error(ErrorCode::kFormat, path + ": not a benchmark manifest (needs an \"episodes\" array)");
  }
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  std::vector<RolloutSet> sets;
  std::map<std::string, size_t> index;
  size_t entry = 0;
  for (const nlohmann::json& e : manifest["episodes"]) {
    const std::string where = path + ": episode " + std::to_string(entry++);
    for (const char* key : {"task", "role"}) {
      if (!e.contains(key) || !e[key].is_string()) {
        throw Error(ErrorCode::kFormat, where + " has no string \"" + key + "\"");
      }
    }
    // rarm-sim writes "video" (mp4) and/or "frames_dir" (an image folder); either will do.
    const char* source = e.contains("video") ? "video" : "frames_dir";
    if (!e.contains(source) || !e[source].is_string()) {
      throw Error(ErrorCode::kFormat, where + " has neither a \"video\" nor a \"frames_dir\" path");
    }
    const std::string task = e["task"], role = e["role"];
    const std::string video = (folder / e[source].get<std::string>()).string();
    auto [it, added] = index.emplace(task, sets.size());
    if (added) sets.push_back(RolloutSet{task, "", {}, {}});
    RolloutSet& set = sets[it->second];
    if (role == "reference") {
      if (!set.reference.empty()) throw Error(ErrorCode::kFormat, where + ": a second reference of " + task);
      set.reference = video;
    } else if (role == "success") {
      set.successes.push_back(video);
    } else if (role == "failure") {
      set.failures.push_back(video);
    } else {
      throw Error(ErrorCode::kFormat, where + ": unknown role \"" + role + "\"");
    }
  }
  for (const RolloutSet& s : sets) {
    if (s.reference.empty()) throw Error(ErrorCode::kFormat, path + ": task " + s.task + " has no reference");
  }
  return sets;
}

std::vector<std::string> read_video_collection(const std::string& folder) {
  const std::string path = (std::filesystem::path(folder) / "manifest.json").string();
  std::ifstream in(path);
  if (!in) throw Error(ErrorCode::kIo, path + ": cannot open the video collection's manifest");
  const nlohmann::json manifest = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (manifest.is_discarded() || !manifest.is_array()) {
    throw Error(ErrorCode::kFormat, path + ": not a video collection manifest (needs an array of {\"id\": ...})");
  }
  std::vector<std::string> videos;
  for (size_t i = 0; i < manifest.size(); ++i) {
    const nlohmann::json& e = manifest[i];
    if (!e.is_object() || !e.contains("id") || !e["id"].is_string()) {
      throw Error(ErrorCode::kFormat, path + ": entry " + std::to_string(i) + " has no string \"id\"");
    }
    videos.push_back((std::filesystem::path(folder) / e["id"].get<std::string>()).string());
  }
  return videos;
}

}  // namespace rarm::eval
