# SPDX-License-Identifier: Apache-2.0
"""rarm.RewardWrapper and rarm.VectorRewardWrapper on fake environments that render a moving square."""
import pathlib

import numpy as np
import pytest

rarm = pytest.importorskip("rarm", reason="the rarm extension is not built (cmake -DRARM_BUILD_PYTHON=ON)")

MODEL_PATH = pathlib.Path(__file__).resolve().parents[2] / "data" / "tiny_model.safetensors"
H, W, SIZE = 40, 56, 10
AUTORESET_REWARD = 5.0  # gymnasium gives 0 on an auto-reset step; anything else shows if it leaks through


def frame_at(t, offset=0):
    """The frame t steps into an episode: a white square 3 px further right each step, on a gradient."""
    y, x = np.mgrid[0:H, 0:W]
    frame = np.stack([x * 255 // (W - 1), y * 255 // (H - 1), np.full_like(x, 60)], axis=-1).astype(np.uint8)
    left = (offset + 3 * t) % (W - SIZE)
    frame[12:12 + SIZE, left:left + SIZE] = 255
    return frame


class FakeEnv:
    """Episodes of `length` steps; the env reward of step t is 10 + t. gymnasium's API, or gym's with
    old_api (reset returns obs, step returns a 4-tuple). `truncate` ends episodes by truncation instead."""

    def __init__(self, length, *, old_api=False, truncate=False, offset=0, renders=True):
        self.length, self.old_api, self.truncate = length, old_api, truncate
        self.offset, self.renders = offset, renders
        self.t = 0
        self.episodes = 0

    def reset(self, seed=None, options=None):
        self.t = 0
        self.episodes += 1
        return self.t if self.old_api else (self.t, {"episode": self.episodes})

    def step(self, action):
        self.t += 1
        ended = self.t >= self.length
        info = {"t": self.t}
        if self.old_api:
            return self.t, 10.0 + self.t, ended, info
        return self.t, 10.0 + self.t, ended and not self.truncate, ended and self.truncate, info

    def render(self):
        return frame_at(self.t, self.offset) if self.renders else None


class FakeVectorEnv:
    """FakeEnvs of the given lengths behind gymnasium's vector API with NEXT_STEP auto-reset: the step after a
    sub-env's episode ended resets it, ignores its action and returns its first frame, not terminated."""

    def __init__(self, lengths, autoreset_mode="NEXT_STEP"):
        self.envs = [FakeEnv(n, offset=7 * i) for i, n in enumerate(lengths)]
        self.num_envs = len(lengths)
        self.metadata = {"autoreset_mode": autoreset_mode}
        self._ended = np.zeros(self.num_envs, bool)

    def reset(self, seed=None, options=None):
        self._ended[:] = False
        return np.array([env.reset()[0] for env in self.envs]), {}

    def step(self, actions):
        obs, rewards, terminated = [], [], []
        for i, env in enumerate(self.envs):
            if self._ended[i]:
                o, r, term = env.reset()[0], AUTORESET_REWARD, False
            else:
                o, r, term, _, _ = env.step(actions[i])
            obs.append(o)
            rewards.append(r)
            terminated.append(term)
        self._ended = np.array(terminated)
        infos = {"t": np.array([env.t for env in self.envs]), "_t": np.ones(self.num_envs, bool)}
        return np.array(obs), np.array(rewards), self._ended.copy(), np.zeros(self.num_envs, bool), infos

    def render(self):
        return tuple(env.render() for env in self.envs)


@pytest.fixture(scope="module")
def reference():
    model = rarm.Model.load(MODEL_PATH)
    return rarm.Reference.from_frames([frame_at(t) for t in range(14)], model)


def run_episode(wrapper):
    wrapper.reset()
    rewards, infos = [], []
    while True:
        result = wrapper.step(0)
        rewards.append(result[1])
        infos.append(result[-1])
        if any(result[2:-1]):
            return rewards, infos


def expected_rewards(reference, length, offset=0, **options):
    """The Steps of one episode, pushed by hand: frame 0 at reset, then the frame after each step."""
    session = rarm.RewardSession(reference, **options)
    session.push(frame_at(0, offset))
    return [session.push(frame_at(t, offset)) for t in range(1, length + 1)]


# --- RewardWrapper ---------------------------------------------------------------------------------------

def test_reward_is_replaced_by_the_sessions(reference):
    wrapper = rarm.RewardWrapper(FakeEnv(12), reference)
    rewards, infos = run_episode(wrapper)
    expected = expected_rewards(reference, 12)
    assert rewards == [s.reward for s in expected]
    assert sum(rewards) > 0 and all(isinstance(r, float) for r in rewards)
    assert [i["env_reward"] for i in infos] == [10.0 + t for t in range(1, 13)]
    assert [i["t"] for i in infos] == list(range(1, 13))
    assert [i["rarm_progress"] for i in infos] == [s.progress for s in expected]
    assert [i["rarm_matched_clip"] for i in infos] == [s.matched_clip for s in expected]
    assert [i["rarm_confident"] for i in infos] == [s.confident for s in expected]
    assert [i["rarm_scored"] for i in infos] == [s.scored for s in expected]


def test_reset_starts_a_new_session_episode(reference):
    wrapper = rarm.RewardWrapper(FakeEnv(9), reference, mode="similarity")
    first, _ = run_episode(wrapper)
    second, _ = run_episode(wrapper)
    assert second == first
    wrapper.reset()
    assert (wrapper.session.frames_seen, wrapper.session.progress) == (1, 0.0)


def test_session_options_reach_every_wrapper_session(reference):
    options = dict(track_pace=2.0, score_every=3)
    wrapper = rarm.RewardWrapper(FakeEnv(5), reference, **options)
    vector = rarm.VectorRewardWrapper(FakeVectorEnv(LENGTHS), reference, **options)
    for session in [wrapper.session, *vector.sessions]:
        assert (session.track_pace, session.score_every) == (2.0, 3)
    keep = rarm.RewardWrapper(FakeEnv(5), reference, keep_scores=True)  # any session option passes through
    assert keep.session.keep_scores
    with pytest.raises(TypeError):
        rarm.RewardWrapper(FakeEnv(5), reference, no_such_option=1)


def test_reset_returns_the_env_result(reference):
    wrapper = rarm.RewardWrapper(FakeEnv(5), reference)
    assert wrapper.reset() == (0, {"episode": 1})
    assert wrapper.reset(seed=3) == (0, {"episode": 2})


def test_step_outside_an_episode_raises(reference):
    wrapper = rarm.RewardWrapper(FakeEnv(5, truncate=True), reference)
    with pytest.raises(RuntimeError, match="reset"):
        wrapper.step(0)
    run_episode(wrapper)  # ends by truncation
    with pytest.raises(RuntimeError, match="reset"):
        wrapper.step(0)


def test_old_gym_api(reference):
    wrapper = rarm.RewardWrapper(FakeEnv(8, old_api=True), reference)
    assert wrapper.reset() == 0
    result = wrapper.step(0)
    assert len(result) == 4
    rewards = [result[1]] + run_episode(wrapper)[0][1:]
    assert rewards == [s.reward for s in expected_rewards(reference, 8)]


def test_frame_fn_and_bgr(reference):
    bgr = rarm.RewardWrapper(FakeEnv(10), reference, frame_fn=lambda env: frame_at(env.t)[..., ::-1].copy(),
                             bgr=True)
    assert run_episode(bgr)[0] == [s.reward for s in expected_rewards(reference, 10)]


def test_missing_frames_are_explained(reference):
    wrapper = rarm.RewardWrapper(FakeEnv(5, renders=False), reference)
    with pytest.raises(ValueError, match="render_mode='rgb_array'"):
        wrapper.reset()


def test_options_and_attribute_forwarding(reference):
    wrapper = rarm.RewardWrapper(FakeEnv(10), reference, keep_env_reward=False, score_every=2, mode="delta")
    rewards, infos = run_episode(wrapper)
    assert all("env_reward" not in i for i in infos)
    assert rewards == [s.reward for s in expected_rewards(reference, 10, score_every=2, mode="delta")]
    assert (wrapper.length, wrapper.episodes) == (10, 1)
    with pytest.raises(AttributeError):
        wrapper.no_such_attribute


# --- VectorRewardWrapper ---------------------------------------------------------------------------------

LENGTHS = (5, 8, 11)


def run_vector(wrapper, steps):
    wrapper.reset()
    history = []
    for _ in range(steps):
        _, rewards, terminated, truncated, infos = wrapper.step(np.zeros(wrapper.num_envs))
        history.append((rewards, terminated | truncated, infos,
                        [s.frames_seen for s in wrapper.sessions]))
    return history


def episodes_of(history, i):
    """Sub-env i's rewards split into episodes; each auto-reset step is the first entry of the next one."""
    episodes, current = [], []
    for rewards, ended, _, _ in history:
        current.append(rewards[i])
        if ended[i]:
            episodes.append(current)
            current = []
    return episodes


@pytest.mark.parametrize("mode", ["binary", "similarity"])
def test_vector_rewards_match_single_sessions(reference, mode):
    wrapper = rarm.VectorRewardWrapper(FakeVectorEnv(LENGTHS), reference, mode=mode, threads=2)
    history = run_vector(wrapper, 30)
    for i, length in enumerate(LENGTHS):
        single = [s.reward for s in expected_rewards(reference, length, offset=7 * i, mode=mode)]
        episodes = episodes_of(history, i)
        assert len(episodes) >= 2
        assert episodes[0] == pytest.approx(single)
        for later in episodes[1:]:  # the auto-reset step, then the episode's own steps
            assert later == pytest.approx([0.0] + single)


def test_auto_reset_steps_are_never_scored(reference):
    history = run_vector(rarm.VectorRewardWrapper(FakeVectorEnv(LENGTHS), reference, mode="similarity"), 30)
    autoreset_steps = 0
    for previous, current in zip(history, history[1:]):
        for i in np.flatnonzero(previous[1]):
            rewards, _, infos, frames_seen = current
            assert rewards[i] == 0.0
            assert infos["env_reward"][i] == AUTORESET_REWARD
            assert not infos["rarm_scored"][i] and not infos["rarm_confident"][i]
            assert infos["rarm_matched_clip"][i] == -1 and infos["rarm_progress"][i] == 0.0
            assert frames_seen[i] == 1  # the session restarted with the new episode's first frame
            autoreset_steps += 1
    assert autoreset_steps >= 6


def test_vector_infos(reference):
    _, _, infos, _ = run_vector(rarm.VectorRewardWrapper(FakeVectorEnv(LENGTHS), reference), 6)[-1]
    assert infos["t"].tolist() == [0, 6, 6]  # the env's own infos pass through; sub-env 0 just auto-reset
    for key in ("rarm_progress", "rarm_confident", "rarm_matched_clip", "rarm_scored", "env_reward"):
        assert infos[key].shape == (3,) and infos["_" + key].all()
    no_env_reward = rarm.VectorRewardWrapper(FakeVectorEnv(LENGTHS), reference, keep_env_reward=False)
    assert "env_reward" not in run_vector(no_env_reward, 1)[0][2]


def test_vector_reset_restarts_every_session(reference):
    wrapper = rarm.VectorRewardWrapper(FakeVectorEnv(LENGTHS), reference)
    first = run_vector(wrapper, 12)
    second = run_vector(wrapper, 12)
    for (r1, *_), (r2, *_) in zip(first, second):
        np.testing.assert_array_equal(r1, r2)
    wrapper.reset()
    assert [s.frames_seen for s in wrapper.sessions] == [1, 1, 1]


def test_vector_wrapper_refuses_other_autoreset_modes(reference):
    with pytest.raises(ValueError, match="NEXT_STEP"):
        rarm.VectorRewardWrapper(FakeVectorEnv(LENGTHS, autoreset_mode="SAME_STEP"), reference)
    with pytest.raises(RuntimeError, match="reset"):
        rarm.VectorRewardWrapper(FakeVectorEnv(LENGTHS), reference).step(np.zeros(3))
