# SPDX-License-Identifier: Apache-2.0
"""The latency peers of bench/peers run end to end on the tiny test model and report what README.md promises.

Each peer runs once with --runs 1 --refs 4 (the baselines at their full input size, RoboCLIP on a 16-frame
clip). The ONNX Runtime test needs `npm ci --ignore-scripts --prefix bench/peers`; the baseline tests need
torchvision (python3-torchvision) and use scipy (python3-scipy) when it is installed.
"""
import json
import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
PEERS = ROOT / "bench" / "peers"
MODEL = ROOT / "tests" / "data" / "tiny_model.safetensors"
sys.path.insert(0, str(PEERS))
import peer_common  # noqa: E402

# bf16 keeps 8 significant bits, ~0.4 % per rounding; the tiny model's scores are ~0.1-0.3 in size.
BF16_TOLERANCE = 0.02
# The tiny model's ORT check tolerance (onnx_export.py: 1e-4 relative, scores below 1).
ORT_TOLERANCE = 1e-4


def run_peer(command, json_path):
    # Timing peers run without the OpenBLAS overrides of this environment, as the benchmark runs them.
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")}
    result = subprocess.run(command, capture_output=True, text=True, env=env, timeout=120)
    assert result.returncode == 0, result.stderr
    report = json.loads(json_path.read_text())
    assert result.stdout.count("\n") == 1 and result.stdout.startswith(f"{report['runtime']} (")  # one summary line
    return report


def check_report(report, runtime, step_keys):
    assert set(peer_common.REPORT_KEYS) <= set(report)
    assert report["runtime"] == runtime
    assert report["threads"] == 1 and report["runs"] == 1
    assert report["encoder_ms"] > 0
    assert list(report["step_ms"]) == step_keys and all(v > 0 for v in report["step_ms"].values())
    assert report["peak_rss_mb"] > 10
    assert report["version"] and report["notes"]


def python_peer(script, *args, json_path):
    return run_peer([sys.executable, str(PEERS / script), "--threads", "1", "--runs", "1", "--json",
                     str(json_path), *args], json_path)


def test_torch_peer_fp32_and_bf16(tmp_path):
    fp32 = python_peer("torch_peer.py", "--model", str(MODEL), "--refs", "4", json_path=tmp_path / "fp32.json")
    check_report(fp32, "pytorch-fp32", ["4"])
    assert fp32["refs"] == [4] and fp32["encoder_batch8_ms_per_frame"] > 0
    assert fp32["model"] == str(MODEL) and "max_abs_diff_vs_fp32" not in fp32

    bf16 = python_peer("torch_peer.py", "--model", str(MODEL), "--refs", "4", "--dtype", "bf16",
                       json_path=tmp_path / "bf16.json")
    check_report(bf16, "pytorch-bf16", ["4"])
    assert 0 < bf16["max_abs_diff_vs_fp32"] <= BF16_TOLERANCE


def test_onnx_export_and_ort_peer(tmp_path):
    if shutil.which("node") is None:
        pytest.skip("node is not installed")
    if not (PEERS / "node_modules" / "onnxruntime-node").is_dir():
        pytest.skip("bench/peers/node_modules is missing: run `npm ci --ignore-scripts --prefix bench/peers`")
    onnx_dir = tmp_path / "onnx"
    subprocess.run([sys.executable, str(PEERS / "onnx_export.py"), "--model", str(MODEL), "--out", str(onnx_dir)],
                   check=True, capture_output=True, timeout=120)
    meta = json.loads((onnx_dir / "meta.json").read_text())
    assert meta["step"]["inputs"]["ref_keys"][0] == "refs" and meta["encoder"]["inputs"]["pixels"][0] == "batch"

    # --refs 4 differs from the traced (2) and the checked (5) reference counts: the refs axis is dynamic.
    report = run_peer(["node", str(PEERS / "ort_peer.js"), "--dir", str(onnx_dir), "--threads", "1", "--runs", "1",
                       "--refs", "4", "--json", str(tmp_path / "ort.json")], tmp_path / "ort.json")
    check_report(report, "onnxruntime", ["4"])
    assert report["version"] == "1.20.1" and report["refs"] == [4]
    assert report["max_abs_diff_vs_fp32"] <= ORT_TOLERANCE


@pytest.mark.parametrize("baseline, args, step_keys", [
    ("vip", [], ["-"]),
    ("temporalot", ["--refs", "4"], ["4"]),
    ("roboclip", ["--clip-frames", "16"], ["-"]),
])
def test_baseline_peer(tmp_path, baseline, args, step_keys):
    pytest.importorskip("torchvision")
    report = python_peer("baseline_peers.py", "--baseline", baseline, *args, json_path=tmp_path / "out.json")
    check_report(report, baseline, step_keys)
    assert report["model"] == baseline
    assert report["refs"] == ([4] if baseline == "temporalot" else None)
    assert (report["encoder_batch8_ms_per_frame"] is None) == (baseline == "roboclip")


def test_banded_sinkhorn():
    pytest.importorskip("torchvision")
    import baseline_peers

    rng = np.random.default_rng(0)
    for rollout, refs in ((12, 12), (12, 30), (12, 4)):
        band = baseline_peers.Band.diagonal(rollout, refs, 2)
        # every row and column keeps entries, or the uniform marginals could not be met
        assert set(band.rows) == set(range(rollout)) and set(band.cols) == set(range(refs))
        cost = baseline_peers.context_cost(band, rng.uniform(-1, 1, (rollout, refs)))
        plan = baseline_peers.banded_sinkhorn_plan(band, cost, "torch")
        # the last Sinkhorn update scales the columns, so they sum exactly to 1/M
        np.testing.assert_allclose(np.bincount(band.cols, plan, refs), 1.0 / refs, rtol=1e-9)
        if baseline_peers.sparse_backend("auto") == "scipy":
            np.testing.assert_allclose(baseline_peers.banded_sinkhorn_plan(band, cost, "scipy"), plan,
                                       rtol=1e-9, atol=1e-15)
    square = baseline_peers.Band.diagonal(6, 6, 2)
    assert np.all(np.abs(square.rows - square.cols) <= 2) and len(square.rows) == 6 * 5 - 6
