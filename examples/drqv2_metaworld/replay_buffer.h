// SPDX-License-Identifier: Apache-2.0
// DrQ-v2's replay: whole episodes, visible to the learner once finished, sampled uniformly by episode and then
// by step, with n-step returns.
#pragma once

#include <algorithm>
#include <cstdint>
#include <deque>
#include <istream>
#include <ostream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace rarm::drqv2 {

/// One finished episode of T transitions: observations o_0..o_T, and for each t < T the action taken at o_t,
/// the reward it earned and the env's discount (1 unless the env ended the episode; a time limit keeps 1, so
/// it is bootstrapped).
template <typename Obs>
struct Episode {
  std::vector<Obs> observations;  ///< (T + 1) × obs_size
  std::vector<float> actions;     ///< T × action_dim
  std::vector<float> rewards;     ///< T
  std::vector<float> discounts;   ///< T
  int64_t length() const { return int64_t(rewards.size()); }
};

template <typename Obs>
struct Batch {
  std::vector<Obs> observations;
  std::vector<float> actions;
  std::vector<float> rewards;    ///< Σ_{i<n} γ^i r_{t+i} (discounted by the env's discounts too)
  std::vector<float> discounts;  ///< Π_{i<n} γ d_{t+i}
  std::vector<Obs> next_observations;
  int size = 0;
};

template <typename Obs>
class ReplayBuffer {
 public:
  ReplayBuffer(int obs_size, int action_dim, int64_t capacity, int nstep, double discount)
      : obs_size_(obs_size), action_dim_(action_dim), capacity_(capacity), nstep_(nstep), discount_(discount) {
    if (obs_size < 1 || action_dim < 1 || capacity < 1 || nstep < 1)
      throw std::invalid_argument("ReplayBuffer: obs_size, action_dim, capacity and nstep must be >= 1");
  }

  /// Adds a finished episode; the oldest episodes go once more than `capacity` transitions are held.
  /// Episodes shorter than n steps hold no n-step transition and are refused.
  void add(Episode<Obs> episode) {
    const int64_t length = episode.length();
    if (length < nstep_)
      throw std::invalid_argument("ReplayBuffer: an episode of " + std::to_string(length) + " steps is shorter than " +
                                  std::to_string(nstep_) + "-step returns");
    if (int64_t(episode.observations.size()) != (length + 1) * obs_size_ ||
        int64_t(episode.actions.size()) != length * action_dim_ || int64_t(episode.discounts.size()) != length)
      throw std::invalid_argument("ReplayBuffer: the episode's arrays do not match its " + std::to_string(length) +
                                  " steps");
    transitions_ += length;
    episodes_.push_back(std::move(episode));
    while (transitions_ > capacity_ && episodes_.size() > 1) {
      transitions_ -= episodes_.front().length();
      episodes_.pop_front();
    }
  }

  /// Samples `size` n-step transitions (an episode uniformly, then a start step uniformly) into `out`.
  void sample(int size, std::mt19937_64& rng, Batch<Obs>& out) const {
    if (episodes_.empty()) throw std::logic_error("ReplayBuffer::sample on an empty buffer");
    out.size = size;
    out.observations.resize(size_t(size) * obs_size_);
    out.next_observations.resize(size_t(size) * obs_size_);
    out.actions.resize(size_t(size) * action_dim_);
    out.rewards.resize(size);
    out.discounts.resize(size);
    std::uniform_int_distribution<size_t> pick_episode(0, episodes_.size() - 1);
    for (int b = 0; b < size; ++b) {
      const Episode<Obs>& episode = episodes_[pick_episode(rng)];
      const int64_t start = std::uniform_int_distribution<int64_t>(0, episode.length() - nstep_)(rng);
      write_transition(episode, start, b, out);
    }
  }

  /// The n-step transition that starts at step `start` of the episode `index` (oldest first), for tests.
  void transition(size_t index, int64_t start, Batch<Obs>& out) const {
    out.size = 1;
    out.observations.resize(obs_size_);
    out.next_observations.resize(obs_size_);
    out.actions.resize(action_dim_);
    out.rewards.resize(1);
    out.discounts.resize(1);
    write_transition(episodes_.at(index), start, 0, out);
  }

  int64_t transitions() const { return transitions_; }
  size_t episode_count() const { return episodes_.size(); }
  const Episode<Obs>& episode(size_t index) const { return episodes_.at(index); }

  void save(std::ostream& out) const {
    write_value(out, int64_t(episodes_.size()));
    for (const Episode<Obs>& episode : episodes_) {
      write_vector(out, episode.observations);
      write_vector(out, episode.actions);
      write_vector(out, episode.rewards);
      write_vector(out, episode.discounts);
    }
  }

  void load(std::istream& in) {
    episodes_.clear();
    transitions_ = 0;
    const int64_t count = read_value<int64_t>(in);
    for (int64_t i = 0; i < count; ++i) {
      Episode<Obs> episode;
      episode.observations = read_vector<Obs>(in);
      episode.actions = read_vector<float>(in);
      episode.rewards = read_vector<float>(in);
      episode.discounts = read_vector<float>(in);
      add(std::move(episode));
    }
  }

 private:
  void write_transition(const Episode<Obs>& episode, int64_t start, int b, Batch<Obs>& out) const {
    std::copy_n(episode.observations.begin() + start * obs_size_, obs_size_,
                out.observations.begin() + int64_t(b) * obs_size_);
    std::copy_n(episode.observations.begin() + (start + nstep_) * obs_size_, obs_size_,
                out.next_observations.begin() + int64_t(b) * obs_size_);
    std::copy_n(episode.actions.begin() + start * action_dim_, action_dim_,
                out.actions.begin() + int64_t(b) * action_dim_);
    double reward = 0.0;
    double discount = 1.0;
    for (int i = 0; i < nstep_; ++i) {
      reward += discount * episode.rewards[start + i];
      discount *= episode.discounts[start + i] * discount_;
    }
    out.rewards[b] = float(reward);
    out.discounts[b] = float(discount);
  }

  template <typename T>
  static void write_value(std::ostream& out, T value) {
    out.write(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  template <typename T>
  static void write_vector(std::ostream& out, const std::vector<T>& values) {
    write_value(out, int64_t(values.size()));
    out.write(reinterpret_cast<const char*>(values.data()), std::streamsize(values.size() * sizeof(T)));
  }
  template <typename T>
  static T read_value(std::istream& in) {
    T value{};
    if (!in.read(reinterpret_cast<char*>(&value), sizeof(T)))
      throw std::runtime_error("ReplayBuffer::load: the file ends early");
    return value;
  }
  template <typename T>
  static std::vector<T> read_vector(std::istream& in) {
    const int64_t count = read_value<int64_t>(in);
    if (count < 0 || count > (int64_t(1) << 34)) throw std::runtime_error("ReplayBuffer::load: a bad array size");
    std::vector<T> values(static_cast<size_t>(count));
    if (!in.read(reinterpret_cast<char*>(values.data()), std::streamsize(values.size() * sizeof(T))))
      throw std::runtime_error("ReplayBuffer::load: the file ends early");
    return values;
  }

  int obs_size_;
  int action_dim_;
  int64_t capacity_;
  int nstep_;
  double discount_;
  std::deque<Episode<Obs>> episodes_;
  int64_t transitions_ = 0;
};

}  // namespace rarm::drqv2
