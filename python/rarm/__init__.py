# SPDX-License-Identifier: Apache-2.0
"""rarm: confidence-gated progress rewards for robot-manipulation RL, from one reference demonstration.

    import rarm
    model = rarm.Model.load("model.safetensors")            # or rarm.Model.default()
    reference = rarm.Reference.from_file("demo.mp4", model)  # one successful demonstration
    session = rarm.RewardSession(reference)                  # one per environment
    session.push(first_frame)                                # frame 0 of the episode
    step = session.push(frame)                               # after each environment step
    reward = step.reward                                     # 1 for confident new progress
    session.reset()                                          # at the next episode's start

Frames are numpy uint8 arrays of shape (H, W, 3), RGB unless a call is given ``bgr=True``, any size. They are
read in place, never copied: rows may be padded (a view of a wider array), but pixels must be packed, so
views such as ``frame[:, ::2]`` or ``frame[::-1]`` are rejected with a hint to ``numpy.ascontiguousarray``.
Float frames are rejected rather than scaled. Do not modify a frame while a call that received it runs.

Computation releases the GIL, so sessions in different Python threads run in parallel. A session is not
thread-safe (using one from two threads at once raises rarm.Error); Models and References are immutable and
may be shared freely.

Every failure raises ``rarm.Error`` (a RuntimeError) whose ``code`` names its kind: "io", "format", "shape",
"config", "argument" or "internal".

``MultiCameraSession`` scores the cameras of one robot together, each against its own reference of the same
demonstration. ``RewardWrapper`` and ``VectorRewardWrapper`` put the reward into gym-style environments.
``calibrate_gate`` and ``ProgressGate`` apply the same gate and reward to score rows from a comparator of your own.
``OverlayRepairSession`` (beyond the paper) repairs a highlight or an occluder that stays put in the camera's image,
on both the rollout and the demonstration (``find_overlay`` shows what it repairs).
``rarm.relabel`` (imported on its own) reads and writes the datasets and labels of ``rarm relabel``.
"""
from ._rarm import (
    Error,
    GateCalibration,
    Model,
    ModelConfig,
    MultiCameraSession,
    OverlayRepairSession,
    ProgressGate,
    Reference,
    RewardSession,
    Step,
    TensorDescription,
    __version__,
    active_isa,
    calibrate_gate,
    find_overlay,
    read_frames,
    supported_isas,
    tracking_window,
)
from .wrappers import RewardWrapper, VectorRewardWrapper

__all__ = [
    "Error",
    "GateCalibration",
    "Model",
    "ModelConfig",
    "MultiCameraSession",
    "OverlayRepairSession",
    "ProgressGate",
    "Reference",
    "RewardSession",
    "RewardWrapper",
    "Step",
    "TensorDescription",
    "VectorRewardWrapper",
    "__version__",
    "active_isa",
    "calibrate_gate",
    "find_overlay",
    "read_frames",
    "supported_isas",
    "tracking_window",
]
