// SPDX-License-Identifier: Apache-2.0
// The rarm-sim subcommands; each returns the process exit status.
#pragma once

namespace rarm::sim::tool {

int cmd_list(int argc, char** argv);
int cmd_render(int argc, char** argv);
int cmd_benchmark(int argc, char** argv);
int cmd_timing(int argc, char** argv);
int cmd_play(int argc, char** argv);

}  // namespace rarm::sim::tool
