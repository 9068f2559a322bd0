// SPDX-License-Identifier: Apache-2.0
// rarm-sim list: the tasks and their policies.
#include <cstdio>
#include <string>

#include "commands.h"
#include "options.h"
#include "rarm/sim/policy.h"

namespace rarm::sim::tool {

int cmd_list(int argc, char** argv) {
  Options(argc, argv, 2, {}, {});
  for (TaskId task : kAllTasks) {
    std::printf("%s (%s)\n  progress: %s\n", std::string(task_name(task)).c_str(), std::string(scene_xml(task)).c_str(),
                std::string(progress_definition(task)).c_str());
    for (const PolicyInfo& policy : policies_for(task))
      std::printf("  %-18s %-13s %s\n", policy.name.c_str(),
                  std::string(failure_mode_name(policy.failure_mode)).c_str(), policy.description.c_str());
  }
  return 0;
}

}  // namespace rarm::sim::tool
