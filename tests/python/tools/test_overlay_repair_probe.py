# SPDX-License-Identifier: Apache-2.0
"""tools/overlay_repair_probe.py: where it finds an overlay, where it finds none, and how it sums rewards."""
import numpy as np
import pytest

from overlay_repair_probe import audit_summary, exact_mask, fill_holes, glare, occlusion, overlay_mask, summarise


def demonstration(frames=6, size=64):
    """A textured still scene with a dark square that moves along the diagonal."""
    rng = np.random.default_rng(0)
    scene = rng.integers(60, 120, (size, size, 3), dtype=np.uint8)
    out = np.repeat(scene[None], frames, axis=0)
    for t in range(frames):
        out[t, 8 * t:8 * t + 8, 8 * t:8 * t + 8] = 20
    return out


def test_a_patch_unlike_the_demonstration_is_found_whole_and_grown():
    demo = demonstration()
    first = demo[0].copy()
    first[20:44, 30:54] = 250  # a highlight no demonstration frame shows there
    mask = overlay_mask(demo, first, level=40, grow=2, min_area=0.05)
    assert mask is not None
    assert mask[20:44, 30:54].all()
    assert mask[18, 40] and not mask[15, 40]  # grown by 2 pixels, no further
    assert mask.sum() < 30 * 30


def test_what_the_demonstration_shows_somewhere_in_time_is_no_overlay():
    demo = demonstration()
    assert overlay_mask(demo, demo[0], 40, 3, 0.01) is None
    assert overlay_mask(demo, demo[-1], 40, 3, 0.01) is None  # the square where it ends: a reversed rollout's start


def test_an_overlay_smaller_than_the_minimum_area_is_left_alone():
    demo = demonstration()
    first = demo[0].copy()
    first[10:16, 40:46] = 250  # 36 of 4096 pixels, grown: under 5 %
    assert overlay_mask(demo, first, 40, 1, min_area=0.05) is None
    assert overlay_mask(demo, first, 40, 1, min_area=0.005) is not None


def test_holes_are_filled_but_not_what_reaches_the_border():
    ring = np.zeros((9, 9), bool)
    ring[2:7, 2:7] = True
    ring[4, 4] = False
    assert fill_holes(ring)[4, 4] and fill_holes(ring).sum() == 25
    notch = ring.copy()
    notch[0:5, 4] = False  # the hole opens to the top edge
    assert not fill_holes(notch)[4, 4]


def test_the_redrawn_perturbations_change_what_eval_changes():
    mask = exact_mask(occlusion, (128, 128, 3))
    assert mask.sum() == 64 * 64 and mask[32:96, 32:96].all()
    bright = exact_mask(glare, (128, 128, 3))
    assert bright[51, 38] and bright[77, 90] and not bright[5, 5]
    assert exact_mask(lambda f: f, (8, 8, 3)) is None


def episode(reward, ungated=None, area=0.0):
    return {"binary": reward, "ungated": reward if ungated is None else ungated, "overlay_area": area}


def test_summary_shares_are_of_task_means_and_ratios_are_per_task():
    results = {
        "a": {"clean": {"success": [episode(4), episode(6)], "failure": [episode(1)], "reversed": [episode(0)]},
              "glare": {"success": [episode(3, area=0.1)], "failure": [episode(3, area=0.1)],
                        "reversed": [episode(1)]}},
        "b": {"clean": {"success": [episode(10)], "failure": [episode(5)], "reversed": [episode(2)]},
              "glare": {"success": [episode(0)], "failure": [episode(2)], "reversed": [episode(0)]}},
    }
    summary = summarise(results)
    assert summary["clean"]["binary"]["success_reward"] == pytest.approx(7.5)  # (5 + 10) / 2
    assert summary["clean"]["binary"]["failure_success"] == pytest.approx((1 / 5 + 5 / 10) / 2)
    assert summary["glare"]["binary"]["share_of_clean"] == pytest.approx(1.5 / 7.5)
    assert summary["glare"]["binary"]["failure_success"] == pytest.approx(1.0)  # b pays no success: left out
    assert summary["glare"]["repaired"] == pytest.approx(2 / 6)
    assert summary["clean"]["repaired"] == 0


def test_audit_rewards_are_relative_to_each_tasks_clean_success():
    results = {"a": {"clean": {"success": [episode(4), episode(6)]}}, "b": {"clean": {"success": [episode(0)]}}}
    audit = {"a": {"frozen": episode(1)}, "b": {"frozen": episode(2, area=0.2)}}
    summary = audit_summary(audit, results)
    assert summary["frozen"]["relative_reward"] == pytest.approx(0.2)  # b pays no success: left out
    assert summary["frozen"]["largest_overlay"] == pytest.approx(0.2)
