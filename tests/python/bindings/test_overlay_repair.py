# SPDX-License-Identifier: Apache-2.0
"""rarm.OverlayRepairSession and rarm.find_overlay (tiny test model): a block the demonstration never shows is
found and repaired on both sides, a clean episode is scored as a RewardSession scores it, bad input is refused."""
import pathlib

import numpy as np
import pytest

rarm = pytest.importorskip("rarm", reason="the rarm extension is not built (cmake -DRARM_BUILD_PYTHON=ON)")

ROOT = pathlib.Path(__file__).resolve().parents[3]
TINY_MODEL = ROOT / "tests" / "data" / "tiny_model.safetensors"
from sliding_square import H, W, moving_square, step_fields  # noqa: E402


@pytest.fixture(scope="module")
def model():
    return rarm.Model.load(TINY_MODEL)


def blocked(frames, value=(0, 0, 0)):
    """A dark block over the rows above the square's, which the demonstration shows as the gradient only."""
    out = frames.copy()
    out[:, 2:14, 10:50] = value
    return out


def test_find_overlay_marks_the_block_and_not_the_demonstrations_own_frames():
    demo = moving_square(12)
    mask = rarm.find_overlay(demo, blocked(demo)[0], min_area=0.05)
    assert mask.shape == (H, W) and mask.dtype == bool
    assert mask[2:14, 10:50].all() and not mask[30:, :].any()
    assert rarm.find_overlay(demo, demo[6]) is None
    assert rarm.find_overlay(demo, blocked(demo)[0], min_area=0.5) is None


def test_a_clean_episode_is_scored_as_a_reward_session_and_a_blocked_one_is_repaired(model):
    demo = moving_square(12)
    plain = rarm.RewardSession(rarm.Reference.from_frames(demo, model), keep_scores=True)
    expected = [step_fields(s) for s in plain.push_all(demo)]
    session = rarm.OverlayRepairSession(demo, model, keep_scores=True, min_area=0.05)
    assert [step_fields(s) for s in session.push_all(demo)] == expected
    assert session.overlay_area == 0
    session.reset()
    repaired = [step_fields(s) for s in session.push_all(blocked(demo))]
    assert session.overlay_area > 0.15
    assert repaired == expected  # the block hid only what the demonstration always shows there
    plain.reset()
    assert [step_fields(s) for s in plain.push_all(blocked(demo))] != expected


def test_bad_input_names_the_problem_and_the_session_stays_usable(model):
    demo = moving_square(12)
    session = rarm.OverlayRepairSession(demo, model)
    session.push(demo[0])
    with pytest.raises(rarm.Error, match="the frame is 32x24 but the demonstration's frames are 64x48"):
        session.push(np.zeros((24, 32, 3), np.uint8))
    assert session.frames_seen == 1
    session.push(demo[1])
    with pytest.raises(rarm.Error, match="min_area must be in"):
        rarm.OverlayRepairSession(demo, model, min_area=2.0)
