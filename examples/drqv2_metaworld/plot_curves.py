#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Learning curves of drqv2-metaworld runs: evaluation success rate against env steps, mean and spread over
seeds, one panel per task and one line per reward; and a markdown table of the final success rates.

    /usr/bin/python3 examples/drqv2_metaworld/plot_curves.py runs --out examples/drqv2_metaworld/results

Reads RUNS/<task>/<reward>/<seed>/eval.csv (unfinished runs count up to where they are, and the table says
how far each got). traces_<task>.png shows, for each reward, the last traced training episode of its first seed
(traces.csv): the cumulative training reward, scaled to its own maximum, beside the oracle's progress, which
is where a reward that pays without progress (or misses progress) shows."""
import argparse
import csv
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

REWARD_ORDER = ["rarm", "rarm-delta", "rarm-ungated", "rarm-similarity", "pixels", "temporalot", "sparse", "oracle",
                "shaped"]


def read_eval(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    steps = np.array([int(r["env_steps"]) for r in rows])
    success = np.array([float(r["success_rate"]) for r in rows])
    progress = np.array([float(r["mean_final_progress"]) for r in rows])
    return steps, success, progress


def collect(runs_dir):
    """{task: {reward: {seed: (steps, success, progress, finished)}}}"""
    found = {}
    for task in sorted(os.listdir(runs_dir)):
        task_dir = os.path.join(runs_dir, task)
        if not os.path.isdir(task_dir):
            continue
        for reward in sorted(os.listdir(task_dir)):
            if not os.path.isdir(os.path.join(task_dir, reward)):
                continue
            for seed in sorted(os.listdir(os.path.join(task_dir, reward))):
                run = os.path.join(task_dir, reward, seed)
                path = os.path.join(run, "eval.csv")
                if not os.path.isfile(path):
                    continue
                steps, success, progress = read_eval(path)
                if len(steps) == 0:
                    continue
                finished = os.path.isfile(os.path.join(run, "summary.json"))
                found.setdefault(task, {}).setdefault(reward, {})[seed] = (steps, success, progress, finished)
    return found


def ordered(rewards):
    return sorted(rewards, key=lambda r: (REWARD_ORDER.index(r) if r in REWARD_ORDER else 99, r))


def on_common_steps(seeds):
    """The seeds' curves on the evaluation steps all of them reached."""
    length = min(len(s[0]) for s in seeds.values())
    steps = next(iter(seeds.values()))[0][:length]
    return steps, np.stack([s[1][:length] for s in seeds.values()]), np.stack([s[2][:length] for s in seeds.values()])


def plot(found, out_dir, metric):
    tasks = sorted(found)
    fig, axes = plt.subplots(1, len(tasks), figsize=(5.2 * len(tasks), 3.8), squeeze=False)
    for ax, task in zip(axes[0], tasks):
        for reward in ordered(found[task]):
            steps, success, progress = on_common_steps(found[task][reward])
            values = success if metric == "success" else progress
            mean = values.mean(axis=0)
            seeds = values.shape[0]
            line, = ax.plot(steps, mean, label=f"{reward} ({seeds} seed{'s' if seeds > 1 else ''}, "
                                                 f"last {mean[-1]:.2f})")
            if values.shape[0] > 1:
                ax.fill_between(steps, values.min(axis=0), values.max(axis=0), color=line.get_color(), alpha=0.15)
        ax.set_title(task)
        ax.set_xlabel("env steps")
        ax.set_ylabel("eval success rate" if metric == "success" else "eval final progress (oracle)")
        ax.set_ylim(-0.03, 1.03)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    fig.suptitle("DrQ-v2 (state) on Meta-World: mean over seeds, band = min..max")
    fig.tight_layout()
    path = os.path.join(out_dir, f"curves_{metric}.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def table(found):
    lines = ["| task | reward | seeds | env steps (min over seeds) | final eval success, mean (per seed) | "
             "final progress, mean | best eval success, mean |",
             "|---|---|---|---|---|---|---|"]
    for task in sorted(found):
        for reward in ordered(found[task]):
            seeds = found[task][reward]
            reached = min(int(s[0][-1]) for s in seeds.values())
            finals = [s[1][-1] for s in seeds.values()]
            progress = [s[2][-1] for s in seeds.values()]
            best = [s[1].max() for s in seeds.values()]
            unfinished = sum(1 for s in seeds.values() if not s[3])
            note = f" ({unfinished} unfinished)" if unfinished else ""
            per_seed = ", ".join(f"{v:.1f}" for v in finals)
            lines.append(f"| {task} | {reward} | {len(seeds)}{note} | {reached} | {np.mean(finals):.2f} ({per_seed}) | "
                         f"{np.mean(progress):.2f} | {np.mean(best):.2f} |")
    return "\n".join(lines) + "\n"


def read_traces(path):
    """{episode: (steps, rewards, progress, success)}"""
    episodes = {}
    with open(path) as f:
        for r in csv.DictReader(f):
            e = episodes.setdefault(int(r["episode"]), ([], [], [], []))
            e[0].append(int(r["step"]))
            e[1].append(float(r["reward"]))
            e[2].append(float(r["progress"]))
            e[3].append(int(r["success"]))
    return episodes


def plot_traces(runs_dir, found, out_dir):
    paths = []
    for task in sorted(found):
        traced = {r: read_traces(os.path.join(runs_dir, task, r, sorted(found[task][r])[0], "traces.csv"))
                  for r in ordered(found[task])
                  if os.path.isfile(os.path.join(runs_dir, task, r, sorted(found[task][r])[0], "traces.csv"))}
        rewards = [r for r in traced if traced[r]]
        if not rewards:
            continue
        columns = min(3, len(rewards))
        rows = (len(rewards) + columns - 1) // columns
        fig, axes = plt.subplots(rows, columns, figsize=(3.6 * columns, 2.9 * rows), squeeze=False, sharey=True)
        for ax in axes.flat[len(rewards):]:
            ax.set_visible(False)
        for ax, reward in zip(axes.flat, rewards):
            episodes = traced[reward]
            episode = max(episodes)
            steps, values, progress, success = (np.array(v) for v in episodes[episode])
            cumulative = np.cumsum(values)
            scale = np.abs(cumulative).max() or 1.0
            ax.plot(steps, progress, color="black", label="oracle progress")
            ax.plot(steps, cumulative / scale, color="tab:blue", label="cumulative reward / max |.|")
            ax.set_title(f"{reward}, episode {episode}: return {cumulative[-1]:.3g}" +
                         (" (solved)" if success.any() else ""), fontsize=9)
            ax.set_xlabel("agent step")
            ax.grid(alpha=0.3)
        axes[0][0].legend(fontsize=7, loc="lower left")
        fig.suptitle(f"{task}: a late training episode of seed {sorted(found[task][rewards[0]])[0]} per reward",
                     fontsize=10)
        fig.tight_layout()
        path = os.path.join(out_dir, f"traces_{task}.png")
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths


PROGRESS_LINE = re.compile(r"env steps (\d+)/\d+ .*\| ([\d.]+) agent steps/s \| ms/step sim ([\d.]+) render ([\d.]+) "
                           r"reward ([\d.]+) act ([\d.]+) update ([\d.]+)")


def throughput(runs_dir, found):
    """Medians over a run's progress lines after its seed frames (updates running), then over its seeds."""
    lines = ["| task | reward | agent steps/s | ms per agent step: sim | render | reward | act | update |",
             "|---|---|---|---|---|---|---|---|"]
    for task in sorted(found):
        for reward in ordered(found[task]):
            per_seed = []
            for seed in found[task][reward]:
                log = os.path.join(runs_dir, task, reward, seed, "run.log")
                if not os.path.isfile(log):
                    continue
                with open(log) as f:
                    rows = [[float(v) for v in m.groups()] for m in map(PROGRESS_LINE.search, f) if m]
                rows = [r[1:] for r in rows if r[0] > 4000 and r[6] > 0]
                if rows:
                    per_seed.append(np.median(np.array(rows), axis=0))
            if per_seed:
                m = np.median(np.array(per_seed), axis=0)
                lines.append(f"| {task} | {reward} | {m[0]:.0f} | " + " | ".join(f"{v:.2f}" for v in m[1:]) + " |")
    return "\n".join(lines) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", help="the runs folder (RUNS/<task>/<reward>/<seed>/eval.csv)")
    parser.add_argument("--out", default=".", help="where curves_*.png and final_success.md go")
    args = parser.parse_args()
    found = collect(args.runs)
    if not found:
        sys.exit(f"no eval.csv under {args.runs}")
    os.makedirs(args.out, exist_ok=True)
    for metric in ("success", "progress"):
        print(plot(found, args.out, metric))
    for path in plot_traces(args.runs, found, args.out):
        print(path)
    path = os.path.join(args.out, "final_success.md")
    with open(path, "w") as f:
        f.write(table(found))
    print(path)
    path = os.path.join(args.out, "throughput.md")
    with open(path, "w") as f:
        f.write(throughput(args.runs, found))
    print(path)


if __name__ == "__main__":
    main()
