# SPDX-License-Identifier: Apache-2.0
"""tools/reward_quality.py's tables: rewards by failure mode, test split beside validation split, all references
beside the given one, match tracking beside the paper's rule, perturbations and clean rollouts without and with
colour matching, whole frames beside focused ones (hand-made rows)."""
from reward_quality import (failure_mode_table, focus_section, frame_maps_section, perturbed_section, step_gate_section,
                            reference_spread, rotated_section, tracking_section, validation_section)


def row(task, role, reward, mode="none", policy="success", progress=1.0):
    return {"task": task, "role": role, "failure_mode": mode, "policy": policy, "reward": reward,
            "final_progress": progress}


def test_failures_are_relative_to_their_tasks_mean_success():
    rows = [row("a", "success", 4.0), row("a", "success", 6.0),
            row("a", "failure", 5.0, "undo", "open_then_close", 0.5),
            row("a", "failure", 5.0, "undo", "open_then_close", 0.0),
            row("a", "failure", 0.0, "stall", "stall_half", 0.2),
            row("b", "success", 2.0),
            row("b", "failure", 1.0, "undo", "press_then_leave", 1.0)]
    lines = failure_mode_table(rows)
    assert "| a | undo (open_then_close) | 2 | 1.00 | 0.25 |" in lines
    assert "| a | stall (stall_half) | 1 | 0.00 | 0.20 |" in lines
    assert "| b | undo (press_then_leave) | 1 | 0.50 | 1.00 |" in lines
    # The mean of the tasks' ratios (not of the rollouts'); final progress over all its rollouts.
    assert "| mean over tasks | undo | 3 | 0.75 | 0.50 |" in lines
    assert "| mean over tasks | stall | 1 | 0.00 | 0.20 |" in lines


def test_a_task_whose_successes_earn_nothing_has_no_ratio():
    lines = failure_mode_table([row("a", "success", 0.0), row("a", "failure", 1.0, "stall", "stall_half")])
    assert "| a | stall (stall_half) | 1 | — | 1.00 |" in lines
    assert not any(line.startswith("| mean") for line in lines)


def test_validation_section_pairs_the_splits_and_names_the_largest_gap():
    def means(voc, ratio):
        return {"voc": voc, "reversed_voc": -0.5, "progress_voc": 0.9, "failure_success_ratio": ratio, "auc": 0.6}

    test = {"model": means(0.66, 0.77), "pixels": means(0.12, 1.83)}
    validation = {"model": means(0.53, 1.21), "pixels": means(0.12, 4.83)}
    lines = validation_section("model", ["pixels", "model"], lambda c, mode: test[c],
                               lambda c, mode: validation[c])
    assert "| binary | model | 0.66 / 0.53 | -0.50 / -0.50 | 0.77 / 1.21 | 0.60 / 0.60 |" in lines
    assert "| ungated | pixels | 0.12 / 0.12 | -0.50 / -0.50 | 1.83 / 4.83 | 0.60 / 0.60 |" in lines
    gap = next(line for line in lines if line.startswith("The largest gap"))
    assert "failure success ratio: 0.77 on the test split, 1.21 on validation (0.44 apart)" in gap
    # The targets are judged again on the validation split's means.
    assert "- voc 0.53 (target >= 0.8): missed" in lines
    assert "- failure success ratio 1.21 (target <= 0.5): missed" in lines


def test_rotated_section_sets_all_references_beside_the_given_one():
    def means(voc, ratio, auc=0.6):
        return {"voc": voc, "reversed_voc": -0.5, "progress_voc": 0.9, "failure_success_ratio": ratio, "auc": auc}

    rotated = {"test": {"model": means(0.61, 0.82), "pixels": means(0.10, 2.0)},
               "validation": {"model": means(0.58, 0.91, 0.62), "pixels": means(0.11, 3.0)}}
    single = {"test": {"model": means(0.66, 0.77)}, "validation": {"model": means(0.53, 1.21, 0.50)}}
    lines = rotated_section("model", ["pixels", "model"], lambda c, mode: rotated["test"][c],
                            lambda c, mode: rotated["validation"][c], lambda c, mode: single["test"][c],
                            lambda c, mode: single["validation"][c])
    assert "| binary | model | 0.61 / 0.58 | -0.50 / -0.50 | 0.82 / 0.91 | 0.60 / 0.62 |" in lines
    on_validation = next(line for line in lines if "on the validation split" in line)
    assert "VOC 0.58 over all references against 0.53 with the given reference" in on_validation
    assert "failure/success 0.91 against 1.21, AUC 0.62 against 0.50" in on_validation
    assert lines.count("- voc 0.61 (target >= 0.8): missed") == 1
    # Reversed VOC ties with the pixels' here: a tie is not a win.
    assert "- beats the pixel baseline on 3 of 4 mean metrics (voc, failure_success_ratio, auc)" in lines


def test_reference_spread_gives_ranges_and_the_spread_of_a_one_reference_mean():
    def metrics(voc, ratio):
        return {"voc": voc, "reversed_voc": -0.5, "failure_success_ratio": ratio, "auc": None}

    def task(name, per_reference):
        return {"task": name, "comparator": "model", "modes": {"binary": {"per_reference": per_reference}}}

    rows = [task("a", [metrics(0.2, 1.0), metrics(0.6, 0.6)]), task("b", [metrics(0.5, 0.8), metrics(0.5, 0.8)]),
            {"task": "mean", "comparator": "model", "modes": {"binary": {"per_reference": []}}},
            task("c", [])]
    lines = reference_spread("model", rows, "test")
    assert "| a | 2 | 0.20 – 0.60 | -0.50 – -0.50 | 0.60 – 1.00 | — |" in lines
    assert "| b | 2 | 0.50 – 0.50 | -0.50 – -0.50 | 0.80 – 0.80 | — |" in lines
    assert not any(line.startswith("| c |") for line in lines)
    # Task a's references are 0.2 apart from their mean, b's agree: sd of the two-task mean = 0.2 / 2.
    summary = lines[-1]
    assert "0.10 (voc), 0.00 (reversed voc), 0.10 (failure success ratio), — (auc)." in summary


def test_tracking_section_sets_the_tracked_means_beside_the_papers():
    def means(voc, ratio):
        return {"voc": voc, "reversed_voc": -0.5, "progress_voc": 0.9, "failure_success_ratio": ratio, "auc": 0.6}

    paper = {"model": means(0.56, 0.84), "pixels": means(0.20, 1.25)}
    tracked = {"model": means(0.68, 0.81), "pixels": means(0.30, 0.95)}
    lines = tracking_section("model", ["pixels", "model"], 2.0,
                             {"validation, every reference": lambda c, mode: paper[c]},
                             {"validation, every reference": lambda c, mode: tracked[c]})
    assert "## Match tracking (beyond the paper): `--track-pace 2`" in lines
    assert ("| validation, every reference | binary | model | 0.56 / 0.68 | -0.50 / -0.50 | 0.84 / 0.81 | "
            "0.60 / 0.60 |") in lines
    assert ("| validation, every reference | ungated | pixels | 0.20 / 0.30 | -0.50 / -0.50 | 1.25 / 0.95 | "
            "0.60 / 0.60 |") in lines
    # The verdict is the tracked model's against the tracked pixel baseline.
    assert "- voc 0.68 (target >= 0.8): missed" in lines
    assert "- beats the pixel baseline on 2 of 4 mean metrics (voc, failure_success_ratio)" in lines


def means_row(comparator, clean, perturbed):
    """A `rarm eval --json` mean row: binary metrics on the clean rollouts and under each perturbation."""
    return {"task": "mean", "comparator": comparator, "modes": {"binary": {"clean": clean, "perturbed": perturbed}}}


def test_perturbed_section_sets_the_mapped_metrics_beside_the_papers():
    def metrics(voc, ratio=None):
        return {"voc": voc, "reversed_voc": -0.4, "progress_voc": 0.7, "failure_success_ratio": ratio, "auc": 0.5}

    paper = [means_row("model", metrics(0.6, 0.7), {"colour-shift": metrics(0.0), "warp": metrics(0.0)}),
             {"task": "a", "comparator": "model", "modes": {}},  # per-task rows are not shown
             means_row("pixels", metrics(0.1, 2.0), {"colour-shift": metrics(0.0), "warp": metrics(0.0)})]
    matched = [means_row("model", metrics(0.58, 0.72), {"colour-shift": metrics(0.55, 0.8), "warp": metrics(0.1)})]
    aligned = [means_row("model", metrics(0.57, 0.73), {"colour-shift": metrics(0.54, 0.8), "warp": metrics(0.5, 0.6)}),
               means_row("pixels", metrics(0.2, 1.5), {"colour-shift": metrics(0.1), "warp": metrics(0.15)})]
    lines = perturbed_section(paper, [matched, aligned], 10)
    assert ("| clean | model | 0.60 / 0.58 / 0.57 | -0.40 / -0.40 / -0.40 | 0.70 / 0.70 / 0.70 | 0.70 / 0.72 / 0.73 | "
            "0.50 / 0.50 / 0.50 |") in lines
    assert ("| warp | model | 0.00 / 0.10 / 0.50 | -0.40 / -0.40 / -0.40 | 0.70 / 0.70 / 0.70 | — / — / 0.60 | "
            "0.50 / 0.50 / 0.50 |") in lines
    # A comparator a run did not score gets dashes in that run's place.
    assert ("| warp | pixels | 0.00 / — / 0.15 | -0.40 / — / -0.40 | 0.70 / — / 0.70 | — / — / — | "
            "0.50 / — / 0.50 |") in lines
    assert not any(line.startswith("| clean | a") for line in lines)
    assert perturbed_section([], [[], []], 10)[-1].startswith("| not measured in this run")


def test_frame_maps_section_sets_the_mapped_means_beside_the_tracked():
    def means(voc, ratio):
        return {"voc": voc, "reversed_voc": -0.5, "progress_voc": 0.9, "failure_success_ratio": ratio, "auc": 0.6}

    tracked = {"model": means(0.76, 0.78), "pixels": means(0.20, 1.20)}
    matched = {"model": means(0.74, 0.80), "pixels": means(0.25, 1.10)}
    aligned = {"model": means(0.73, 0.81), "pixels": means(0.26, 1.00)}
    lines = frame_maps_section("model", 2.0, lambda c, mode: tracked[c], lambda c, mode: matched[c],
                               lambda c, mode: aligned[c])
    assert ("| binary | model | 0.76 / 0.74 / 0.73 | -0.50 / -0.50 / -0.50 | 0.78 / 0.80 / 0.81 | "
            "0.60 / 0.60 / 0.60 |") in lines
    assert ("| ungated | pixels | 0.20 / 0.25 / 0.26 | -0.50 / -0.50 / -0.50 | 1.20 / 1.10 / 1.00 | "
            "0.60 / 0.60 / 0.60 |") in lines
    # The verdict is the aligned and matched model's.
    assert "- voc 0.73 (target >= 0.8): missed" in lines


def test_focus_section_sets_the_focused_means_beside_the_whole_frames():
    def means(voc, ratio):
        return {"voc": voc, "reversed_voc": -0.5, "progress_voc": 0.9, "failure_success_ratio": ratio, "auc": 0.6}

    whole = {"model": means(0.60, 0.76), "pixels": means(0.20, 0.81)}
    focused = {"model": means(0.70, 0.70)}
    key = ("test, every reference", "tracked")
    lines = focus_section("model", 2.0, {key: lambda c, mode: whole[c]}, {key: lambda c, mode: focused[c]})
    assert "## Focus (beyond the paper): `--focus`" in lines
    assert ("| test, every reference | tracked | ungated | 0.60 / 0.70 | -0.50 / -0.50 | 0.76 / 0.70 | "
            "0.60 / 0.60 |") in lines
    # The verdict is the focused model's against the pixel baseline on whole frames, which --focus does not crop.
    assert "`model` focused and tracked (binary), test, every reference:" in lines
    assert "- failure success ratio 0.70 (target <= 0.5): missed" in lines
    assert "- beats the pixel baseline on 2 of 4 mean metrics (voc, failure_success_ratio)" in lines


def test_step_gate_section_sets_the_step_gated_pixels_beside_the_model_and_the_spread_gate():
    def means(voc, ratio, success):
        return {"voc": voc, "reversed_voc": -0.3, "progress_voc": 0.9, "failure_success_ratio": ratio, "auc": 0.7,
                "success_reward": success, "failure_reward": success * ratio}

    spread = {"model": means(0.60, 0.76, 8.0), "pixels": means(0.20, 1.20, 0.5)}
    step = {"model": means(0.60, 0.76, 8.0), "pixels": means(0.87, 0.67, 11.0)}
    lines = step_gate_section("model", 2.0, 2.25, 0.75, {"test, every reference": lambda c, mode: spread[c]},
                              {"test, every reference": lambda c, mode: step[c]})
    assert "## A per-clip gate for the pixel baseline (beyond the paper): `--pixel-slack-unit step`" in lines
    assert "| test, every reference | model | its default | 0.60 | -0.30 | 0.76 | 0.70 | 8.00 | 6.08 |" in lines
    assert "| test, every reference | pixels | 2.25 spread | 0.20 | -0.30 | 1.20 | 0.70 | 0.50 | 0.60 |" in lines
    assert "| test, every reference | pixels | 0.75 step | 0.87 | -0.30 | 0.67 | 0.70 | 11.00 | 7.37 |" in lines
    # The step-gated pixels against the targets, then the model against them (no targets repeated).
    start = lines.index("`pixels` with the per-clip gate, test, every reference:")
    assert lines[start + 1] == "- voc 0.87 (target >= 0.8): met"
    assert lines[start + 4] == "`model` tracked against it:"
    assert lines[start + 5] == "- beats the pixel baseline on 0 of 4 mean metrics"
