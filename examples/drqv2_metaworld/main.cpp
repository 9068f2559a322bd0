// SPDX-License-Identifier: Apache-2.0
// drqv2-metaworld: trains DrQ-v2 on one Meta-World task with one reward source and logs its learning curve.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "args.h"
#include "trainer.h"

namespace {

using rarm::cli::ArgParser;
using rarm::cli::ParsedArgs;

ArgParser make_parser() {
  ArgParser parser("drqv2-metaworld", "DrQ-v2 on a Meta-World task, rewarded by RARM or a baseline.",
                   "--task TASK --reward REWARD --out DIR [options]");
  parser.add_option("task", "TASK", "drawer-open, button-press-wall, coffee-pull or soccer",
                    {"drawer-open", "button-press-wall", "coffee-pull", "soccer"});
  parser.add_option("reward", "REWARD", "the training reward: " + rarm::drqv2::reward_list(),
                    rarm::drqv2::reward_names());
  parser.add_option("out", "DIR", "where config.json, train.csv, eval.csv and checkpoint/ go; a run resumes there");
  parser.add_option("obs", "KIND", "the agent's observation: state (default) or pixels", {"state", "pixels"});
  parser.add_option("assets", "DIR", "Meta-World's assets folder (default $RARM_METAWORLD_ASSETS)");
  parser.add_option("model", "FILE", "the reward model checkpoint (default: the shipped model)");
  parser.add_option("reference", "VIDEO", "the demonstration (default: the scripted success on seed 900)");
  parser.add_option("track-pace", "P", "rarm rewards: match tracking pace (default 2; 0 = the paper's argmax)");
  parser.add_option("pixel-slack", "K", "the pixels reward's slack in units of its score spread (default 2.25)");
  parser.add_flag("plus-success", "add the sparse success reward to the source's, as the paper does");
  parser.add_option("envs", "N", "environments stepped in lock-step, scored in one batch (default 1)");
  parser.add_option("env-steps", "N", "the budget in env steps over all envs (default 200000)");
  parser.add_option("episode-steps", "N", "env steps per episode (default 250)");
  parser.add_option("action-repeat", "N", "env steps per agent step (default 2)");
  parser.add_option("seed-frames", "N", "env steps before the first update (default 4000)");
  parser.add_option("exploration-steps", "N", "agent steps of uniform random actions (default 2000)");
  parser.add_option("stddev-schedule", "S", "exploration sigma: linear(init,final,agent steps) or a number "
                                            "(default linear(1.0,0.1,100000))");
  parser.add_option("hidden", "N", "hidden units of the actor and critics (default 1024 on pixels, 256 on state)");
  parser.add_option("batch", "N", "batch size (default 256)");
  parser.add_option("lr", "X", "Adam learning rate (default 1e-4)");
  parser.add_option("eval-every", "N", "env steps between evaluations (default 10000)");
  parser.add_option("eval-episodes", "N", "deterministic episodes per evaluation (default 10)");
  parser.add_option("checkpoint-every", "N", "env steps between checkpoints (default 20000)");
  parser.add_option("trace-every", "K", "every K-th training episode goes step by step into traces.csv "
                                       "(default 50; 0 = none)");
  parser.add_option("threads", "N", "threads for torch and the reward model (default 1)");
  parser.add_option("seed", "N", "the run's seed (default 1)");
  parser.add_flag("quiet", "no progress lines");
  parser.set_epilog(
      "Example: drqv2-metaworld --task drawer-open --reward rarm --seed 1 --out runs/drawer-open/rarm/1\n"
      "Progress lines on stderr show ms per agent step spent in simulation, rendering, reward, acting and updates.");
  return parser;
}

rarm::drqv2::TrainConfig config_from(const ParsedArgs& args) {
  using rarm::drqv2::LinearSchedule;
  rarm::drqv2::TrainConfig config;
  config.env.task = rarm::sim::parse_task(args.require("task"));
  config.reward = args.require("reward");
  config.out = args.require("out");
  const char* assets = std::getenv("RARM_METAWORLD_ASSETS");
  config.assets = args.get("assets", assets ? assets : "");
  if (config.assets.empty()) throw rarm::cli::UsageError("give --assets or set $RARM_METAWORLD_ASSETS");
  config.env.pixel_observations = args.get("obs", "state") == "pixels";
  config.model_path = args.get("model");
  config.reference_path = args.get("reference");
  config.track_pace = args.get_double("track-pace").value_or(2.0);
  config.pixel_slack = args.get_double("pixel-slack").value_or(2.25);
  config.plus_success = args.has("plus-success");
  config.envs = args.get_int("envs", 1, 1);
  config.env_steps = args.get_int("env-steps", 200000, 1);
  config.env.episode_env_steps = args.get_int("episode-steps", 250, 2);
  config.env.action_repeat = args.get_int("action-repeat", 2, 1);
  config.seed_frames = args.get_int("seed-frames", 4000, 0);
  config.agent.exploration_steps = args.get_int("exploration-steps", 2000, 0);
  config.agent.stddev = LinearSchedule::parse(args.get("stddev-schedule", "linear(1.0,0.1,100000)"));
  config.agent.hidden_dim = args.get_int("hidden", config.env.pixel_observations ? 1024 : 256, 1);
  config.batch_size = args.get_int("batch", 256, 1);
  config.agent.learning_rate = args.get_double("lr").value_or(1e-4);
  config.eval_every = args.get_int("eval-every", 10000, 1);
  config.eval_episodes = args.get_int("eval-episodes", 10, 1);
  config.checkpoint_every = args.get_int("checkpoint-every", 20000, 1);
  config.trace_every = args.get_int("trace-every", 50, 0);
  config.threads = args.get_int("threads", 1, 1);
  config.seed = uint64_t(args.get_int("seed", 1, 0));
  return config;
}

void print_progress(const rarm::drqv2::Progress& p) {
  const auto& ms = p.ms_per_agent_step;
  std::fprintf(stderr,
               "env steps %lld/%lld (%.0f%%) | episodes %lld | train success %.1f | eval success %s | "
               "%.0f agent steps/s | ms/step sim %.2f render %.2f reward %.2f act %.2f update %.2f | "
               "critic %.3g actor %.3g\n",
               (long long)p.env_steps, (long long)p.budget, 100.0 * double(p.env_steps) / double(p.budget),
               (long long)p.episodes, p.recent_success,
               p.last_eval_success < 0 ? "-" : std::to_string(p.last_eval_success).substr(0, 4).c_str(),
               p.agent_steps_per_second, ms.sim, ms.render, ms.reward, ms.act, ms.update, p.last_update.critic_loss,
               p.last_update.actor_loss);
}

}  // namespace

int main(int argc, char** argv) {
  const ArgParser parser = make_parser();
  try {
    const ParsedArgs args = parser.parse(std::vector<std::string>(argv + 1, argv + argc));
    if (args.help_requested()) {
      std::cout << parser.help();
      return 0;
    }
    rarm::drqv2::TrainConfig config = config_from(args);
    rarm::drqv2::set_torch_threads(config.threads);
    rarm::drqv2::Trainer trainer(config);
    trainer.run(args.has("quiet") ? std::function<void(const rarm::drqv2::Progress&)>{} : print_progress);
    const auto& evals = trainer.evaluations();
    std::printf("final eval success %.2f, final progress %.2f (%s)\n", evals.back().success_rate,
                evals.back().mean_final_progress, config.out.string().c_str());
    trainer.write_summary();
    return 0;
  } catch (const rarm::cli::UsageError& e) {
    std::cerr << "drqv2-metaworld: " << e.what() << "\n(see --help)\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "drqv2-metaworld: " << e.what() << "\n";
    return 1;
  }
}
