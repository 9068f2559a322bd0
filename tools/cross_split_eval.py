#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Scores one benchmark split's rollouts against another split's references.

  /usr/bin/python3 tools/cross_split_eval.py --references runs/benchmark-validation/manifest.json \\
      --rollouts runs/benchmark/manifest.json [--model models/rarm-tiny.safetensors] [--build build] [--out DIR]

A split's numbers depend on its reference and on its rollouts together. Pairing each task's reference from
one split with the rollouts of the other tells the two apart. Writes DIR/manifest.json (each task's
reference from --references, its successes and failures from --rollouts, absolute paths) and runs
`rarm eval` on it with the settings of docs/reward-quality.md; the tables go to DIR/eval.md and DIR/eval.json.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
from reward_quality import with_absolute_paths  # noqa: E402


def swap_references(references: pathlib.Path, rollouts: pathlib.Path, out: pathlib.Path) -> pathlib.Path:
    """A manifest with each task's reference from `references` and every other episode from `rollouts`."""
    reference_data, rollout_data = json.loads(references.read_text()), json.loads(rollouts.read_text())
    chosen = {e["task"]: e for e in reference_data["episodes"] if e["role"] == "reference"}
    tasks = {e["task"] for e in rollout_data["episodes"]}
    if tasks != set(chosen):
        raise SystemExit(f"{references} has references for {sorted(chosen)}, {rollouts} has tasks {sorted(tasks)}")

    episodes = []
    for task in dict.fromkeys(e["task"] for e in rollout_data["episodes"]):
        episodes.append(with_absolute_paths(references, chosen[task]))
        episodes += [with_absolute_paths(rollouts, e) for e in rollout_data["episodes"]
                     if e["task"] == task and e["role"] != "reference"]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"generator": "tools/cross_split_eval.py", "references": str(references),
                               "rollouts": str(rollouts), "episodes": episodes}, indent=1))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--references", type=pathlib.Path, required=True, help="manifest whose references are used")
    parser.add_argument("--rollouts", type=pathlib.Path, required=True, help="manifest whose rollouts are scored")
    parser.add_argument("--model", type=pathlib.Path, default=ROOT / "models/rarm-tiny.safetensors")
    parser.add_argument("--build", type=pathlib.Path, default=ROOT / "build")
    parser.add_argument("--out", type=pathlib.Path, default=ROOT / "runs/cross-split")
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    manifest = swap_references(args.references.resolve(), args.rollouts.resolve(), args.out / "manifest.json")
    subprocess.run([str(args.build / "cli/rarm"), "eval", "--benchmark", str(manifest), "--model", str(args.model),
                    "--baselines", "none", "--modes", "binary,ungated", "--no-audit", "--score-every", "5",
                    "--window-step", "4", "--threads", str(args.threads), "--quiet",
                    "--out", str(args.out / "eval.md"), "--json", str(args.out / "eval.json")], check=True)


if __name__ == "__main__":
    main()
