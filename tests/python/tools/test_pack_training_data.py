# SPDX-License-Identifier: Apache-2.0
"""tools/pack_training_data.py: packed and unpacked video folders read back pixel for pixel, across parts that
arrive one at a time, and damaged or foreign parts are refused with the file named."""
import io
import json
import pathlib
import re
import tarfile

import cv2
import numpy as np
import pytest

from pack_training_data import pack, require_complete, unpack
from train.videos import load_videos


def make_sim_dataset(root: pathlib.Path, rng: np.random.Generator) -> None:
    """Rendered-looking PNG videos: a still background with a moving square; the first has a still twin whose
    pixels differ in a small patch."""
    entries = []
    for index in range(3):
        background = rng.integers(0, 256, (24, 32, 3), dtype=np.uint8)
        frames = []
        for t in range(10):
            frame = background.copy()
            frame[4:10, 2 + 2 * t:8 + 2 * t] = rng.integers(0, 256, 3, dtype=np.uint8)
            frames.append(frame)
        entry = {"id": f"play/{index:05d}", "frames": len(frames)}
        write_frames(root / entry["id"], frames, ".png")
        if index == 0:
            twin = [f.copy() for f in frames]
            for f in twin:
                f[18:22, 20:26] = 7
            entry["twin"] = "twin/00000"
            entry["object_offset"] = [0.0] * len(frames)
            write_frames(root / entry["twin"], twin, ".png")
        entries.append(entry)
    (root / "manifest.json").write_text(json.dumps(entries))


def write_frames(folder: pathlib.Path, frames, suffix: str) -> None:
    folder.mkdir(parents=True)
    for t, frame in enumerate(frames):
        assert cv2.imwrite(str(folder / f"{t:06d}{suffix}"), frame)


def make_real_dataset(root: pathlib.Path, rng: np.random.Generator) -> None:
    frames = [rng.integers(0, 256, (16, 20, 3), dtype=np.uint8) for _ in range(4)]
    write_frames(root / "natural/clip", frames, ".jpg")
    (root / "manifest.json").write_text(json.dumps([{"id": "natural/clip"}]))


@pytest.fixture()
def datasets(tmp_path):
    rng = np.random.default_rng(3)
    sim, real = tmp_path / "src/sim", tmp_path / "src/real"
    make_sim_dataset(sim, rng)
    make_real_dataset(real, rng)
    return sim, real


def test_unpacked_parts_read_back_as_the_originals(datasets, tmp_path):
    sim, real = datasets
    # Parts of 24 KiB hold one or two videos, so a twin and its video must travel together.
    parts = pack([sim, real], tmp_path / "pack", part_bytes=24 * 1024, jobs=1)
    assert len(parts) >= 3
    assert all(part.stat().st_size <= 24 * 1024 for part in parts)
    out = tmp_path / "unpacked"
    with pytest.raises(ValueError, match="no part of a training pack was unpacked"):
        require_complete(out)
    for index, part in enumerate(parts):  # one call per part
        missing = unpack([part], out, jobs=2)
        assert missing == list(range(index + 1, len(parts)))
        if missing:
            with pytest.raises(ValueError, match=re.escape(f"parts {missing} of the training pack were not")):
                require_complete(out)
    require_complete(out)
    for original in (sim, real):
        copy = out / original.name
        assert (copy / "manifest.json").read_bytes() == (original / "manifest.json").read_bytes()
        expected, actual = load_videos(original, 1), load_videos(copy, 1)
        assert [v["id"] for v in actual] == [v["id"] for v in expected]
        for a, b in zip(actual, expected):
            np.testing.assert_array_equal(a["frames"], b["frames"])
            assert ("twin" in a) == ("twin" in b)
            if "twin" in b:
                np.testing.assert_array_equal(a["twin"], b["twin"])
    # JPEGs travel as files: not decoded and encoded again.
    for jpg in (real / "natural/clip").iterdir():
        assert (out / "real/natural/clip" / jpg.name).read_bytes() == jpg.read_bytes()


def test_the_twin_costs_little_next_to_its_video(datasets, tmp_path):
    sim, _ = datasets
    [part] = pack([sim], tmp_path / "pack", part_bytes=2 ** 20, jobs=1)
    with tarfile.open(part) as tar:
        sizes = {m.name: m.size for m in tar.getmembers()}
    assert sizes["sim/twin/00000/frames.xz"] < sizes["sim/play/00000/frames.xz"] / 2


def test_parts_of_another_pack_and_foreign_tars_are_refused(datasets, tmp_path):
    sim, real = datasets
    first = pack([sim], tmp_path / "a", part_bytes=2 ** 20, jobs=1)
    second = pack([real], tmp_path / "b", part_bytes=2 ** 20, jobs=1)
    out = tmp_path / "unpacked"
    assert unpack(first, out) == []
    with pytest.raises(ValueError, match=f"{second[0]}: from another pack"):
        unpack(second, out)
    foreign = tmp_path / "foreign.tar"
    with tarfile.open(foreign, "w") as tar:
        info = tarfile.TarInfo("x.txt")
        tar.addfile(info, io.BytesIO(b""))
    with pytest.raises(ValueError, match=f"{foreign}: not a part"):
        unpack([foreign], tmp_path / "other")


def rewritten_part(part: pathlib.Path, copy: pathlib.Path, name: str, change) -> pathlib.Path:
    """A copy of a part with member `name`'s bytes replaced by change(bytes)."""
    with tarfile.open(part) as src, tarfile.open(copy, "w") as dst:
        for member in src.getmembers():
            data = src.extractfile(member).read()
            if member.name == name:
                data = change(data)
                member.size = len(data)
            dst.addfile(member, io.BytesIO(data))
    return copy


def test_a_frame_name_that_leaves_its_folder_is_refused(datasets, tmp_path):
    sim, _ = datasets
    [part] = pack([sim], tmp_path / "pack", part_bytes=2 ** 20, jobs=1)

    def escape(data):
        header = json.loads(data)
        header["names"][0] = "../../escaped.png"
        return json.dumps(header).encode()

    bad = rewritten_part(part, tmp_path / "bad.tar", "sim/play/00001/frames.json", escape)
    with pytest.raises(ValueError, match="outside its folder"):
        unpack([bad], tmp_path / "unpacked")
    assert not list(tmp_path.rglob("escaped.png"))


def test_damaged_frames_are_named(datasets, tmp_path):
    sim, _ = datasets
    [part] = pack([sim], tmp_path / "pack", part_bytes=2 ** 20, jobs=1)
    cut = rewritten_part(part, tmp_path / "cut.tar", "sim/play/00001/frames.xz", lambda data: data[:len(data) // 2])
    with pytest.raises(ValueError, match="sim/play/00001: "):
        unpack([cut], tmp_path / "unpacked")


def test_a_video_larger_than_a_part_is_named(datasets, tmp_path):
    sim, _ = datasets
    with pytest.raises(ValueError, match="sim/play/00000/frames.json: .* bytes, more than a part of 16384 may hold"):
        pack([sim], tmp_path / "pack", part_bytes=16 * 1024, jobs=1)
