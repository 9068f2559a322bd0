#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Writes tests/data/malformed/: one tiny safetensors file per loader rule it breaks, a few valid files, and a
README.md listing them. The rules are those of docs/checkpoint-format.md, "File rules the loader enforces";
tests/loader/test_safetensors.cpp checks the loader rejects each file with a message naming the rule.

Usage: /usr/bin/python3 tools/make_malformed.py   (stdlib only; rewrites the whole directory's .safetensors)
"""

import json
import pathlib
import struct

OUT_DIR = pathlib.Path(__file__).resolve().parent.parent / "tests" / "data" / "malformed"


def pad(header: bytes) -> bytes:
    """Pads a header with spaces to a multiple of 8 bytes, as safetensors writers do."""
    return header + b" " * (-len(header) % 8)


def file_bytes(header, data: bytes = b"", padded: bool = True) -> bytes:
    """u64 little-endian header length + header + data. `header` is a dict (dumped as JSON) or raw bytes."""
    if isinstance(header, dict):
        header = json.dumps(header, separators=(",", ":"), ensure_ascii=False).encode("utf-8")
    if padded:
        header = pad(header)
    return struct.pack("<Q", len(header)) + header + data


def f32(*values: float) -> bytes:
    return struct.pack(f"<{len(values)}f", *values)


def u16(*bits: int) -> bytes:
    return struct.pack(f"<{len(bits)}H", *bits)


def tensor(dtype, shape, begin, end) -> dict:
    return {"dtype": dtype, "shape": shape, "data_offsets": [begin, end]}


# Four f32 values, used as the data section of most single-tensor files.
FOUR = f32(1.0, 2.0, 3.0, 4.0)
GOOD = tensor("F32", [4], 0, 16)


def valid_mixed() -> bytes:
    """F32/F16/BF16/U8 tensors, a rank-0 and two zero-size tensors, and metadata. The header lists the names
    in an order different from the data order, so readers must sort by offset. tests/loader/test_safetensors.cpp
    checks these exact values."""
    f32_data = f32(1.0, -2.5, 0.15625, 65504.0)
    # 1, -2, smallest subnormal 2^-24, largest subnormal 1023*2^-24, +inf, -inf, quiet nan, -0, 65504.
    f16_data = u16(0x3C00, 0xC000, 0x0001, 0x03FF, 0x7C00, 0xFC00, 0x7E00, 0x8000, 0x7BFF)
    # 1, -5, +inf, smallest subnormal 2^-133.
    bf16_data = u16(0x3F80, 0xC0A0, 0x7F80, 0x0001)
    u8_data = bytes([1, 2, 255])
    scalar_data = f32(42.0)
    # Data order: u8 (3 bytes, so everything after it is unaligned), f16, empty ones, f32, bf16, scalar.
    layout = [("u8", "U8", [3], u8_data), ("f16", "F16", [9], f16_data), ("empty_a", "F32", [0, 3], b""),
              ("empty_b", "U8", [5, 0], b""), ("f32", "F32", [2, 2], f32_data), ("bf16", "BF16", [2, 2], bf16_data),
              ("scalar", "F32", [], scalar_data)]
    header = {}
    data = b""
    for name, dtype, shape, payload in layout:
        header[name] = tensor(dtype, shape, len(data), len(data) + len(payload))
        data += payload
    header = dict(sorted(header.items(), reverse=True))
    header["__metadata__"] = {"rarm.test": "valid_mixed", "note": "ünïcödé"}
    return file_bytes(header, data)


def rank(n: int) -> list:
    return [1] * n


# (file name, rule it breaks, bytes). Valid files say "valid" as their rule.
CASES = [
    ("valid_mixed.safetensors", "valid: F32/F16/BF16/U8, rank 0, two zero-size tensors, metadata",
     valid_mixed()),
    ("valid_empty.safetensors", "valid: no tensors, header `{}` padded with spaces", file_bytes(b"{}")),

    ("empty_file.safetensors", "file shorter than the 8-byte header length (0 bytes)", b""),
    ("file_too_short.safetensors", "file shorter than the 8-byte header length (5 bytes)", b"\x02\x00\x00\x00\x00"),
    ("header_too_small.safetensors", "header length N < 2", struct.pack("<Q", 1) + b"{"),
    ("header_too_large.safetensors", "header length N > 100 000 000",
     struct.pack("<Q", 100_000_001) + b"{}"),
    ("header_past_eof.safetensors", "8 + N > file size", struct.pack("<Q", 64) + b"{}      "),
    ("not_utf8.safetensors", "header is not valid UTF-8 (a 0xff byte in a metadata string)",
     file_bytes(b'{"__metadata__":{"k":"\xff"}}')),
    ("invalid_json.safetensors", "header is not valid JSON", file_bytes(b'{"a":}')),
    ("header_not_object.safetensors", "header is JSON but not an object (an array)", file_bytes(b"[]")),
    ("bad_first_byte_space.safetensors", "first byte of the header is not `{` (a leading space)",
     file_bytes(b" {}")),
    ("trailing_garbage_in_header.safetensors", "bytes other than spaces after the JSON object (`x`)",
     file_bytes(b"{} x")),
    ("trailing_newline_in_header.safetensors", "bytes other than spaces after the JSON object (a newline)",
     file_bytes(b"{}\n")),
    ("duplicate_name.safetensors", "duplicate tensor name `a`",
     file_bytes(b'{"a":' + json.dumps(GOOD).encode() + b',"a":' + json.dumps(GOOD).encode() + b"}", FOUR)),
    ("duplicate_key_in_entry.safetensors", "duplicate key `dtype` in the entry of tensor `a`",
     file_bytes(b'{"a":{"dtype":"F32","dtype":"F32","shape":[4],"data_offsets":[0,16]}}', FOUR)),
    ("entry_not_object.safetensors", "tensor entry `a` is not an object", file_bytes({"a": 5})),
    ("missing_key.safetensors", "tensor entry `a` lacks `data_offsets`",
     file_bytes({"a": {"dtype": "F32", "shape": [4]}}, FOUR)),
    ("extra_key.safetensors", "tensor entry `a` has a key besides dtype/shape/data_offsets (`offset`)",
     file_bytes({"a": dict(GOOD, offset=0)}, FOUR)),
    ("dtype_not_string.safetensors", "dtype of tensor `a` is a number", file_bytes({"a": dict(GOOD, dtype=4)}, FOUR)),
    ("unknown_dtype.safetensors", "unknown dtype `F128` of tensor `a`",
     file_bytes({"a": dict(GOOD, dtype="F128")}, FOUR)),
    ("shape_not_array.safetensors", "shape of tensor `a` is a string", file_bytes({"a": dict(GOOD, shape="4")}, FOUR)),
    ("negative_dim.safetensors", "shape of tensor `a` has a negative dimension",
     file_bytes({"a": dict(GOOD, shape=[-4])}, FOUR)),
    ("float_dim.safetensors", "shape of tensor `a` has a float dimension (`4.0`)",
     file_bytes(b'{"a":{"dtype":"F32","shape":[4.0],"data_offsets":[0,16]}}', FOUR)),
    ("string_dim.safetensors", "shape of tensor `a` has a string dimension",
     file_bytes({"a": dict(GOOD, shape=["4"])}, FOUR)),
    ("dim_too_large.safetensors", "a dimension of tensor `a` is 2^63, beyond int64",
     file_bytes({"a": tensor("F32", [2**63], 0, 16)}, FOUR)),
    ("rank_too_high.safetensors", "tensor `a` has rank 9 > 8", file_bytes({"a": tensor("F32", rank(9), 0, 4)}, f32(1))),
    ("shape_overflow.safetensors", "element count of tensor `a` (2^32 · 2^32) overflows u64",
     file_bytes({"a": tensor("F32", [2**32, 2**32], 0, 16)}, FOUR)),
    ("byte_size_overflow.safetensors", "byte size of tensor `a` (F64, 2^61 elements) overflows u64",
     file_bytes({"a": tensor("F64", [2**61], 0, 16)}, FOUR)),
    ("offsets_not_two.safetensors", "data_offsets of tensor `a` has 3 elements",
     file_bytes({"a": dict(GOOD, data_offsets=[0, 8, 16])}, FOUR)),
    ("offsets_negative.safetensors", "data_offsets of tensor `a` has a negative begin",
     file_bytes({"a": tensor("F32", [4], -16, 0)}, FOUR)),
    ("offsets_reversed.safetensors", "data_offsets of tensor `a` has begin > end",
     file_bytes({"a": tensor("F32", [4], 16, 0)}, FOUR)),
    ("size_mismatch.safetensors", "data_offsets of tensor `a` span 12 bytes, F32 [2, 2] needs 16",
     file_bytes({"a": tensor("F32", [2, 2], 0, 12)}, FOUR[:12])),
    ("offsets_hole.safetensors", "bytes [4, 8) between tensors `a` and `b` belong to no tensor",
     file_bytes({"a": tensor("F32", [1], 0, 4), "b": tensor("F32", [1], 8, 12)}, FOUR[:12])),
    ("offsets_not_from_zero.safetensors", "the first tensor `a` starts at 4: bytes [0, 4) belong to no tensor",
     file_bytes({"a": tensor("F32", [1], 4, 8)}, FOUR[:8])),
    ("offsets_overlap.safetensors", "tensor `b` [4, 12] overlaps tensor `a` [0, 8]",
     file_bytes({"a": tensor("F32", [2], 0, 8), "b": tensor("F32", [2], 4, 12)}, FOUR[:12])),
    ("offsets_empty_inside.safetensors", "zero-size tensor `b` at offset 4, inside tensor `a` [0, 8]",
     file_bytes({"a": tensor("F32", [2], 0, 8), "b": tensor("F32", [0], 4, 4)}, FOUR[:8])),
    ("data_short.safetensors", "data section has 8 bytes but tensor `a` needs 16",
     file_bytes({"a": GOOD}, FOUR[:8])),
    ("data_trailing.safetensors", "data section has 8 bytes but tensors cover 4",
     file_bytes({"a": tensor("F32", [1], 0, 4)}, FOUR[:8])),
    ("metadata_not_object.safetensors", "`__metadata__` is an array", file_bytes({"__metadata__": ["x"]})),
    ("metadata_not_string.safetensors", "`__metadata__` value of `k` is a number",
     file_bytes({"__metadata__": {"k": 1}})),
]


def main() -> None:
    OUT_DIR.mkdir(parents=True, exist_ok=True)
    for stale in OUT_DIR.glob("*.safetensors"):
        stale.unlink()
    lines = ["# Malformed (and a few valid) safetensors files", "",
             "Written by `tools/make_malformed.py` (do not edit by hand); `tests/loader/test_safetensors.cpp` checks that",
             "the loader rejects each malformed file with a message naming the file and the rule.", "",
             "| file | rule it breaks |", "|---|---|"]
    for name, rule, content in CASES:
        (OUT_DIR / name).write_bytes(content)
        lines.append(f"| `{name}` | {rule} |")
    (OUT_DIR / "README.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {len(CASES)} files to {OUT_DIR}")


if __name__ == "__main__":
    main()
