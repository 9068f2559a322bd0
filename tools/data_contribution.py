#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Measures what each training source contributes and writes docs/data-contribution.md.

  /usr/bin/python3 tools/data_contribution.py [--build build] [--steps 350]

Trains rarm-tiny from the same seed for the same number of steps on the previous default's mix (the real
clips of ../shared/data/videos at weight 0.3 and the rendered play clips at 0.7; the shipped model adds play
clips with still twins, models/README.md), on the play clips alone and on the real clips alone; gives each
model its own gate slack with `rarm choose-slack` on the held-out play clips; and scores each on the
Meta-World benchmark set with `rarm eval` (binary and ungated rewards, the settings of
docs/reward-quality.md). The runs are shorter than the shipped model's (models/README.md), so the table
compares the sources with each other, not with the shipped model. The page names the commit whose training
code made the models. Outputs under runs/data-contribution/.
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
from reward_quality import HELDOUT_PLAY, METRICS, TRAINING_PLAY, fmt, render_play, run  # noqa: E402

REAL = ROOT.parent / "shared/data/videos"
PLAY = ROOT / "runs/play"
VARIANTS = {"real + play (previous default's mix)": [f"{REAL}:0.3", f"{PLAY}:0.7"], "play only": [f"{PLAY}:1"],
            "real only": [f"{REAL}:1"]}
MODES = ["binary", "ungated"]


def source_commit() -> str:
    """The checked-out commit, with "+changes" when tools/ (the training code) differs from it."""
    def git(*a):
        return subprocess.run(["git", *a], cwd=ROOT, capture_output=True, text=True, check=True).stdout.strip()
    return git("rev-parse", "--short", "HEAD") + ("+changes" if git("status", "--porcelain", "--", "tools") else "")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", type=pathlib.Path, default=ROOT / "build")
    parser.add_argument("--steps", type=int, default=350, help="training steps of every variant")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--benchmark", type=pathlib.Path, default=ROOT / "runs/benchmark/manifest.json")
    parser.add_argument("--work", type=pathlib.Path, default=ROOT / "runs/data-contribution")
    parser.add_argument("--page", type=pathlib.Path, default=ROOT / "docs/data-contribution.md")
    parser.add_argument("--skip-done", action="store_true", help="reuse outputs of an interrupted run")
    args = parser.parse_args()
    rarm, sim = args.build / "cli/rarm", args.build / "sim/rarm-sim"
    work = args.work.resolve()
    work.mkdir(parents=True, exist_ok=True)
    render_play(sim, PLAY, TRAINING_PLAY, args.threads)
    heldout = ROOT / "runs/play-heldout"
    render_play(sim, heldout, HELDOUT_PLAY, args.threads)
    manifest = args.benchmark.resolve()
    if not manifest.exists():
        run([sim, "benchmark", "--assets", ROOT.parent / "shared/data/metaworld/assets", "--out", manifest.parent])

    rows, commits = [], set()  # commits: whose training code made the models
    for index, (name, sources) in enumerate(VARIANTS.items()):
        out = work / f"variant{index}"
        model = out / "model.safetensors"
        if not (args.skip_done and model.exists()):
            data = [arg for source in sources for arg in ("--data", source)]
            # As in tools/retrain_rarm_tiny.sh: this workplace's OpenBLAS tuning variables slow torch down.
            env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")}
            run([sys.executable, "-m", "train.train", "--out", out, "--steps", args.steps, "--seed", 0,
                 "--threads", args.threads, *data], cwd=ROOT / "tools", env=env)
            (out / "commit.txt").write_text(source_commit())
        slack = out / "slack.json"
        if not (args.skip_done and slack.exists()):
            run([rarm, "choose-slack", "--model", model, "--data", heldout, "--threads", args.threads, "--quiet",
                 "--json", slack])
        kappa = json.loads(slack.read_text())["chosen_slack"]
        report = out / "eval.json"
        if not (args.skip_done and report.exists()):
            run([rarm, "eval", "--benchmark", manifest, "--model", model, "--baselines", "none", "--modes",
                 ",".join(MODES), "--no-audit", "--score-every", 5, "--window-step", 4, "--slack", kappa,
                 "--slack-unit", "spread", "--threads", args.threads, "--quiet", "--json", report])
        mean = next(r for r in json.loads(report.read_text())["tasks"] if r["task"] == "mean")
        log = (out / "loss.csv").read_text().splitlines()[1:]
        last = [float(line.split(",")[1]) for line in log[-50:]]
        rows.append((name, sources, kappa, sum(last) / len(last), float(log[-1].split(",")[-1]) / 60, mean))
        commit = out / "commit.txt"
        commits.add(commit.read_text() if commit.exists() else "unknown")

    commits = ", ".join(sorted(commits))
    lines = ["<!-- Generated by tools/data_contribution.py; do not edit by hand. -->",
             "# What each training source contributes", "",
             f"Produced by `/usr/bin/python3 tools/data_contribution.py --steps {args.steps}`: rarm-tiny trained from "
             f"seed 0 for {args.steps} steps (batches of 8 videos) on each source mix, its gate slack chosen by "
             "`rarm choose-slack` on the 40 held-out play clips, then scored on the Meta-World benchmark set (4 "
             "tasks, 10 successes and 10 failures each; one scored step in 5, reference clips every 4 frames, no "
             f"probes), with the training code of commit {commits}. These runs are shorter than the shipped "
             "model's (models/README.md): compare the rows with each other, not with docs/reward-quality.md.", "",
             "| training data | slack κ | loss, last 50 steps | minutes | reward | " +
             " | ".join(h for _, h in METRICS) + " |",
             "|---|---|---|---|---|" + "---|" * len(METRICS)]
    for name, _, kappa, loss, minutes, mean in rows:
        for mode in MODES:
            m = mean["modes"][mode]["clean"]
            lines.append(f"| {name} | {kappa:g} | {loss:.2f} | {minutes:.0f} | {mode} | " +
                         " | ".join(fmt(m.get(k)) for k, _ in METRICS) + " |")
    def shown(source: str) -> str:  # relative to the repository, as the commands are run
        return source.replace(str(ROOT) + "/", "").replace(str(ROOT.parent) + "/", "../")
    lines += ["", "Sources (`train.train --data`): " +
              "; ".join(f"{name}: `{' '.join(shown(x) for x in s)}`" for name, s, *_ in rows) + "."]
    args.page.write_text("\n".join(lines) + "\n")
    print(f"wrote {args.page}", file=sys.stderr)


if __name__ == "__main__":
    main()
