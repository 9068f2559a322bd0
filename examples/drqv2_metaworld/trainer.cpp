// SPDX-License-Identifier: Apache-2.0
#include "trainer.h"

#include <chrono>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <rarm/video.h>

#include "demonstration.h"

namespace rarm::drqv2 {
namespace {

using Clock = std::chrono::steady_clock;
using json = nlohmann::json;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// Seeds of training episodes, evaluation episodes and the demonstration never meet, and none is a benchmark
// seed (rarm-sim's benchmark plan uses 1000-4010).
uint64_t training_seed(uint64_t run_seed, int64_t episode, int envs, int env) {
  return 100000000ULL + run_seed * 1000000ULL + uint64_t(episode) * uint64_t(envs) + uint64_t(env);
}
uint64_t evaluation_seed(int episode) { return 800000ULL + uint64_t(episode); }

const std::vector<float>& observation_of(const MetaWorldEnv& env, const float*) { return env.state(); }
const std::vector<uint8_t>& observation_of(const MetaWorldEnv& env, const uint8_t*) { return env.pixels(); }

json to_json(const EpisodeRecord& r) {
  return {{"episode", r.episode}, {"env_steps", r.env_steps}, {"return", r.train_return}, {"success", r.success},
          {"final_success", r.final_success}, {"final_progress", r.final_progress}};
}
json to_json(const EvalRecord& r) {
  return {{"env_steps", r.env_steps}, {"success_rate", r.success_rate},
          {"final_success_rate", r.final_success_rate}, {"mean_final_progress", r.mean_final_progress}};
}

}  // namespace

struct Trainer::Impl {
  explicit Impl(TrainConfig c) : config(std::move(c)), rng(config.seed) {
    if (config.envs < 1) throw std::invalid_argument("--envs must be >= 1");
    if (config.update_every < 1 || config.batch_size < 1) throw std::invalid_argument("bad update settings");
    pixels = config.agent.pixels = config.env.pixel_observations;
    config.agent.state_dim = sim::kStateDim;
    config.agent.image_size = config.env.observation_size;
    config.agent.frame_stack = config.env.frame_stack;
    config.agent.seed = config.seed;

    const bool model_reward =
        config.reward.rfind("rarm", 0) == 0 || config.reward == "temporalot" || config.reward == "pixels";
    config.env.render_frames = model_reward;
    if (model_reward) make_reference();
    for (int i = 0; i < config.envs; ++i) envs.push_back(std::make_unique<MetaWorldEnv>(config.assets, config.env));
    EnvConfig eval_env = config.env;
    eval_env.render_frames = false;
    evaluator = std::make_unique<MetaWorldEnv>(config.assets, eval_env);
    if (config.reward == "shaped" && !envs[0]->has_shaped_reward())
      throw std::invalid_argument("the shaped reward is ported for drawer-open and button-press-wall only");

    RewardContext context;
    context.name = config.reward;
    context.envs = config.envs;
    context.reference = reference;
    context.track_pace = config.track_pace;
    context.pixel_slack = config.pixel_slack;
    context.pool = pool.get();
    context.demo_frames = rarm::views_of(demo_images);
    rewards = make_reward_source(context);
    agent = std::make_unique<DrQV2Agent>(config.agent);
  }

  void make_reference() {
    pool = std::make_unique<ThreadPool>(config.threads);
    auto model = Model::load(config.model_path.empty() ? Model::default_path() : config.model_path);
    if (config.reference_path.empty()) {
      sim::RenderOptions render = config.env.render;
      const std::vector<sim::RgbFrame> frames =
          render_demonstration(config.assets, config.env.task, config.env.episode_env_steps,
                               config.env.action_repeat, render, kDemonstrationSeed);
      for (const sim::RgbFrame& frame : frames) demo_images.push_back(Image{frame.width, frame.height, frame.rgb});
      std::filesystem::create_directories(config.out);
      write_video((config.out / "reference.mp4").string(), frames, 40.0);
    } else {
      demo_images = read_frames(config.reference_path);
    }
    ReferenceOptions options;
    options.pool = pool.get();
    reference = Reference::from_frames(model, rarm::views_of(demo_images), options);
  }

  std::vector<const sim::RgbFrame*> frames() const {
    std::vector<const sim::RgbFrame*> out;
    for (const auto& env : envs) out.push_back(config.env.render_frames ? &env->frame() : nullptr);
    return out;
  }

  template <typename Obs>
  void run(ReplayBuffer<Obs>& replay, const std::function<void(const Progress&)>& report) {
    const int n = config.envs;
    const int64_t steps_per_iteration = int64_t(n) * config.env.action_repeat;
    const int64_t seed_agent_steps = config.seed_frames / config.env.action_repeat;
    std::vector<Episode<Obs>> open(static_cast<size_t>(n));
    std::vector<EpisodeRecord> open_records(static_cast<size_t>(n));
    std::vector<std::vector<float>> open_success(static_cast<size_t>(n));  // env steps with success, per step
    std::vector<std::vector<std::pair<double, bool>>> open_progress(static_cast<size_t>(n));  // for traces
    const Obs* tag = nullptr;

    auto begin_episodes = [&] {
      for (int i = 0; i < n; ++i) {
        envs[size_t(i)]->reset(training_seed(config.seed, episodes_started, n, i));
        open[size_t(i)] = Episode<Obs>{};
        open_success[size_t(i)].clear();
        open_progress[size_t(i)].clear();
        open[size_t(i)].observations = observation_of(*envs[size_t(i)], tag);
        open_records[size_t(i)] = EpisodeRecord{};
      }
      episodes_started += 1;
      const auto start = Clock::now();
      rewards->begin_episodes(frames());
      time.reward += ms_since(start);
    };

    if (evaluations.empty()) evaluate(tag);
    begin_episodes();
    std::vector<Obs> batch_obs;
    Batch<Obs> batch;
    auto last_report = Clock::now();
    int64_t steps_at_report = agent_steps;
    while (env_steps < config.env_steps) {
      batch_obs.clear();
      for (const auto& env : envs) {
        const auto& obs = observation_of(*env, tag);
        batch_obs.insert(batch_obs.end(), obs.begin(), obs.end());
      }
      auto start = Clock::now();
      const std::vector<AgentAction> actions = agent->act(batch_obs.data(), n, agent_steps, /*eval=*/false);
      time.act += ms_since(start);

      std::vector<AgentStepResult> results;
      for (int i = 0; i < n; ++i) results.push_back(envs[size_t(i)]->step(actions[size_t(i)]));
      for (const auto& env : envs) {
        time.sim += env->take_sim_ms();
        time.render += env->take_render_ms();
      }
      start = Clock::now();
      std::vector<float> step_rewards = rewards->step(frames(), results);
      time.reward += ms_since(start);

      for (int i = 0; i < n; ++i) {
        Episode<Obs>& episode = open[size_t(i)];
        const auto& obs = observation_of(*envs[size_t(i)], tag);
        episode.observations.insert(episode.observations.end(), obs.begin(), obs.end());
        episode.actions.insert(episode.actions.end(), actions[size_t(i)].begin(), actions[size_t(i)].end());
        episode.rewards.push_back(step_rewards[size_t(i)]);
        open_success[size_t(i)].push_back(float(results[size_t(i)].success_steps));
        open_progress[size_t(i)].emplace_back(results[size_t(i)].progress, results[size_t(i)].success);
        episode.discounts.push_back(1.0f);  // Meta-World never terminates; its time limit is bootstrapped
        EpisodeRecord& record = open_records[size_t(i)];
        record.success = record.success || results[size_t(i)].success_steps > 0.0;
        record.final_success = results[size_t(i)].success;
        record.final_progress = results[size_t(i)].progress;
      }
      agent_steps += n;
      env_steps += steps_per_iteration;

      start = Clock::now();
      const int64_t due = agent_steps >= seed_agent_steps ? (agent_steps - seed_agent_steps) / config.update_every : 0;
      while (updates < due) {
        replay.sample(config.batch_size, rng, batch);
        last_update = agent->update(batch, agent_steps);
        update_history.push_back(last_update);
        ++updates;
      }
      time.update += ms_since(start);

      if (results[0].last) {
        for (int i = 0; i < n; ++i) {
          Episode<Obs>& episode = open[size_t(i)];
          rewards->finish_episode(i, episode.rewards);
          if (config.plus_success)
            for (size_t t = 0; t < episode.rewards.size(); ++t) episode.rewards[t] += open_success[size_t(i)][t];
          EpisodeRecord& record = open_records[size_t(i)];
          record.episode = int64_t(episodes.size());
          if (i == 0 && config.trace_every > 0 && record.episode % config.trace_every == 0)
            for (size_t t = 0; t < episode.rewards.size(); ++t)
              traces.push_back({record.episode, int(t) + 1, episode.rewards[t], open_progress[0][t].first,
                                open_progress[0][t].second});
          record.env_steps = env_steps;
          for (float r : episode.rewards) record.train_return += r;
          episodes.push_back(record);
          episode_rewards.push_back(episode.rewards);
          replay.add(std::move(episode));
        }
        if (env_steps >= next_eval) {
          evaluate(tag);
          next_eval += config.eval_every;
        }
        if (env_steps >= next_checkpoint || env_steps >= config.env_steps) {
          next_checkpoint += config.checkpoint_every;
          save_checkpoint(replay);
        }
        if (env_steps < config.env_steps) begin_episodes();
      }

      if (report && (ms_since(last_report) > 5000.0 || env_steps >= config.env_steps)) {
        const double elapsed = ms_since(last_report);
        const double steps = double(agent_steps - steps_at_report);
        Progress progress;
        progress.env_steps = env_steps;
        progress.budget = config.env_steps;
        progress.episodes = int64_t(episodes.size());
        int counted = 0;
        for (size_t e = episodes.size(); e > 0 && counted < 10; --e, ++counted)
          progress.recent_success += episodes[e - 1].success ? 1.0 : 0.0;
        if (counted) progress.recent_success /= counted;
        progress.last_eval_success = evaluations.empty() ? -1.0 : evaluations.back().success_rate;
        if (steps > 0) {
          progress.ms_per_agent_step = {time.sim / steps, time.render / steps, time.reward / steps,
                                        time.update / steps, time.act / steps};
          progress.agent_steps_per_second = steps / (elapsed / 1000.0);
        }
        progress.last_update = last_update;
        report(progress);
        time = TimeBreakdown{};
        last_report = Clock::now();
        steps_at_report = agent_steps;
      }
    }
  }

  template <typename Obs>
  void evaluate(const Obs* tag) {
    EvalRecord record;
    record.env_steps = env_steps;
    for (int e = 0; e < config.eval_episodes; ++e) {
      evaluator->reset(evaluation_seed(e));
      bool success = false;
      AgentStepResult result;
      do {
        const auto& obs = observation_of(*evaluator, tag);
        result = evaluator->step(agent->act(obs.data(), 1, agent_steps, /*eval=*/true)[0]);
        success = success || result.success_steps > 0.0;
      } while (!result.last);
      record.success_rate += success ? 1.0 : 0.0;
      record.final_success_rate += result.success ? 1.0 : 0.0;
      record.mean_final_progress += result.progress;
    }
    evaluator->take_sim_ms();
    evaluator->take_render_ms();
    const double count = std::max(1, config.eval_episodes);
    record.success_rate /= count;
    record.final_success_rate /= count;
    record.mean_final_progress /= count;
    evaluations.push_back(record);
    write_csvs();
  }

  void write_csvs() const {
    std::filesystem::create_directories(config.out);
    std::ofstream train(config.out / "train.csv");
    train << "episode,env_steps,return,success,final_success,final_progress\n";
    for (const EpisodeRecord& r : episodes)
      train << r.episode << ',' << r.env_steps << ',' << r.train_return << ',' << int(r.success) << ','
            << int(r.final_success) << ',' << r.final_progress << '\n';
    std::ofstream trace(config.out / "traces.csv");
    trace << "episode,step,reward,progress,success\n";
    for (const TraceRecord& r : traces)
      trace << r.episode << ',' << r.step << ',' << r.reward << ',' << r.progress << ',' << int(r.success) << '\n';
    std::ofstream eval(config.out / "eval.csv");
    eval << "env_steps,success_rate,final_success_rate,mean_final_progress\n";
    for (const EvalRecord& r : evaluations)
      eval << r.env_steps << ',' << r.success_rate << ',' << r.final_success_rate << ',' << r.mean_final_progress
           << '\n';
  }

  std::filesystem::path checkpoint_dir() const { return config.out / "checkpoint"; }

  template <typename Obs>
  void save_checkpoint(const ReplayBuffer<Obs>& replay) {
    write_csvs();
    const std::filesystem::path dir = checkpoint_dir();
    const std::filesystem::path partial = config.out / "checkpoint.partial";
    std::filesystem::remove_all(partial);
    std::filesystem::create_directories(partial);
    agent->save((partial / "agent").string());
    {
      std::ofstream out(partial / "replay.bin", std::ios::binary);
      replay.save(out);
    }
    std::ostringstream rng_state;
    rng_state << rng;
    json state = {{"env_steps", env_steps},   {"agent_steps", agent_steps}, {"updates", updates},
                  {"next_eval", next_eval},   {"next_checkpoint", next_checkpoint},
                  {"episodes_started", episodes_started}, {"rng", rng_state.str()}, {"reward", config.reward},
                  {"reward_state", rewards->save_state()}};
    for (const EpisodeRecord& r : episodes) state["episodes"].push_back(to_json(r));
    for (const EvalRecord& r : evaluations) state["evaluations"].push_back(to_json(r));
    for (const TraceRecord& r : traces)
      state["traces"].push_back({r.episode, r.step, r.reward, r.progress, r.success});
    std::ofstream(partial / "state.json") << state.dump();
    // Replace the previous checkpoint only once the new one is whole.
    std::filesystem::remove_all(dir);
    std::filesystem::rename(partial, dir);
  }

  template <typename Obs>
  bool resume(ReplayBuffer<Obs>& replay) {
    const std::filesystem::path dir = checkpoint_dir();
    if (!std::filesystem::exists(dir / "state.json")) return false;
    std::ifstream in(dir / "state.json");
    const json state = json::parse(in);
    if (state.at("reward").get<std::string>() != config.reward)
      throw std::runtime_error((dir / "state.json").string() + ": a checkpoint of the " +
                               state.at("reward").get<std::string>() + " reward, not " + config.reward);
    agent->load((dir / "agent").string());
    std::ifstream replay_in(dir / "replay.bin", std::ios::binary);
    replay.load(replay_in);
    env_steps = state.at("env_steps");
    agent_steps = state.at("agent_steps");
    updates = state.at("updates");
    next_eval = state.at("next_eval");
    next_checkpoint = state.at("next_checkpoint");
    episodes_started = state.at("episodes_started");
    std::istringstream(state.at("rng").get<std::string>()) >> rng;
    rewards->load_state(state.at("reward_state").get<std::string>());
    for (const json& r : state.value("episodes", json::array()))
      episodes.push_back({r.at("episode"), r.at("env_steps"), r.at("return"), r.at("success"),
                          r.at("final_success"), r.at("final_progress")});
    for (const json& r : state.value("traces", json::array())) traces.push_back({r[0], r[1], r[2], r[3], r[4]});
    for (const json& r : state.value("evaluations", json::array()))
      evaluations.push_back(
          {r.at("env_steps"), r.at("success_rate"), r.at("final_success_rate"), r.at("mean_final_progress")});
    return true;
  }

  void write_config() const {
    std::filesystem::create_directories(config.out);
    const json c = {{"task", std::string(sim::task_name(config.env.task))},
                    {"reward", config.reward},
                    {"plus_success", config.plus_success},
                    {"obs", pixels ? "pixels" : "state"},
                    {"model", config.model_path.empty() ? Model::default_path() : config.model_path},
                    {"reference", config.reference_path.empty() ? "scripted success, seed " +
                                                                      std::to_string(kDemonstrationSeed)
                                                                : config.reference_path},
                    {"track_pace", config.track_pace},
                    {"pixel_slack", config.pixel_slack},
                    {"envs", config.envs},
                    {"env_steps", config.env_steps},
                    {"episode_env_steps", config.env.episode_env_steps},
                    {"action_repeat", config.env.action_repeat},
                    {"seed_frames", config.seed_frames},
                    {"exploration_steps", config.agent.exploration_steps},
                    {"update_every", config.update_every},
                    {"batch_size", config.batch_size},
                    {"nstep", config.nstep},
                    {"discount", config.discount},
                    {"learning_rate", config.agent.learning_rate},
                    {"critic_tau", config.agent.critic_tau},
                    {"stddev_schedule", config.agent.stddev.to_string()},
                    {"stddev_clip", config.agent.stddev_clip},
                    {"hidden_dim", config.agent.hidden_dim},
                    {"feature_dim", config.agent.feature_dim},
                    {"frame_stack", config.env.frame_stack},
                    {"observation_size", config.env.observation_size},
                    {"reward_frames", std::to_string(config.env.render.width) + "x" +
                                          std::to_string(config.env.render.height) + " " + config.env.render.camera},
                    {"eval_every", config.eval_every},
                    {"eval_episodes", config.eval_episodes},
                    {"threads", config.threads},
                    {"seed", config.seed}};
    std::ofstream(config.out / "config.json") << c.dump(2) << '\n';
  }

  TrainConfig config;
  bool pixels = false;
  std::unique_ptr<ThreadPool> pool;
  std::vector<Image> demo_images;
  std::shared_ptr<const Reference> reference;
  std::vector<std::unique_ptr<MetaWorldEnv>> envs;
  std::unique_ptr<MetaWorldEnv> evaluator;
  std::unique_ptr<RewardSource> rewards;
  std::unique_ptr<DrQV2Agent> agent;
  std::mt19937_64 rng;

  int64_t env_steps = 0;
  int64_t agent_steps = 0;
  int64_t updates = 0;
  int64_t episodes_started = 0;
  int64_t next_eval = 0;
  int64_t next_checkpoint = 0;
  TimeBreakdown time;
  UpdateMetrics last_update;
  std::vector<EpisodeRecord> episodes;
  std::vector<EvalRecord> evaluations;
  std::vector<TraceRecord> traces;
  std::vector<std::vector<float>> episode_rewards;
  std::vector<UpdateMetrics> update_history;
  std::unique_ptr<ReplayBuffer<float>> state_replay;
  std::unique_ptr<ReplayBuffer<uint8_t>> pixel_replay;
};

Trainer::Trainer(TrainConfig config) : impl_(std::make_unique<Impl>(std::move(config))) {
  const TrainConfig& c = impl_->config;
  impl_->next_eval = c.eval_every;
  impl_->next_checkpoint = c.checkpoint_every;
  const int obs_size = c.agent.observation_size();
  if (impl_->pixels)
    impl_->pixel_replay = std::make_unique<ReplayBuffer<uint8_t>>(obs_size, kActionDim, c.replay_capacity, c.nstep,
                                                                  c.discount);
  else
    impl_->state_replay =
        std::make_unique<ReplayBuffer<float>>(obs_size, kActionDim, c.replay_capacity, c.nstep, c.discount);
}

Trainer::~Trainer() = default;

void Trainer::run(const std::function<void(const Progress&)>& report) {
  impl_->write_config();
  if (impl_->pixels) {
    impl_->resume(*impl_->pixel_replay);
    impl_->run(*impl_->pixel_replay, report);
  } else {
    impl_->resume(*impl_->state_replay);
    impl_->run(*impl_->state_replay, report);
  }
  impl_->write_csvs();
}

void Trainer::write_summary() const {
  const Impl& impl = *impl_;
  const EvalRecord& last = impl.evaluations.back();
  const json summary = {{"env_steps", impl.env_steps}, {"episodes", impl.episodes.size()},
                        {"final_eval", to_json(last)}, {"updates", impl.updates}};
  std::ofstream(impl.config.out / "summary.json") << summary.dump(2) << '\n';
}

const std::vector<EpisodeRecord>& Trainer::episodes() const { return impl_->episodes; }
const std::vector<EvalRecord>& Trainer::evaluations() const { return impl_->evaluations; }
const std::vector<std::vector<float>>& Trainer::episode_rewards() const { return impl_->episode_rewards; }
const std::vector<UpdateMetrics>& Trainer::update_history() const { return impl_->update_history; }

std::vector<float> Trainer::replay_actions(size_t index) const {
  return impl_->pixels ? impl_->pixel_replay->episode(index).actions : impl_->state_replay->episode(index).actions;
}

std::vector<float> Trainer::replay_rewards(size_t index) const {
  return impl_->pixels ? impl_->pixel_replay->episode(index).rewards : impl_->state_replay->episode(index).rewards;
}

}  // namespace rarm::drqv2
