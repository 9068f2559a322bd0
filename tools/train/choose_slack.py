#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Chooses a checkpoint's default gate slack with `rarm choose-slack` and writes it into the checkpoint's
config (in units of the reference's score spread).

  /usr/bin/python3 -m train.choose_slack --model M.safetensors --data ../runs/play-heldout \
      [--rarm ../build/cli/rarm] [--write]

The rule (eval/slack_choice.h) lives in the C++ tool so that the model and the pixel baseline of
`rarm eval` get their slacks from one implementation, on held-out training-domain clips only (never
benchmark rollouts): each clip is a reference; the gate should accept a cropped, colour-changed copy of it
at the right moment and reject the clip played backwards and another clip.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import subprocess
import sys
import tempfile

TOOLS = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(TOOLS))
from rarm_ref import checkpoint, safetensors_io  # noqa: E402

DEFAULT_RARM = TOOLS.parent / "build" / "cli" / "rarm"


def write_slack(path: pathlib.Path, kappa: float) -> None:
    tensors, metadata = safetensors_io.read(path)
    config = json.loads(metadata[checkpoint.CONFIG_KEY])
    config["gate_slack"], config["gate_slack_unit"] = float(kappa), "spread"
    metadata[checkpoint.CONFIG_KEY] = json.dumps(config)
    safetensors_io.write(path, tensors, metadata)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=pathlib.Path, required=True)
    parser.add_argument("--data", type=pathlib.Path, required=True,
                        help="held-out clips (manifest.json + frame folders), e.g. rarm-sim play with seeds "
                             "outside the training set")
    parser.add_argument("--rarm", type=pathlib.Path, default=DEFAULT_RARM, help="the built rarm tool")
    parser.add_argument("--tolerance", type=int, default=2, help="clips a correct match may be off by")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--write", action="store_true", help="store the chosen κ in --model's config")
    args = parser.parse_args()
    if not args.rarm.exists():
        raise SystemExit(f"{args.rarm}: no rarm tool there (build the project or pass --rarm)")
    with tempfile.TemporaryDirectory() as work:
        report = pathlib.Path(work) / "slack.json"
        result = subprocess.run([str(args.rarm), "choose-slack", "--model", str(args.model), "--data", str(args.data),
                                 "--tolerance", str(args.tolerance), "--threads", str(args.threads), "--quiet",
                                 "--json", str(report)], capture_output=True, text=True)
        sys.stdout.write(result.stdout)
        if result.returncode != 0:
            raise SystemExit(result.stderr.strip() or f"rarm choose-slack failed ({result.returncode})")
        kappa = json.loads(report.read_text())["chosen_slack"]
    if args.write:
        write_slack(args.model, kappa)
        print(f"wrote gate_slack {kappa} (spread) into {args.model}")


if __name__ == "__main__":
    main()
