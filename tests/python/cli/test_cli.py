# SPDX-License-Identifier: Apache-2.0
"""The `rarm` command-line tool, run as a subprocess: every subcommand's output, files and exit status.

The binary is $RARM_BUILD_DIR/cli/rarm (default: build/). The videos are written here, small enough for the
tiny test model (32×32 input, clips of 3 frames at stride 2, so a clip spans 5 frames).
"""
import csv
import json
import math
import os
import pathlib
import re
import shutil
import struct
import subprocess

import cv2
import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
BUILD = pathlib.Path(os.environ.get("RARM_BUILD_DIR", ROOT / "build"))
RARM = BUILD / "cli" / "rarm"
MODEL = ROOT / "tests" / "data" / "tiny_model.safetensors"
CLIP_SPAN = 5  # (clip_length − 1) · frame_stride + 1 of the tiny model
COLUMNS = ["frame", "scored", "reward", "progress", "matched_clip", "score", "threshold", "confident"]

pytestmark = pytest.mark.skipif(not RARM.is_file(), reason=f"{RARM} is not built")


def run(*args, expect=0):
    result = subprocess.run([str(RARM), *map(str, args)], capture_output=True, text=True, timeout=120)
    assert result.returncode == expect, (
        f"exit {result.returncode}\nstdout:\n{result.stdout}\nstderr:\n{result.stderr}")
    return result


def write_video(path, frames, seed, size=(48, 40)):
    """A square sliding across a textured background: every frame differs, deterministically."""
    rng = np.random.default_rng(seed)
    width, height = size
    background = rng.integers(0, 256, (height, width, 3), dtype=np.uint8)
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 10, size)
    assert writer.isOpened()
    for t in range(frames):
        image = background.copy()
        x = int(t * (width - 12) / max(1, frames - 1))
        cv2.rectangle(image, (x, height // 3), (x + 12, height // 3 + 12), (40, 40, 220), cv2.FILLED)
        writer.write(image)
    writer.release()
    return path


@pytest.fixture(scope="module")
def videos(tmp_path_factory):
    folder = tmp_path_factory.mktemp("videos")
    return {
        "reference": write_video(folder / "reference.mp4", 12, seed=1),
        "rollout": write_video(folder / "rollout.mp4", 14, seed=2),
    }


def score(videos, tmp_path, *extra, name="steps.csv"):
    out = tmp_path / name
    result = run("score", "--reference", videos["reference"], "--rollout", videos["rollout"],
                 "--model", MODEL, "--threads", 1, "--quiet", "--out", out, *extra)
    return out, result


def read_csv(path):
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        assert reader.fieldnames == COLUMNS
        return list(reader)


def progress_increases(progress):
    previous, count = 0.0, 0
    for p in progress:
        count += p > previous
        previous = p
    return count


def test_version_and_help():
    assert re.fullmatch(r"rarm \d+\.\d+\.\d+\n", run("--version").stdout)
    top = run("--help").stdout
    for command in ("demo", "score", "calibrate", "compare", "eval", "adapt", "info"):
        assert command in top
        assert "--help" in run(command, "--help").stdout
    assert "--score-every K" in run("score", "--help").stdout
    assert run(expect=2).stderr.startswith("usage: rarm")


def test_score_csv_binary(videos, tmp_path):
    plot = tmp_path / "progress.png"
    out, result = score(videos, tmp_path, "--plot", plot)
    rows = read_csv(out)
    assert [int(r["frame"]) for r in rows] == list(range(14))
    progress = [float(r["progress"]) for r in rows]
    rewards = [float(r["reward"]) for r in rows]
    assert all(b >= a for a, b in zip(progress, progress[1:])), "progress decreased"
    for r in rows:
        if r["scored"] == "0":
            assert float(r["reward"]) == 0
            assert r["matched_clip"] == r["score"] == r["threshold"] == r["confident"] == ""
        else:
            assert 0 <= int(r["matched_clip"]) < 12 - CLIP_SPAN + 1
            assert r["confident"] == str(int(float(r["score"]) >= float(r["threshold"])))
    # The first full clip ends at frame CLIP_SPAN − 1; with --score-every 1 every later frame is scored.
    assert [r["scored"] for r in rows] == ["0"] * (CLIP_SPAN - 1) + ["1"] * (14 - CLIP_SPAN + 1)
    assert set(rewards) <= {0.0, 1.0}
    assert sum(rewards) == progress_increases(progress)
    assert f"frames 14, scored steps {14 - CLIP_SPAN + 1}" in result.stdout
    assert f"total reward {int(sum(rewards))}," in result.stdout
    image = cv2.imread(str(plot))
    assert image is not None and image.shape[0] > 100 and image.shape[1] > 100


def test_score_json_delta_every_third_frame(videos, tmp_path):
    out, _ = score(videos, tmp_path, "--mode", "delta", "--score-every", 3, name="steps.json")
    document = json.loads(out.read_text())
    steps = document["steps"]
    assert document["mode"] == "delta"
    assert [s["frame"] for s in steps] == list(range(14))
    assert all(list(s) == COLUMNS for s in steps)
    scored = [s["frame"] for s in steps if s["scored"]]
    assert scored and scored[0] >= CLIP_SPAN - 1
    assert all(b - a == 3 for a, b in zip(scored, scored[1:]))
    for s in steps:
        assert s["reward"] >= 0
        if not s["scored"]:
            assert s["reward"] == 0 and s["matched_clip"] is None and s["confident"] is None
    assert math.isclose(sum(s["reward"] for s in steps), steps[-1]["progress"], abs_tol=1e-5)
    assert document["summary"]["frames"] == 14
    assert document["summary"]["scored_steps"] == len(scored)


def test_score_ablation_modes(videos, tmp_path):
    ungated = read_csv(score(videos, tmp_path, "--mode", "ungated", name="ungated.csv")[0])
    assert all(r["confident"] == "1" for r in ungated if r["scored"] == "1")
    similarity = read_csv(score(videos, tmp_path, "--mode", "similarity", name="similarity.csv")[0])
    for r in similarity:
        expected = float(r["score"]) if r["scored"] == "1" else 0.0
        assert math.isclose(float(r["reward"]), expected, rel_tol=1e-5, abs_tol=1e-6)


def test_score_prints_a_table_by_default(videos):
    result = run("score", "--reference", videos["reference"], "--rollout", videos["rollout"],
                 "--model", MODEL, "--threads", 1, "--quiet")
    lines = result.stdout.splitlines()
    assert lines[0].split() == ["frame", "scored", "reward", "progress", "clip", "score", "threshold",
                                "confident"]
    assert len(lines) == 1 + 14 + 1 and lines[-1].startswith("frames 14,")
    assert result.stderr == ""


def calibration_table(stdout):
    return [[float(v) for v in line.split()] for line in stdout.splitlines()
            if re.fullmatch(r"\s*\d+\s+\d+(\s+-?[\d.]+){3}", line)]


def test_calibrate(videos, tmp_path):
    heatmap = tmp_path / "self.png"
    result = run("calibrate", "--reference", videos["reference"], "--model", MODEL, "--threads", 1,
                 "--heatmap", heatmap)
    clips = 12 - CLIP_SPAN + 1
    assert re.search(rf"^clips\s+{clips} \(clip length 3, stride 2\)$", result.stdout, re.M)
    spread = float(re.search(r"^score spread\s+(\S+)$", result.stdout, re.M)[1])
    assert spread > 0
    in_spreads = re.search(r"^slack\s+0\.5 \(score units\) = (\S+) x score spread$", result.stdout, re.M)
    assert in_spreads and math.isclose(float(in_spreads[1]), 0.5 / spread, rel_tol=1e-3)
    table = calibration_table(result.stdout)
    assert [int(row[0]) for row in table] == list(range(clips))
    for j, _start, progress, self_max, threshold in table:
        assert math.isclose(progress, j / (clips - 1), abs_tol=1e-4)
        assert math.isclose(threshold, self_max - 0.5, abs_tol=2e-4)
    image = cv2.imread(str(heatmap))
    assert image is not None and image.shape[0] > 100 and image.shape[1] > 100

    tighter = calibration_table(run("calibrate", "--reference", videos["reference"], "--model", MODEL,
                                    "--slack", 0.25, "--quiet").stdout)
    assert all(math.isclose(t[4], t[3] - 0.25, abs_tol=2e-4) for t in tighter)

    per_clip = run("calibrate", "--reference", videos["reference"], "--model", MODEL, "--slack", 0.5,
                   "--slack-unit", "step", "--quiet").stdout
    mean = re.search(r"^slack\s+(\S+) \(score units; the mean of the clips' own slacks\)", per_clip, re.M)
    slacks = [t[3] - t[4] for t in calibration_table(per_clip)]
    assert mean and math.isclose(float(mean[1]), sum(slacks) / len(slacks), abs_tol=2e-4)
    assert max(slacks) - min(slacks) > 1e-3  # each clip its own slack


def self_replay(stdout):
    """(pass fraction, passed, clips), (match fraction, matched, clips, mean |j* − j|) from rarm calibrate."""
    passed = re.search(r"^self pass\s+(\S+) \((\d+) of (\d+) clips, replayed, clear the gate", stdout, re.M)
    matched = re.search(r"^self match\s+(\S+) \((\d+) of (\d+) clips best match themselves\), "
                        r"mean \|j\* - j\| (\S+) clips$", stdout, re.M)
    assert passed and matched, stdout
    return ((float(passed[1]), int(passed[2]), int(passed[3])),
            (float(matched[1]), int(matched[2]), int(matched[3]), float(matched[4])))


def test_calibrate_self_replay_grows_with_the_slack(videos):
    clips = 12 - CLIP_SPAN + 1
    replays = [self_replay(run("calibrate", "--reference", videos["reference"], "--model", MODEL,
                               "--threads", 1, "--quiet", "--slack", slack).stdout)
               for slack in (0, 0.1, 0.5, 1000)]
    for (pass_fraction, passed, total), (match_fraction, matched, total_matched, offset) in replays:
        assert total == total_matched == clips
        assert 0 <= pass_fraction <= 1 and pass_fraction == pytest.approx(passed / clips, abs=1e-4)
        assert 0 <= match_fraction <= 1 and match_fraction == pytest.approx(matched / clips, abs=1e-4)
        assert 0 <= offset <= clips - 1
        assert (offset == 0) == (matched == clips)
    pass_fractions = [p[0] for p, _ in replays]
    assert pass_fractions == sorted(pass_fractions), "a larger slack lowered the self-pass fraction"
    assert pass_fractions[-1] == 1.0  # a slack beyond every score difference passes every clip
    assert len({m for _, m in replays}) == 1, "the best matches depend on the slack"


def test_calibrate_self_replay_matches_the_self_scores(videos):
    rarm = pytest.importorskip("rarm", reason="the rarm extension is not built")
    reference = rarm.Reference.from_file(str(videos["reference"]), rarm.Model.load(str(MODEL)), slack=0.05)
    scores, thresholds = np.asarray(reference.self_scores), np.asarray(reference.thresholds)
    best = scores.argmax(axis=1)  # the first maximum: ties go to the lowest clip, as in the gate
    clips = len(best)
    passed = int((scores[np.arange(clips), best] >= thresholds[best]).sum())
    matched = int((best == np.arange(clips)).sum())
    offset = float(np.abs(best - np.arange(clips)).mean())

    stdout = run("calibrate", "--reference", videos["reference"], "--model", MODEL, "--threads", 1, "--quiet",
                 "--slack", 0.05).stdout
    (_, cli_passed, _), (_, cli_matched, _, cli_offset) = self_replay(stdout)
    assert (cli_passed, cli_matched) == (passed, matched)
    assert cli_offset == pytest.approx(offset, rel=1e-3)


def test_calibrate_reads_an_image_folder(tmp_path):
    ramp = np.add.outer(np.arange(24), np.arange(24)).astype(np.uint8)  # contrast: blank references are refused
    for t in range(CLIP_SPAN + 1):
        cv2.imwrite(str(tmp_path / f"{t:03d}.png"), np.dstack([ramp + 30 * t] * 3))
    result = run("calibrate", "--reference", tmp_path, "--model", MODEL, "--quiet")
    assert re.search(r"^clips\s+2 ", result.stdout, re.M)


def test_match_colour_undoes_a_change_of_light_in_score_and_eval(tmp_path):
    # A textured reference as PNGs (lossless) and the same frames under other light: red 20 lower, green 25
    # higher, blue 10 lower; no level saturates, so matching the relit frames to the reference undoes it exactly.
    rng = np.random.default_rng(3)
    frames = [rng.integers(30, 200, (24, 24, 3), dtype=np.uint8) for _ in range(10)]
    reference, relit = tmp_path / "reference", tmp_path / "relit"
    for folder, shift in ((reference, (0, 0, 0)), (relit, (-20, 25, -10))):
        folder.mkdir()
        for t, rgb in enumerate(frames):
            cv2.imwrite(str(folder / f"{t:03d}.png"), (rgb.astype(int) + shift).astype(np.uint8)[..., ::-1])

    def steps(rollout, *extra):
        out = tmp_path / "steps.csv"
        run("score", "--reference", reference, "--rollout", rollout, "--model", MODEL, "--threads", 1, "--quiet",
            "--mode", "similarity", "--out", out, *extra)
        return read_csv(out)

    clean = steps(reference)
    assert steps(relit, "--match-colour") == clean
    assert steps(relit) != clean

    def metrics(*extra):
        run("eval", "--reference", reference, "--successes", relit, "--failures", relit, "--model", MODEL, "--quiet",
            "--no-audit", "--baselines", "pixels", "--modes", "similarity", "--json", tmp_path / "r.json", *extra)
        return [t["modes"] for t in json.loads((tmp_path / "r.json").read_text())["tasks"]]

    run("eval", "--reference", reference, "--successes", reference, "--failures", reference, "--model", MODEL,
        "--quiet", "--no-audit", "--baselines", "pixels", "--modes", "similarity", "--json", tmp_path / "r.json")
    expected = [t["modes"] for t in json.loads((tmp_path / "r.json").read_text())["tasks"]]
    assert metrics("--match-colour") == expected
    assert metrics() != expected


def test_repair_overlays_scores_a_rollout_under_a_still_highlight_as_the_clean_one(tmp_path):
    # A textured scene (levels 30-199) with a square sliding along rows 14-19, as PNGs, and the same frames under a
    # highlight over rows 0-7 that stays put: there the demonstration only ever shows the texture, so repairing the
    # highlight on both sides gives the clean rollout's scores.
    rng = np.random.default_rng(4)
    scene = rng.integers(30, 200, (24, 24, 3), dtype=np.uint8)
    reference, lit = tmp_path / "reference", tmp_path / "lit"
    for folder, highlight in ((reference, False), (lit, True)):
        folder.mkdir()
        for t in range(10):
            image = scene.copy()
            image[14:20, 2 * t:2 * t + 6] = (20, 20, 240)
            if highlight:
                image[0:8] = 250
            cv2.imwrite(str(folder / f"{t:03d}.png"), image[..., ::-1])

    def steps(rollout, *extra):
        out = tmp_path / "steps.csv"
        result = run("score", "--reference", reference, "--rollout", rollout, "--model", MODEL, "--threads", 1,
                     "--mode", "similarity", "--out", out, *extra)
        return read_csv(out), result.stderr

    clean, _ = steps(reference)
    repaired, stderr = steps(lit, "--repair-overlays")
    assert repaired == clean
    assert re.search(r"overlay repair: (\d+\.\d) % of the frame repaired", stderr).group(1) != "0.0"
    assert steps(lit)[0] != clean
    assert "overlay repair: 0.0 %" in steps(reference, "--repair-overlays")[1]


def test_align_view_undoes_a_moved_camera_in_score_and_eval(tmp_path):
    # Stripes a few pixels wide over broader waves, a square sliding across, as PNGs, and the same filmed by a
    # camera moved 3 pixels left (the uncovered column repeats the edge). Aligned, the moved rollout's similarity
    # rewards come closer to the reference's own; the reference itself is left as it is, in `score` and in `eval`.
    y, x = np.mgrid[0:48, 0:64]
    stripes = np.stack([128 + 50 * np.sin(x / 2.0) + 40 * np.cos(y / 6.0),
                        128 + 50 * np.sin((x + y) / 2.5) + 30 * np.cos(x / 7.0),
                        100 + 50 * np.cos(x / 3.0 - y / 2.2)], axis=-1).astype(np.uint8)
    reference, moved = tmp_path / "reference", tmp_path / "moved"
    reference.mkdir()
    moved.mkdir()
    for t in range(10):
        rgb = stripes.copy()
        rgb[18:26, 4 + 3 * t:12 + 3 * t] = 255
        cv2.imwrite(str(reference / f"{t:03d}.png"), rgb[..., ::-1])
        shifted = np.pad(rgb[:, 3:], ((0, 0), (0, 3), (0, 0)), mode="edge")
        cv2.imwrite(str(moved / f"{t:03d}.png"), shifted[..., ::-1])

    def rewards(rollout, *extra):
        out = tmp_path / "steps.csv"
        run("score", "--reference", reference, "--rollout", rollout, "--model", MODEL, "--threads", 1, "--quiet",
            "--mode", "similarity", "--out", out, *extra)
        return np.array([float(row["reward"]) for row in read_csv(out)])

    clean = rewards(reference)
    assert np.array_equal(rewards(reference, "--align-view"), clean)
    assert np.abs(rewards(moved, "--align-view") - clean).sum() < 0.5 * np.abs(rewards(moved) - clean).sum()

    def metrics(rollout, *extra):
        run("eval", "--reference", reference, "--successes", rollout, "--failures", rollout, "--model", MODEL,
            "--quiet", "--no-audit", "--baselines", "pixels", "--modes", "similarity", "--json", tmp_path / "r.json",
            *extra)
        return [t["modes"] for t in json.loads((tmp_path / "r.json").read_text())["tasks"]]

    assert metrics(reference, "--align-view") == metrics(reference)
    assert metrics(moved, "--align-view") != metrics(moved)


def test_focus_crops_reference_and_rollout_in_calibrate_score_and_eval(tmp_path):
    # A square sliding over the middle of a textured, still 64 × 64 view, as PNGs. With --focus, the commands see
    # what they would see of the frames cropped by hand to the window `calibrate` prints.
    y, x = np.mgrid[0:64, 0:64]
    texture = np.stack([120 + 50 * np.sin(x / 2.0) + 40 * np.cos(y / 6.0), 128 + 50 * np.cos((x + y) / 3.0),
                        100 + 50 * np.sin(x / 3.0 - y / 2.2)], axis=-1).astype(np.uint8)
    frames = []
    for t in range(10):
        rgb = texture.copy()
        rgb[28:34, 20 + 2 * t:26 + 2 * t] = 255
        frames.append(rgb)

    def folder(name, images):
        path = tmp_path / name
        path.mkdir()
        for t, rgb in enumerate(images):
            cv2.imwrite(str(path / f"{t:03d}.png"), rgb[..., ::-1])
        return path

    reference, rollout = folder("reference", frames), folder("rollout", frames[::-1])
    stdout = run("calibrate", "--reference", reference, "--model", MODEL, "--quiet", "--focus").stdout
    window = re.search(r"^focus\s+left (\S+), top (\S+), side (\S+) \(of the frame's width and height\)$", stdout,
                       re.M)
    assert window, stdout
    left, top, side = (round(float(v) * 64) for v in window.groups())
    assert side == 48  # 3/4 of the side: the square's path is smaller
    assert not re.search(r"^focus", run("calibrate", "--reference", reference, "--model", MODEL, "--quiet").stdout,
                         re.M)
    cropped_reference = folder("cropped_reference", [f[top:top + side, left:left + side] for f in frames])
    cropped_rollout = folder("cropped_rollout", [f[top:top + side, left:left + side] for f in frames[::-1]])

    def rewards(ref, roll, *extra):
        out = tmp_path / "steps.csv"
        run("score", "--reference", ref, "--rollout", roll, "--model", MODEL, "--threads", 1, "--quiet",
            "--mode", "similarity", "--out", out, *extra)
        return [row["reward"] for row in read_csv(out)]

    by_hand = rewards(cropped_reference, cropped_rollout)
    assert rewards(reference, rollout, "--focus") == by_hand
    assert rewards(reference, rollout) != by_hand

    def metrics(ref, roll, *extra):
        run("eval", "--reference", ref, "--successes", roll, "--failures", roll, "--model", MODEL, "--quiet",
            "--no-audit", "--baselines", "none", "--modes", "similarity", "--json", tmp_path / "r.json", *extra)
        return [t["modes"] for t in json.loads((tmp_path / "r.json").read_text())["tasks"]]

    assert metrics(reference, rollout, "--focus") == metrics(cropped_reference, cropped_rollout)


def test_compare(videos, tmp_path):
    heatmap = tmp_path / "matrix.png"
    result = run("compare", "--reference", videos["reference"], "--rollout", videos["rollout"],
                 "--model", MODEL, "--threads", 1, "--quiet", "--heatmap", heatmap, "--score-every", 2)
    scored = len(range(CLIP_SPAN - 1, 14, 2))
    assert result.stdout.startswith(f"{scored} scored steps x {12 - CLIP_SPAN + 1} reference clips")
    image = cv2.imread(str(heatmap))
    assert image is not None and image.shape[0] > 100 and image.shape[1] > 100


def safetensors_header(path):
    data = path.read_bytes()
    (length,) = struct.unpack("<Q", data[:8])
    return json.loads(data[8:8 + length])


def test_info_lists_config_and_every_tensor():
    stdout = run("info", MODEL).stdout
    header = safetensors_header(MODEL)
    config = json.loads(header.pop("__metadata__")["rarm.config"])
    for key in config:
        assert re.search(rf"^\s+{key}\s", stdout, re.M), key
    listed = {}
    for line in stdout.splitlines():
        match = re.fullmatch(r"\s+(\S+)\s+(F32|F16|BF16)\s+\[([\d, ]*)\]", line)
        if match:
            listed[match[1]] = (match[2], [int(d) for d in match[3].split(", ") if d])
    assert listed == {name: (entry["dtype"], entry["shape"]) for name, entry in header.items()}
    assert re.search(r"^parameters\s+\d+$", stdout, re.M)


def demo_rewards(stdout):
    """{outcome: [reward, ...]} from the rows of `rarm demo`'s table."""
    rewards = {"success": [], "failure": []}
    for line in stdout.splitlines():
        fields = line.split()
        if len(fields) == 7 and fields[1] in rewards:
            rewards[fields[1]].append(float(fields[2]))
    return rewards


def test_demo_pays_the_bundled_success_more_than_the_failure(tmp_path):
    """The README's first command: the shipped model on the bundled drawer-open episodes."""
    plot = tmp_path / "demo.png"
    result = run("demo", "--plot", plot, "--quiet")
    rewards = demo_rewards(result.stdout)
    assert len(rewards["success"]) == 1 and len(rewards["failure"]) == 1, result.stdout
    assert rewards["success"][0] >= 2 * rewards["failure"][0] > 0, result.stdout
    assert "the successes earn 3.00 times what the failures earn" in result.stdout
    assert cv2.imread(str(plot)) is not None


def test_demo_on_a_manifest_of_its_own(videos, tmp_path):
    (tmp_path / "manifest.json").write_text(json.dumps({"episodes": [
        {"task": "slide", "role": "reference", "video": str(videos["reference"])},
        {"task": "slide", "role": "success", "video": str(videos["rollout"])},
        {"task": "slide", "role": "failure", "video": str(videos["reference"])}]}))
    result = run("demo", "--data", tmp_path, "--model", MODEL, "--mode", "delta", "--plot", tmp_path / "d.png",
                 "--quiet")
    assert "slide: delta reward against reference.mp4" in result.stdout
    rewards = demo_rewards(result.stdout)
    for outcome, rollout in (("success", videos["rollout"]), ("failure", videos["reference"])):
        score = run("score", "--reference", videos["reference"], "--rollout", rollout, "--model", MODEL,
                    "--mode", "delta", "--quiet").stdout
        total = float(re.search(r"total reward (\S+),", score).group(1))
        assert rewards[outcome] == [pytest.approx(total, abs=1e-3)], (result.stdout, score)
    (tmp_path / "manifest.json").write_text(json.dumps({"episodes": []}))
    assert "holds 0 tasks" in run("demo", "--data", tmp_path, "--model", MODEL, expect=2).stderr


def test_missing_reference_names_the_file(videos, tmp_path):
    missing = tmp_path / "no_such_reference.mp4"
    result = run("score", "--reference", missing, "--rollout", videos["rollout"], "--model", MODEL, expect=1)
    assert "no_such_reference.mp4" in result.stderr


def test_usage_errors_exit_2(videos):
    assert "--bogus" in run("score", "--reference", videos["reference"], "--bogus", expect=2).stderr
    assert "--rollout" in run("score", "--reference", videos["reference"], "--model", MODEL, expect=2).stderr
    assert "--mode" in run("score", "--reference", videos["reference"], "--rollout", videos["rollout"],
                           "--mode", "greedy", expect=2).stderr
    assert "--out" in run("score", "--reference", videos["reference"], "--rollout", videos["rollout"],
                          "--out", "steps.txt", expect=2).stderr
    assert "--threads" in run("calibrate", "--reference", videos["reference"], "--threads", 0,
                              expect=2).stderr
    run("no-such-command", expect=2)


def test_reference_too_short_for_one_clip(tmp_path):
    short = write_video(tmp_path / "short.mp4", CLIP_SPAN - 1, seed=3)
    result = run("calibrate", "--reference", short, "--model", MODEL, expect=1)
    assert "4 frames" in result.stderr and "at least 5" in result.stderr


def test_eval_from_a_manifest_reports_every_mode_and_condition(tmp_path):
    for name, frames, seed in [("ref.mp4", 12, 1), ("ok1.mp4", 14, 2), ("ok2.mp4", 13, 3), ("bad.mp4", 12, 4)]:
        write_video(tmp_path / name, frames, seed)
    manifest = {"episodes": [
        {"task": "slide", "role": "reference", "video": "ref.mp4"},
        {"task": "slide", "role": "success", "video": "ok1.mp4"},
        {"task": "slide", "role": "success", "video": "ok2.mp4"},
        {"task": "slide", "role": "failure", "video": "bad.mp4"},
    ]}
    (tmp_path / "manifest.json").write_text(json.dumps(manifest))
    result = run("eval", "--benchmark", tmp_path / "manifest.json", "--model", MODEL, "--quiet",
                 "--modes", "binary,delta", "--perturb", "glare,2x-faster", "--json", tmp_path / "r.json",
                 "--out", tmp_path / "r.md", "--plots", tmp_path / "plots")
    report = json.loads((tmp_path / "r.json").read_text())
    # the pixel baseline is evaluated beside the model by default
    assert [(t["task"], t["comparator"]) for t in report["tasks"]] == [
        ("slide", "tiny_model"), ("slide", "pixels"), ("mean", "tiny_model"), ("mean", "pixels")]
    for task in report["tasks"][:2]:
        slide = task["modes"]
        assert set(slide) == {"binary", "delta"}
        assert set(slide["binary"]["perturbed"]) == {"glare", "2x-faster"}
        for metrics in [slide["binary"]["clean"], *slide["binary"]["perturbed"].values()]:
            for voc in ("voc", "reversed_voc", "progress_voc"):
                assert metrics[voc] is None or -1.0 <= metrics[voc] <= 1.0
            assert metrics["auc"] is None or 0.0 <= metrics["auc"] <= 1.0
        # delta rewards sum to the final progress
        clean = slide["delta"]["clean"]
        assert clean["success_reward"] == pytest.approx(clean["success_final_progress"], abs=1e-5)
    assert "reward mode `binary`" in result.stdout and (tmp_path / "r.md").read_text() == result.stdout
    assert "| mean | tiny_model |" in result.stdout and "| mean | pixels |" in result.stdout
    for comparator in ("tiny_model", "pixels"):
        for mode in ("binary", "delta"):
            assert cv2.imread(str(tmp_path / "plots" / f"slide_{comparator}_{mode}.png")) is not None


def test_eval_compare_gates_replays_the_rows_as_a_run_with_that_gate(tmp_path):
    for name, frames, seed in [("ref.mp4", 14, 1), ("ok.mp4", 16, 2), ("bad.mp4", 14, 4)]:
        write_video(tmp_path / name, frames, seed)
    common = ["eval", "--reference", tmp_path / "ref.mp4", "--successes", tmp_path / "ok.mp4", "--failures",
              tmp_path / "bad.mp4", "--model", MODEL, "--quiet", "--baselines", "none", "--no-audit", "--modes",
              "binary,delta"]
    run(*common, "--compare-gates", "track-pace=0.5", "--json", tmp_path / "both.json")
    run(*common, "--track-pace", "0.5", "--json", tmp_path / "paced.json")
    run(*common, "--json", tmp_path / "paper.json")
    both, paced, paper = (json.loads((tmp_path / f"{n}.json").read_text())["tasks"][0]["modes"]
                          for n in ("both", "paced", "paper"))
    assert set(both) == {"binary", "delta", "binary@track-pace=0.5", "delta@track-pace=0.5"}
    for mode in ("binary", "delta"):
        assert both[mode] == paper[mode]
        assert both[f"{mode}@track-pace=0.5"] == paced[mode]
    for bad in ("pace=1", "track-pace=-1", "track-pace=x"):
        refused = run(*common, "--compare-gates", bad, expect=2)
        assert "--compare-gates" in refused.stderr


def test_eval_rotates_the_reference_through_the_successes(tmp_path):
    for name, frames, seed in [("ref.mp4", 12, 1), ("ok1.mp4", 14, 2), ("ok2.mp4", 13, 3), ("bad.mp4", 12, 4)]:
        write_video(tmp_path / name, frames, seed)
    (tmp_path / "manifest.json").write_text(json.dumps({"episodes": [
        {"task": "slide", "role": "reference", "video": "ref.mp4"},
        {"task": "slide", "role": "success", "video": "ok1.mp4"},
        {"task": "slide", "role": "success", "video": "ok2.mp4"},
        {"task": "slide", "role": "failure", "video": "bad.mp4"},
    ]}))
    common = ["eval", "--benchmark", tmp_path / "manifest.json", "--model", MODEL, "--quiet", "--modes",
              "binary,ungated"]
    result = run(*common, "--no-audit", "--rotate-references", "--json", tmp_path / "r.json")
    assert "the mean over its references" in result.stdout
    slide = json.loads((tmp_path / "r.json").read_text())["tasks"][0]
    assert slide["references"] == 3
    assert [pathlib.Path(v).name for v in slide["reference_videos"]] == ["ref.mp4", "ok1.mp4", "ok2.mp4"]
    for mode in ("binary", "ungated"):
        per_reference = slide["modes"][mode]["per_reference"]
        assert len(per_reference) == 3
        assert slide["modes"][mode]["clean"]["success_reward"] == pytest.approx(
            sum(m["success_reward"] for m in per_reference) / 3)
    refused = run(*common, "--rotate-references", expect=1)
    assert "rotating the references measures clean rollouts only" in refused.stderr


def test_eval_baselines_none_a_checkpoint_and_bad_lists(tmp_path, videos):
    untrained = tmp_path / "untrained.safetensors"
    untrained.write_bytes(MODEL.read_bytes())
    common = ["eval", "--reference", videos["reference"], "--successes", videos["rollout"], "--failures",
              videos["reference"], "--model", MODEL, "--quiet", "--no-audit", "--json", tmp_path / "r.json"]
    run(*common, "--baselines", "none", "--window-step", 2)
    report = json.loads((tmp_path / "r.json").read_text())
    assert [t["comparator"] for t in report["tasks"]] == ["tiny_model", "tiny_model"]
    assert report["tasks"][0]["reference_clips"] == 4  # 12 frames, clips span 5, one every 2 frames
    run(*common, "--baselines", f"pixels,{untrained}")
    report = json.loads((tmp_path / "r.json").read_text())
    assert [t["comparator"] for t in report["tasks"]] == ["tiny_model", "pixels", "untrained"] * 2
    # the same checkpoint under another name scores the same
    assert report["tasks"][2]["modes"] == report["tasks"][0]["modes"]
    assert "none cannot be combined" in run(*common, "--baselines", "none,pixels", expect=2).stderr
    assert "both be reported as 'pixels'" in run(*common, "--baselines", "pixels,pixels", expect=2).stderr
    assert "both be reported as 'tiny_model'" in run(*common, "--baselines", MODEL, expect=2).stderr
    assert "--window-step needs an integer >= 1" in run(*common, "--window-step", 0, expect=2).stderr


def test_eval_a_mixture_of_a_checkpoint_with_itself_decides_as_the_checkpoint(tmp_path, videos):
    copy = tmp_path / "copy.safetensors"
    copy.write_bytes(MODEL.read_bytes())
    common = ["eval", "--reference", videos["reference"], "--successes", videos["rollout"], "--failures",
              videos["reference"], "--model", MODEL, "--quiet", "--no-audit", "--window-step", 1,
              "--modes", "binary,ungated", "--json", tmp_path / "r.json"]
    # Mixed with itself, the model's scores are divided by their spread: a slack in spread units keeps every
    # decision of the gate.
    run(*common, "--baselines", f"{MODEL}+{copy}", "--slack", 0.5, "--slack-unit", "spread")
    model, mixture = json.loads((tmp_path / "r.json").read_text())["tasks"][:2]  # the task; then the means
    assert mixture["comparator"] == "tiny_model+copy"
    assert mixture["modes"] == model["modes"]
    # --mixture-slack gives the mixture that slack whatever the model gets
    run(*common, "--baselines", f"{MODEL}+{copy}", "--mixture-slack", 0.5)
    assert json.loads((tmp_path / "r.json").read_text())["tasks"][1]["modes"] == mixture["modes"]
    assert "has an empty part" in run(*common, "--baselines", "pixels+", expect=2).stderr
    assert "--mixture-slack must be >= 0" in run(*common, "--mixture-slack", -1, expect=2).stderr


def test_choose_slack_for_the_model_the_pixel_baseline_and_a_mixture(tmp_path):
    for i in range(3):
        write_video(tmp_path / f"v{i}.mp4", 14, seed=10 + i)
    (tmp_path / "manifest.json").write_text(json.dumps([{"id": f"v{i}.mp4"} for i in range(3)]))
    mixture = f"{MODEL}+pixels"
    for extra, name in (([], str(MODEL)), (["--pixels"], "pixels"), (["--mixture", mixture], mixture)):
        result = run("choose-slack", "--data", tmp_path, "--model", MODEL, "--threads", 1, "--quiet",
                     "--json", tmp_path / "slack.json", *extra)
        report = json.loads((tmp_path / "slack.json").read_text())
        assert report["comparator"] == name and report["videos"] == 3
        assert report["slacks"] == [0.25 * k for k in range(1, 25)]
        assert report["chosen_slack"] in report["slacks"]
        for rates in (report["changed"], report["reversed"], report["other"]):
            assert all(0.0 <= r <= 1.0 for r in rates) and rates == sorted(rates)  # a wider slack accepts more
        assert f"chosen slack {report['chosen_slack']:g}" in result.stdout
    (tmp_path / "one" / "v0.mp4").parent.mkdir()
    shutil.copy(tmp_path / "v0.mp4", tmp_path / "one" / "v0.mp4")
    (tmp_path / "one" / "manifest.json").write_text(json.dumps([{"id": "v0.mp4"}]))
    assert "at least 2 videos" in run("choose-slack", "--data", tmp_path / "one", "--model", MODEL, "--quiet",
                                      expect=1).stderr
    assert "not both" in run("choose-slack", "--data", tmp_path, "--pixels", "--mixture", mixture, expect=2).stderr
    assert "at least two comparators" in run("choose-slack", "--data", tmp_path, "--mixture", "pixels",
                                             expect=2).stderr


def test_eval_pixel_slack_applies_to_the_pixel_baseline_only(tmp_path, videos):
    common = ["eval", "--reference", videos["reference"], "--successes", videos["rollout"], "--failures",
              videos["reference"], "--model", MODEL, "--quiet", "--no-audit", "--window-step", 1]
    reports = {}
    for slack in (0, 6):
        run(*common, "--pixel-slack", slack, "--json", tmp_path / f"r{slack}.json")
        reports[slack] = {t["comparator"]: t for t in json.loads((tmp_path / f"r{slack}.json").read_text())["tasks"]
                          if t["task"] != "mean"}
    assert reports[0]["tiny_model"] == reports[6]["tiny_model"]
    # the gate accepts a superset of the matches at the wider slack, so the final progress cannot fall
    narrow, wide = (reports[k]["pixels"]["modes"]["binary"]["clean"] for k in (0, 6))
    assert wide["success_final_progress"] >= narrow["success_final_progress"]
    assert wide["success_final_progress"] > 0
    assert "--pixel-slack must be >= 0" in run(*common, "--pixel-slack", -1, expect=2).stderr
    assert "--pixel-slack-unit needs --pixel-slack" in run(*common, "--pixel-slack-unit", "step", expect=2).stderr
    # A pixel score is at most 2 (a clip against itself) and these videos' best matches score above 0: Δ = 2 in score
    # units passes every match, as no gate would; 2 spreads do not.
    for unit in ("score", "spread"):
        run(*common, "--pixel-slack", 2, "--pixel-slack-unit", unit, "--modes", "binary,ungated",
            "--json", tmp_path / f"{unit}.json")
    pixels = {unit: next(t["modes"] for t in json.loads((tmp_path / f"{unit}.json").read_text())["tasks"]
                         if t["comparator"] == "pixels" and t["task"] != "mean") for unit in ("score", "spread")}
    assert pixels["score"]["binary"]["clean"] == pixels["score"]["ungated"]["clean"]
    assert pixels["spread"]["binary"]["clean"] != pixels["spread"]["ungated"]["clean"]


def test_eval_rejects_a_manifest_without_reference(tmp_path):
    write_video(tmp_path / "ok.mp4", 12, 2)
    (tmp_path / "m.json").write_text(json.dumps(
        {"episodes": [{"task": "slide", "role": "success", "video": "ok.mp4"}]}))
    result = run("eval", "--benchmark", tmp_path / "m.json", "--model", MODEL, expect=1)
    assert "task slide has no reference" in result.stderr


def parameter_count(model):
    return int(re.search(r"^parameters\s+(\d+)$", run("info", model).stdout, re.M)[1])


def test_adapt_writes_a_checkpoint_the_runtime_loads(tmp_path):
    pytest.importorskip("torch")
    from square_videos import write_square_video, write_video_folder  # 32×32 PNG frames of a sliding square

    write_square_video(tmp_path / "reference", 40, (0, 0, 255), 0)
    others = tmp_path / "other videos"  # a space in the path: no shell in between
    colours = [(0, 255, 0), (255, 0, 0), (0, 255, 255), (255, 255, 0), (255, 0, 255), (200, 200, 200)]
    write_video_folder(others, 30, colours, 5)  # train.adapt rehearses on 6 other videos per step
    out = tmp_path / "adapted.safetensors"

    result = run("adapt", "--reference", tmp_path / "reference", "--model", MODEL, "--out", out, "--steps", 2,
                 "--data", others, "--threads", 1, "--quiet")
    parameters = parameter_count(MODEL)
    assert result.stdout == f"adapted model {out} ({parameters} parameters, loads in the runtime)\n"
    assert result.stderr == ""  # --quiet holds back train.adapt's output when it succeeds
    assert safetensors_header(out).keys() == safetensors_header(MODEL).keys()
    assert out.read_bytes() != MODEL.read_bytes()
    assert parameter_count(out) == parameters


def test_adapt_usage_and_setup_errors(tmp_path, videos):
    out = tmp_path / "adapted.safetensors"
    assert "--out" in run("adapt", "--reference", videos["reference"], "--model", MODEL, expect=2).stderr
    assert "not both" in run("adapt", "--reference", videos["reference"], "--out", out, "--steps", 1,
                             "--minutes", 1, expect=2).stderr
    assert "--minutes needs a number > 0" in run("adapt", "--reference", videos["reference"], "--out", out,
                                                 "--minutes", 0, expect=2).stderr
    missing = tmp_path / "no_such_folder" / "adapted.safetensors"
    assert "its folder does not exist" in run("adapt", "--reference", videos["reference"], "--model", MODEL,
                                              "--out", missing, expect=1).stderr
    environment = {**os.environ, "RARM_TOOLS_DIR": str(tmp_path)}
    result = subprocess.run([str(RARM), "adapt", "--reference", str(videos["reference"]), "--model",
                             str(MODEL), "--out", str(out)],
                            capture_output=True, text=True, env=environment, timeout=60)
    assert result.returncode == 1 and "set RARM_TOOLS_DIR" in result.stderr
    assert not out.exists()
