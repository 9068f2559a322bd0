# SPDX-License-Identifier: Apache-2.0
"""Gym-style wrappers that replace an environment's reward with the RARM reward.

They need no gym or gymnasium import: any object with ``reset()`` and ``step()`` of the gymnasium or the old
gym API works. The frame scored at each step comes from ``frame_fn(env)``, by default ``env.render()``
(create the env with ``render_mode="rgb_array"``); flip or crop it there if the renderer's orientation
differs from the reference's.

Wrap outside any action-repeat or frame-skip wrapper: one reward per agent step, on the frame after it, so
the reference's frame stride counts agent steps.
"""
from typing import Any, Callable, Optional

import numpy as np

from ._rarm import Reference, RewardSession, Step

#: Returns the current frame(s) of an env: (H, W, 3) uint8 for one env; (N, H, W, 3) or N frames for a
#: vector env.
FrameFn = Callable[[Any], Any]


def _render(env: Any) -> Any:
    return env.render()


def _checked(frames: Any) -> Any:
    if frames is None:
        raise ValueError("frame_fn returned None: create the env with render_mode='rgb_array' or pass a "
                         "frame_fn that returns the env's frame")
    return frames


class RewardWrapper:
    """Replaces one environment's reward with the reward of a RewardSession on its frames.

    - ``reset(*args, **kwargs)`` calls ``env.reset`` and returns its result unchanged. It then resets the
      session and pushes ``frame_fn(env)`` as frame 0 of the new episode; no step's reward comes from that
      push (with a one-frame clip it may already raise the progress, which later rewards compare against).
    - ``step(action)`` calls ``env.step(action)``, pushes ``frame_fn(env)`` and returns the env's tuple, of
      its own length (gymnasium's ``(obs, reward, terminated, truncated, info)`` or gym's ``(obs, reward,
      done, info)``), with the reward replaced by ``Step.reward`` as a float. Steps before a full clip exists
      and steps not due for scoring (``score_every``) get 0.
    - ``info`` is a copy of the env's, with ``rarm_progress`` (float), ``rarm_confident`` (bool; False on
      unscored steps), ``rarm_matched_clip`` (int; -1 on unscored steps), ``rarm_scored`` (bool) and, with
      ``keep_env_reward``, the env's own reward as ``env_reward``.
    - Once an episode has ended (terminated, truncated or done), ``step`` raises RuntimeError until
      ``reset`` is called, so no session ever mixes two episodes; so does ``step`` before the first reset.

    Every other keyword argument (``score_every``, ``mode``, ``track_pace``, ``threads``, ...) goes to
    RewardSession as it is.
    Attributes the wrapper does not define are looked up on ``env``.
    """

    def __init__(self, env: Any, reference: Reference, *, frame_fn: Optional[FrameFn] = None,
                 bgr: bool = False, keep_env_reward: bool = True, **session_options: Any) -> None:
        self.env = env
        self.session = RewardSession(reference, **session_options)
        self._frame_fn = frame_fn or _render
        self._bgr = bgr
        self._keep_env_reward = keep_env_reward
        self._in_episode = False

    def reset(self, *args: Any, **kwargs: Any) -> Any:
        result = self.env.reset(*args, **kwargs)
        self.session.reset()
        self.session.push(_checked(self._frame_fn(self.env)), bgr=self._bgr)
        self._in_episode = True
        return result

    def step(self, action: Any) -> tuple:
        if not self._in_episode:
            raise RuntimeError("RewardWrapper.step called outside an episode: call reset() first")
        result = self.env.step(action)
        if len(result) == 5:
            obs, env_reward, terminated, truncated, info = result
            ended = bool(terminated) or bool(truncated)
        elif len(result) == 4:
            obs, env_reward, done, info = result
            ended = bool(done)
        else:
            raise ValueError(f"env.step returned {len(result)} values; expected 5 (gymnasium) or 4 (gym)")
        step = self.session.push(_checked(self._frame_fn(self.env)), bgr=self._bgr)
        info = self._info(info, step, env_reward)
        self._in_episode = not ended
        return (obs, float(step.reward), *result[2:-1], info)

    def _info(self, env_info: Any, step: Step, env_reward: Any) -> dict:
        info = dict(env_info or {})
        info["rarm_progress"] = step.progress
        info["rarm_confident"] = step.confident
        info["rarm_matched_clip"] = step.matched_clip
        info["rarm_scored"] = step.scored
        if self._keep_env_reward:
            info["env_reward"] = env_reward
        return info

    def __getattr__(self, name: str) -> Any:
        if name == "env":  # not set yet: avoid recursing during construction or unpickling
            raise AttributeError(name)
        return getattr(self.env, name)


class VectorRewardWrapper:
    """Replaces a vector environment's rewards with RARM rewards, one RewardSession per sub-env.

    Expects gymnasium's vector API: ``num_envs``, ``reset() -> (obs, infos)``, ``step(actions) -> (obs,
    rewards, terminations, truncations, infos)`` with ``infos`` a dict, and auto-reset in NEXT_STEP mode
    (gymnasium 1.x's default; an env whose ``metadata["autoreset_mode"]`` names another mode is refused,
    because there the frame of an episode's last step is not the one ``frame_fn`` sees).

    - ``reset(*args, **kwargs)`` calls ``envs.reset`` and returns its result unchanged; it resets every
      session and pushes each sub-env's first frame (one ``push_batch``), which earns no reward.
    - ``step(actions)`` calls ``envs.step(actions)``, takes the N frames ``frame_fn(envs)`` and pushes them
      with one ``RewardSession.push_batch``. The returned rewards (float64, shape (N,)) are the Steps'
      rewards, except on **auto-reset steps**: a sub-env whose episode ended (terminated or truncated) on
      the previous step ignored this step's action and returned the first observation of a new episode.
      Its session is reset before the push, so that frame becomes frame 0 of the new episode, and its
      reward is 0: an auto-reset step is never scored, whatever the env returned.
    - ``infos`` is a copy of the env's dict, with arrays of shape (N,): ``rarm_progress`` (float64),
      ``rarm_confident`` (bool), ``rarm_matched_clip`` (int64; -1 unscored), ``rarm_scored`` (bool; False on
      auto-reset steps) and, with ``keep_env_reward``, ``env_reward`` (the env's rewards); each with
      gymnasium's ``_``-prefixed mask, all True.

    ``threads`` is the thread count of each ``push_batch``; the sessions compute only inside it. Every other
    keyword argument (``score_every``, ``mode``, ``track_pace``, ...) goes to each RewardSession as it is.
    """

    def __init__(self, envs: Any, reference: Reference, *, frame_fn: Optional[FrameFn] = None,
                 bgr: bool = False, keep_env_reward: bool = True, threads: int = 1,
                 **session_options: Any) -> None:
        autoreset = getattr(envs, "metadata", {}).get("autoreset_mode")
        if autoreset is not None and getattr(autoreset, "name", str(autoreset)).upper() != "NEXT_STEP":
            raise ValueError(f"VectorRewardWrapper needs autoreset mode NEXT_STEP, the env uses {autoreset}")
        self.envs = envs
        self.num_envs = int(envs.num_envs)
        self.sessions = [RewardSession(reference, **session_options) for _ in range(self.num_envs)]
        self._frame_fn = frame_fn or _render
        self._bgr = bgr
        self._keep_env_reward = keep_env_reward
        self._threads = threads
        self._autoreset = np.zeros(self.num_envs, dtype=bool)  # sub-envs whose next step is an auto-reset
        self._in_episode = False

    def reset(self, *args: Any, **kwargs: Any) -> Any:
        result = self.envs.reset(*args, **kwargs)
        for session in self.sessions:
            session.reset()
        self._push(_checked(self._frame_fn(self.envs)))
        self._autoreset[:] = False
        self._in_episode = True
        return result

    def step(self, actions: Any) -> tuple:
        if not self._in_episode:
            raise RuntimeError("VectorRewardWrapper.step called before reset()")
        obs, env_rewards, terminations, truncations, infos = self.envs.step(actions)
        frames = _checked(self._frame_fn(self.envs))
        restarted = self._autoreset.copy()
        for i in np.flatnonzero(restarted):
            self.sessions[i].reset()
        steps = self._push(frames)
        scored = np.array([s.scored for s in steps], dtype=bool) & ~restarted
        rewards = np.array([s.reward for s in steps], dtype=np.float64)
        rewards[restarted] = 0.0
        self._autoreset = np.logical_or(terminations, truncations)
        infos = dict(infos)
        self._add_info(infos, "rarm_progress", np.array([s.progress for s in steps], dtype=np.float64))
        self._add_info(infos, "rarm_confident", np.array([s.confident for s in steps], dtype=bool) & scored)
        self._add_info(infos, "rarm_matched_clip",
                       np.where(scored, [s.matched_clip for s in steps], -1).astype(np.int64))
        self._add_info(infos, "rarm_scored", scored)
        if self._keep_env_reward:
            self._add_info(infos, "env_reward", np.asarray(env_rewards))
        return obs, rewards, terminations, truncations, infos

    def _push(self, frames: Any) -> list:
        return RewardSession.push_batch(self.sessions, frames, bgr=self._bgr, threads=self._threads)

    def _add_info(self, infos: dict, key: str, values: np.ndarray) -> None:
        infos[key] = values
        infos["_" + key] = np.ones(self.num_envs, dtype=bool)

    def __getattr__(self, name: str) -> Any:
        if name == "envs":  # not set yet: avoid recursing during construction or unpickling
            raise AttributeError(name)
        return getattr(self.envs, name)
