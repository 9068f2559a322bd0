// SPDX-License-Identifier: Apache-2.0
// rarm adapt: fine-tunes a checkpoint's clip encoder and comparator on one reference demonstration. The
// training lives on the PyTorch side (tools/train/adapt.py); this command runs it as a child process and
// then checks that the runtime loads the checkpoint it wrote.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "commands.h"
#include "pipeline.h"
#include "rarm/error.h"

namespace rarm::cli {
namespace {

namespace fs = std::filesystem;

constexpr const char* kDefaultPython = "/usr/bin/python3";

// The tools/ folder holding train/adapt.py: $RARM_TOOLS_DIR, else the source tree this binary was built from.
fs::path tools_dir() {
  const char* env = std::getenv("RARM_TOOLS_DIR");
  const bool from_env = env && *env;
  const fs::path dir = fs::absolute(from_env ? fs::path(env) : fs::path(RARM_SOURCE_TOOLS_DIR));
  if (!fs::is_regular_file(dir / "train" / "adapt.py")) {
    throw Error(ErrorCode::kIo, "rarm adapt runs the training tools, but " +
                                    (dir / "train" / "adapt.py").string() + " (from " +
                                    (from_env ? "$RARM_TOOLS_DIR" : "the source tree rarm was built from") +
                                    ") does not exist; set RARM_TOOLS_DIR to the tools/ folder of a rarm "
                                    "source tree");
  }
  return dir;
}

std::string python_interpreter() {
  const char* env = std::getenv("RARM_PYTHON");
  const bool from_env = env && *env;
  const std::string python = from_env ? env : kDefaultPython;
  if (access(python.c_str(), X_OK) != 0) {
    throw Error(ErrorCode::kIo, "rarm adapt runs PyTorch with " + python + " (" +
                                    (from_env ? "$RARM_PYTHON" : "the default") +
                                    "), which is not an executable file; set RARM_PYTHON to a Python 3 "
                                    "interpreter that has torch");
  }
  return python;
}

// Reads `fd` to its end.
std::string read_all(int fd) {
  std::string text;
  char buffer[4096];
  for (;;) {
    const ssize_t n = read(fd, buffer, sizeof buffer);
    if (n > 0) {
      text.append(buffer, static_cast<size_t>(n));
    } else if (n == 0 || errno != EINTR) {
      return text;
    }
  }
}

// Runs `argv` (argv[0] an executable's path; no shell, so any characters in the arguments are safe) in
// `cwd` and returns its exit status, 128 + the signal's number when a signal ended it. With `quiet` its
// stdout and stderr are held back and written to stderr only if it fails.
int run_process(const std::vector<std::string>& argv, const fs::path& cwd, bool quiet) {
  std::vector<char*> pointers;
  for (const std::string& arg : argv) pointers.push_back(const_cast<char*>(arg.c_str()));
  pointers.push_back(nullptr);

  int output[2] = {-1, -1};  // the child's stdout and stderr, when held back
  if (quiet && pipe2(output, O_CLOEXEC) != 0) {
    throw Error(ErrorCode::kIo, std::string("cannot create a pipe: ") + std::strerror(errno));
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addchdir_np(&actions, cwd.c_str());
  if (quiet) {
    posix_spawn_file_actions_adddup2(&actions, output[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&actions, output[1], STDERR_FILENO);
  }
  pid_t pid = 0;
  const int spawn_error = posix_spawn(&pid, argv[0].c_str(), &actions, nullptr, pointers.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  std::string held_back;
  if (quiet) {
    close(output[1]);  // the child has its own copy: the pipe reaches EOF when the child exits
    if (spawn_error == 0) held_back = read_all(output[0]);
    close(output[0]);
  }
  if (spawn_error != 0) {
    throw Error(ErrorCode::kIo,
                "cannot run " + argv[0] + " in " + cwd.string() + ": " + std::strerror(spawn_error));
  }

  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      throw Error(ErrorCode::kIo, std::string("waiting for ") + argv[0] + ": " + std::strerror(errno));
    }
  }
  const int exit_status = WIFSIGNALED(status) ? 128 + WTERMSIG(status) : WEXITSTATUS(status);
  if (exit_status != 0) std::fputs(held_back.c_str(), stderr);
  return exit_status;
}

// A path as the child, running in another folder, must see it.
std::string absolute(const std::string& path) { return fs::absolute(path).string(); }

}  // namespace

int run_adapt(const std::vector<std::string>& argv) {
  ArgParser parser("adapt",
                   "Fine-tunes a checkpoint on one reference demonstration: the frame encoder stays frozen,\n"
                   "the clip encoder and the comparator are trained to localise the reference's own clips\n"
                   "(augmented) while telling them from other videos' clips. Writes a new checkpoint.",
                   "--reference REF --out CHECKPOINT [options]");
  parser.add_option("reference", "REF", "the demonstration to adapt to: a video file or a folder of images");
  parser.add_option("model", "PATH",
                    "checkpoint to start from (default: $RARM_MODEL, else the installed or source-tree "
                    "default model)");
  parser.add_option("out", "CHECKPOINT", "where to write the adapted checkpoint (.safetensors)");
  parser.add_option("minutes", "X", "wall-clock budget in minutes (default: train.adapt's)");
  parser.add_option("steps", "N", "a fixed number of training steps instead of --minutes");
  parser.add_option("data", "LIST",
                    "comma-separated folders of other videos (DIR or DIR:WEIGHT, with a manifest.json): the "
                    "negatives and rehearsal anchors (default: train.adapt's)");
  parser.add_option("threads", "N", "threads for PyTorch (default: one per core)");
  parser.add_flag("quiet", "show train.adapt's progress and summary only if it fails");
  parser.set_epilog(std::string("Runs $RARM_PYTHON (default ") + kDefaultPython +
                    ") -m train.adapt in $RARM_TOOLS_DIR (default " + RARM_SOURCE_TOOLS_DIR +
                    ")\nand exits with its status.");
  const ParsedArgs args = parser.parse(argv);
  if (args.help_requested()) {
    std::fputs(parser.help().c_str(), stdout);
    return 0;
  }
  const std::string reference = args.require("reference");
  const std::string out = args.require("out");
  if (args.has("minutes") && args.has("steps")) throw UsageError("give --minutes or --steps, not both");
  const std::optional<double> minutes = args.get_double("minutes");
  if (minutes && *minutes <= 0) {
    throw UsageError("--minutes needs a number > 0, not '" + args.get("minutes") + "'");
  }
  const int steps = args.get_int("steps", 0, 1);
  const std::vector<std::string> data = split_list(args.get("data"));
  if (args.has("data") && data.empty()) throw UsageError("--data needs at least one folder");
  const int threads = thread_count(args);

  if (!fs::exists(reference)) throw Error(ErrorCode::kIo, reference + ": no such file or folder");
  // Checked here rather than after minutes of training.
  if (!fs::is_directory(fs::absolute(out).parent_path())) {
    throw Error(ErrorCode::kIo, "cannot write " + out + ": its folder does not exist");
  }
  const auto start = load_model(args.get("model"));  // a bad checkpoint fails here, before PyTorch starts
  const fs::path tools = tools_dir();
  std::vector<std::string> command = {python_interpreter(), "-m", "train.adapt",
                                      "--reference", absolute(reference),
                                      "--model", absolute(start->path()),
                                      "--out", absolute(out),
                                      "--threads", std::to_string(threads)};
  if (minutes) {
    char text[32];
    std::snprintf(text, sizeof text, "%.9g", *minutes);
    command.insert(command.end(), {"--minutes", text});
  }
  if (steps > 0) command.insert(command.end(), {"--steps", std::to_string(steps)});
  // "DIR:WEIGHT" made absolute keeps its weight: train.adapt splits at the last colon.
  for (const std::string& folder : data) command.insert(command.end(), {"--data", absolute(folder)});

  const int status = run_process(command, tools, args.has("quiet"));
  if (status != 0) {
    std::fprintf(stderr, "rarm adapt: train.adapt failed with exit status %d\n", status);
    return status;
  }
  const auto adapted = Model::load(out);
  std::printf("adapted model %s (%lld parameters, loads in the runtime)\n", adapted->path().c_str(),
              static_cast<long long>(adapted->parameter_count()));
  return 0;
}

}  // namespace rarm::cli
