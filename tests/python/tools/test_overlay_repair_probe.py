# SPDX-License-Identifier: Apache-2.0
"""tools/overlay_repair_probe.py: the perturbations it redraws, the exact overlays, and how it sums rewards (what
the runtime finds and repairs: tests/experimental/test_overlay_repair.cpp and tests/python/bindings)."""
import pytest

from overlay_repair_probe import audit_summary, exact_mask, glare, occlusion, summarise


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
