#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Converts DINOv3 ViT backbone weights into a rarm checkpoint (docs/checkpoint-format.md).

  /usr/bin/python3 tools/convert_dinov3.py --dinov3 dinov3_vits16_pretrain_lvd1689m-08c60483.pth \\
      --head-from trained_rarm.safetensors --out rarm_vits16.safetensors
  /usr/bin/python3 tools/convert_dinov3.py --dinov3 model.safetensors --seed 0 --out rarm_init.safetensors

--dinov3 is recognised by its content, whatever its extension:
  - the official .pth state dict (cls_token, storage_tokens, blocks.N.attn.qkv.*, rope_embed.periods, ...),
    mapped to the Hugging Face names as transformers' converter does (shared/design/dinov3.md §3.3): qkv split
    into q/k/v, the bias multiplied by bias_mask (the key bias must come out zero: rarm has none), mask_token
    reshaped to [1, 1, D]; the stored RoPE periods must be the bf16-rounded ones of the release or the fp32
    formula, which sets encoder_rope_bf16_periods;
  - a Hugging Face DINOv3 safetensors file (embeddings.*, layer.N.*, norm.*, optionally under "encoder.").
    It stores no periods; the config keeps the bf16-rounded ones, as the official model the weights come from.
The encoder shape is read from the tensors, except the head count, which no file stores (--heads; DINOv3
uses 64-wide heads).

The clip encoder and comparator ("head") come from one of:
  --head-from CKPT  a trained rarm checkpoint: its temporal.* and comparator.* tensors and their config
                    fields are copied unchanged; its encoder_dim must match the backbone's;
  --seed N          a fresh initialisation by the reference model (RarmModel under torch.manual_seed(N)).
                    Such a head is a starting point for training: its rewards are meaningless.
"""
import argparse
import dataclasses
import pathlib
import re
import sys

import numpy as np
import torch

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from rarm_ref import checkpoint, safetensors_io  # noqa: E402
from rarm_ref.config import IMAGENET_MEAN, IMAGENET_STD, ModelConfig  # noqa: E402
from rarm_ref.model import RarmModel, encoder_rope_periods  # noqa: E402
from rarm_ref.tensor_table import tensor_table  # noqa: E402

HEAD_PREFIXES = ("temporal.", "comparator.")
# The config fields of the head, with the defaults of a fresh one; --head-from takes them from its checkpoint.
HEAD_DEFAULTS = {"pool_grid": 4, "clip_length": 5, "frame_stride": 1, "temporal_dim": 256, "temporal_heads": 4,
                 "temporal_mlp_dim": 1024, "temporal_rope_base": 10000.0, "comparator_heads": 4,
                 "comparator_proj_dim": 64, "gate_slack": 0.5, "gate_slack_unit": "score"}
DINOV3_HEAD_DIM = 64
DEFAULT_IMAGE_SIZE = 224

# Tensors that locate the shape in each naming: CLS token [1, 1, D], registers [1, R, D], patch embedding
# [D, 3, P, P], the block prefix, and the first MLP layer [F, D] within a block.
LANDMARKS = {
    "official": {"cls": "cls_token", "registers": "storage_tokens", "patch": "patch_embed.proj.weight",
                 "block": "blocks", "mlp_in": "mlp.fc1.weight"},
    "hf": {"cls": "embeddings.cls_token", "registers": "embeddings.register_tokens",
           "patch": "embeddings.patch_embeddings.weight", "block": "layer", "mlp_in": "mlp.up_proj.weight"},
}


class ConversionError(Exception):
    """A bad input: the message names the file or tensor and what is wrong with it."""


def read_weights(path: pathlib.Path) -> dict:
    """name → float32 array from a torch.save'd state dict or a safetensors file, told apart by their bytes."""
    try:
        with open(path, "rb") as f:
            start = f.read(9)
        if len(start) == 9 and start[8:9] == b"{":  # safetensors: u64 header length, then the JSON header
            state = safetensors_io.read(path)[0]
        elif start.startswith((b"PK\x03\x04", b"\x80")):  # torch.save: a zip archive, or a legacy pickle
            state = torch.load(path, map_location="cpu", weights_only=True)
        else:
            state = None
    except Exception as e:  # whatever the readers raise on a missing or corrupt file
        raise ConversionError(f"cannot read {path}: {e}") from e
    if state is None:
        raise ConversionError(f"{path}: neither a PyTorch state dict nor a safetensors file")
    if not isinstance(state, dict):
        raise ConversionError(f"{path}: holds a {type(state).__name__}, not a state dict")
    tensors = {}
    for name, value in state.items():
        if isinstance(value, torch.Tensor):  # numpy has no bfloat16: widen floats first
            value = (value.detach().float() if value.is_floating_point() else value).numpy()
        if not isinstance(value, np.ndarray):
            raise ConversionError(f"{path}: entry {name!r} is a {type(value).__name__}, not a tensor "
                                  "(expected a flat DINOv3 backbone state dict)")
        if not np.issubdtype(value.dtype, np.floating):
            raise ConversionError(f"{path}: tensor {name} has dtype {value.dtype}, expected floating point")
        if not np.isfinite(value).all():
            raise ConversionError(f"{path}: tensor {name} has non-finite values")
        tensors[name] = value.astype(np.float32)
    return tensors


def detect_naming(tensors: dict) -> tuple[str, dict]:
    """("official" | "hf", tensors), the HF names with any "encoder." prefix removed."""
    if "cls_token" in tensors:
        return "official", tensors
    if "embeddings.cls_token" in tensors:
        return "hf", tensors
    if "encoder.embeddings.cls_token" in tensors:
        return "hf", {name.removeprefix("encoder."): value for name, value in tensors.items()}
    raise ConversionError("no cls_token, embeddings.cls_token or encoder.embeddings.cls_token: "
                          "not DINOv3 backbone weights in the official or the Hugging Face naming")


def dim(tensors: dict, name: str, rank: int, axis: int) -> int:
    if name not in tensors:
        raise ConversionError(f"missing tensor {name}")
    shape = tensors[name].shape
    if len(shape) != rank:
        raise ConversionError(f"{name}: shape {list(shape)}, expected rank {rank}")
    return shape[axis]


def encoder_config(tensors: dict, naming: str, args, image_size: int, head: dict) -> ModelConfig:
    """The config from the tensors' shapes, the command line and the head's fields; not yet validated."""
    names = LANDMARKS[naming]
    D = dim(tensors, names["cls"], 3, 2)
    registers = dim(tensors, names["registers"], 3, 1) if names["registers"] in tensors else 0
    block = re.compile(rf"{names['block']}\.(\d+)\.")
    indices = [int(m.group(1)) for m in map(block.match, tensors) if m]
    if not indices:
        raise ConversionError(f"no {names['block']}.N.* tensors: a backbone without blocks")
    heads = max(1, D // DINOV3_HEAD_DIM) if args.heads is None else args.heads
    return ModelConfig(image_size=image_size, patch_size=dim(tensors, names["patch"], 4, 3),
                       image_mean=tuple(args.image_mean), image_std=tuple(args.image_std), encoder_dim=D,
                       encoder_layers=max(indices) + 1, encoder_heads=heads, encoder_registers=registers,
                       encoder_mlp_dim=dim(tensors, f"{names['block']}.0.{names['mlp_in']}", 2, 0), **head)


def renamed_tensors(cfg: ModelConfig) -> list[tuple[str, str, tuple]]:
    """(official name, HF name, shape) of every tensor that conversion only renames."""
    D, F, P = cfg.encoder_dim, cfg.encoder_mlp_dim, cfg.patch_size
    rows = [("cls_token", "embeddings.cls_token", (1, 1, D)),
            ("patch_embed.proj.weight", "embeddings.patch_embeddings.weight", (D, 3, P, P)),
            ("patch_embed.proj.bias", "embeddings.patch_embeddings.bias", (D,)),
            ("norm.weight", "norm.weight", (D,)), ("norm.bias", "norm.bias", (D,))]
    if cfg.encoder_registers > 0:
        rows.append(("storage_tokens", "embeddings.register_tokens", (1, cfg.encoder_registers, D)))
    per_block = [("norm1.weight", "norm1.weight", (D,)), ("norm1.bias", "norm1.bias", (D,)),
                 ("attn.proj.weight", "attention.o_proj.weight", (D, D)),
                 ("attn.proj.bias", "attention.o_proj.bias", (D,)),
                 ("ls1.gamma", "layer_scale1.lambda1", (D,)),
                 ("norm2.weight", "norm2.weight", (D,)), ("norm2.bias", "norm2.bias", (D,)),
                 ("mlp.fc1.weight", "mlp.up_proj.weight", (F, D)), ("mlp.fc1.bias", "mlp.up_proj.bias", (F,)),
                 ("mlp.fc2.weight", "mlp.down_proj.weight", (D, F)), ("mlp.fc2.bias", "mlp.down_proj.bias", (D,)),
                 ("ls2.gamma", "layer_scale2.lambda1", (D,))]
    for i in range(cfg.encoder_layers):
        rows += [(f"blocks.{i}.{official}", f"layer.{i}.{hf}", shape) for official, hf, shape in per_block]
    return rows


def official_table(cfg: ModelConfig) -> dict:
    """name → (shape, required) of the official state dict for this config."""
    D = cfg.encoder_dim
    table = {official: (shape, True) for official, _, shape in renamed_tensors(cfg)}
    table["mask_token"] = ((1, D), False)
    table["rope_embed.periods"] = ((D // cfg.encoder_heads // 4,), True)
    for i in range(cfg.encoder_layers):
        table[f"blocks.{i}.attn.qkv.weight"] = ((3 * D, D), True)
        table[f"blocks.{i}.attn.qkv.bias"] = ((3 * D,), True)
        table[f"blocks.{i}.attn.qkv.bias_mask"] = ((3 * D,), False)  # absent in models without mask_k_bias
    return table


def hf_table(cfg: ModelConfig) -> dict:
    """name → (shape, required) of the HF state dict: the checkpoint's encoder rows without "encoder."."""
    return {name.removeprefix("encoder."): (shape, required) for name, shape, required in tensor_table(cfg)
            if name.startswith("encoder.")}


def listing(names: list[str], shown: int = 8) -> str:
    more = f" and {len(names) - shown} more" if len(names) > shown else ""
    return ", ".join(names[:shown]) + more


def check_tensors(tensors: dict, table: dict, naming: str) -> None:
    """Every required tensor present, none unknown, every shape as in the table."""
    missing = [name for name, (_, required) in table.items() if required and name not in tensors]
    if missing:
        raise ConversionError(f"missing tensors ({naming} naming): {listing(missing)}")
    unexpected = sorted(set(tensors) - set(table))
    if unexpected:
        raise ConversionError(f"unexpected tensors ({naming} naming): {listing(unexpected)} — not part of a "
                              "DINOv3 ViT with a plain MLP and one final norm, or the shape was inferred wrong")
    for name, value in tensors.items():
        if value.shape != table[name][0]:
            raise ConversionError(f"{name}: shape {list(value.shape)}, expected {list(table[name][0])}")


def rope_bf16_periods(periods: np.ndarray, cfg: ModelConfig) -> bool:
    """Whether the stored periods are the bf16-rounded ones of the release (True) or the fp32 formula."""
    head_dim = cfg.encoder_dim // cfg.encoder_heads
    if periods.shape != (head_dim // 4,):  # one period per 4 dims of a head
        raise ConversionError(f"rope_embed.periods: shape {list(periods.shape)}, but {cfg.encoder_heads} heads of "
                              f"{head_dim} need [{head_dim // 4}]; is --heads right?")
    for bf16 in (True, False):
        implied = encoder_rope_periods(dataclasses.replace(cfg, encoder_rope_bf16_periods=bf16)).numpy()
        # bf16 values are exact in f32; fp32 ones may differ from the float64 formula by an ulp.
        if np.allclose(periods, implied, rtol=0 if bf16 else 1e-6, atol=0):
            return bf16
    raise ConversionError(f"rope_embed.periods {periods.tolist()} are neither base^(4j/head_dim) with base "
                          f"{cfg.encoder_rope_base} rounded to bfloat16 nor in fp32")


def official_to_hf(tensors: dict, cfg: ModelConfig) -> dict:
    """The HF-named tensors of a checked official state dict (dinov3.md §3.3); periods and bias_mask dropped."""
    D = cfg.encoder_dim
    hf = {name: tensors[official] for official, name, _ in renamed_tensors(cfg)}
    if "mask_token" in tensors:
        hf["embeddings.mask_token"] = tensors["mask_token"].reshape(1, 1, D)
    for i in range(cfg.encoder_layers):
        qkv = f"blocks.{i}.attn.qkv"
        bias = tensors[f"{qkv}.bias"] * tensors.get(f"{qkv}.bias_mask", np.float32(1))
        # Rows [0, D) are q, [D, 2D) k, [2D, 3D) v, as torch.chunk(qkv, 3, dim=0) splits them.
        q_bias, k_bias, v_bias = np.split(bias, 3)
        if np.any(k_bias != 0):
            raise ConversionError(f"{qkv}.bias: the key bias (bias * bias_mask, entries [{D}, {2 * D})) is not zero "
                                  "but the rarm format has no key bias; bias_mask should be [1]*D + [0]*D + [1]*D")
        q_weight, k_weight, v_weight = np.split(tensors[f"{qkv}.weight"], 3)
        attention = f"layer.{i}.attention"
        hf.update({f"{attention}.q_proj.weight": q_weight, f"{attention}.q_proj.bias": q_bias,
                   f"{attention}.k_proj.weight": k_weight,
                   f"{attention}.v_proj.weight": v_weight, f"{attention}.v_proj.bias": v_bias})
    return hf


def read_head(path: pathlib.Path) -> tuple[ModelConfig, dict]:
    """The config and the temporal.* / comparator.* tensors of a rarm checkpoint."""
    try:
        tensors, metadata = safetensors_io.read(path)
    except Exception as e:  # whatever the reader raises on a corrupt file
        raise ConversionError(f"cannot read --head-from {path}: {e}") from e
    if checkpoint.CONFIG_KEY not in metadata:
        raise ConversionError(f"--head-from {path}: no {checkpoint.CONFIG_KEY} metadata, not a rarm checkpoint")
    try:
        cfg = ModelConfig.from_json(metadata[checkpoint.CONFIG_KEY])
    except ValueError as e:
        raise ConversionError(f"--head-from {path}: {e}") from e
    return cfg, {name: value for name, value in tensors.items() if name.startswith(HEAD_PREFIXES)}


def head_fields(args) -> tuple[dict, ModelConfig | None, dict | None]:
    """(head config fields, the --head-from config and tensors, or None twice for a fresh head)."""
    given = [field for field in HEAD_DEFAULTS if getattr(args, field) is not None]
    if args.head_from is None:
        return {field: getattr(args, field) if field in given else HEAD_DEFAULTS[field]
                for field in HEAD_DEFAULTS}, None, None
    if given:
        options = ", ".join("--" + field.replace("_", "-") for field in given)
        raise ConversionError(f"--head-from fixes the head's config; drop {options}")
    head_cfg, tensors = read_head(args.head_from)
    if head_cfg.layer_norm_eps != ModelConfig.layer_norm_eps:
        raise ConversionError(f"--head-from {args.head_from}: layer_norm_eps {head_cfg.layer_norm_eps}, but the "
                              f"one field serves the head and DINOv3's encoder ({ModelConfig.layer_norm_eps})")
    return {field: getattr(head_cfg, field) for field in HEAD_DEFAULTS}, head_cfg, tensors


def convert(args) -> str:
    """Writes args.out; returns the summary to print."""
    head, head_cfg, head_tensors = head_fields(args)
    # A reused head keeps the frame size it was trained on unless told otherwise.
    image_size = args.image_size
    if image_size is None:
        image_size = head_cfg.image_size if head_cfg else DEFAULT_IMAGE_SIZE
    naming, tensors = detect_naming(read_weights(args.dinov3))
    cfg = encoder_config(tensors, naming, args, image_size, head)
    if head_cfg is not None and head_cfg.encoder_dim != cfg.encoder_dim:
        raise ConversionError(f"--head-from {args.head_from}: encoder_dim {head_cfg.encoder_dim}, but the backbone "
                              f"has encoder_dim {cfg.encoder_dim}")
    try:
        cfg.validate()
    except ValueError as e:
        raise ConversionError(f"the backbone and options give an invalid config: {e}") from e
    if naming == "official":
        periods = tensors.get("rope_embed.periods")
        if periods is None:
            raise ConversionError("missing tensor rope_embed.periods")
        cfg = dataclasses.replace(cfg, encoder_rope_bf16_periods=rope_bf16_periods(periods, cfg))
        check_tensors(tensors, official_table(cfg), naming)
        tensors = official_to_hf(tensors, cfg)
    else:
        check_tensors(tensors, hf_table(cfg), naming)

    if head_tensors is None:
        torch.manual_seed(args.seed)
    model = RarmModel(cfg)
    if head_tensors is None:
        head_tensors = {name: value.numpy().copy() for name, value in model.state_dict().items()
                        if name.startswith(HEAD_PREFIXES)}
    try:
        checkpoint.load_state(model, {**{f"encoder.{n}": v for n, v in tensors.items()}, **head_tensors})
    except (KeyError, ValueError) as e:  # only the --head-from tensors can still be incomplete or misshapen
        raise ConversionError(f"--head-from {args.head_from}: {e.args[0]}") from e
    checkpoint.export(model, args.out)

    state = model.state_dict()
    encoder_params = sum(v.numel() for n, v in state.items() if n.startswith("encoder."))
    head_params = sum(v.numel() for n, v in state.items() if n.startswith(HEAD_PREFIXES))
    if head_cfg is None:
        head_source = f"fresh, seed {args.seed}: for training only, its rewards are meaningless"
    else:
        head_source = f"copied from {args.head_from}"
        if head_cfg.lora_rank > 0:
            head_source += f" (its encoder LoRA, rank {head_cfg.lora_rank}, is not carried over)"
    return "\n".join([
        f"wrote {args.out}",
        f"  encoder: D={cfg.encoder_dim}, {cfg.encoder_layers} layers, {cfg.encoder_heads} heads, "
        f"{cfg.encoder_registers} registers, MLP {cfg.encoder_mlp_dim}, patch {cfg.patch_size}, image "
        f"{cfg.image_size} ({cfg.grid}×{cfg.grid} patches), RoPE periods "
        f"{'bf16-rounded' if cfg.encoder_rope_bf16_periods else 'fp32'}: {encoder_params:,} parameters "
        f"from {args.dinov3} ({naming} naming)",
        f"  head: pool {cfg.pool_grid}×{cfg.pool_grid}, clips of {cfg.clip_length}, C={cfg.temporal_dim}, "
        f"comparator {cfg.comparator_proj_dim}: {head_params:,} parameters {head_source}",
        f"  total: {encoder_params + head_params:,} parameters"])


def parse_args(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0], epilog=__doc__.split("\n\n", 1)[1],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dinov3", type=pathlib.Path, required=True,
                        help="official DINOv3 .pth state dict or Hugging Face DINOv3 safetensors file")
    parser.add_argument("--out", type=pathlib.Path, required=True, help="rarm checkpoint to write")
    head = parser.add_mutually_exclusive_group(required=True)
    head.add_argument("--head-from", type=pathlib.Path, metavar="CHECKPOINT",
                      help="rarm checkpoint whose clip encoder and comparator are reused")
    head.add_argument("--seed", type=int, help="initialise a fresh head (for training) from this seed")
    parser.add_argument("--heads", type=int, help=f"encoder heads (default: D/{DINOV3_HEAD_DIM})")
    parser.add_argument("--image-size", type=int,
                        help=f"frame size S (default: the --head-from checkpoint's, else {DEFAULT_IMAGE_SIZE})")
    parser.add_argument("--image-mean", type=float, nargs=3, default=IMAGENET_MEAN, metavar=("R", "G", "B"),
                        help="normalisation mean (default: ImageNet's, as for the LVD-1689M weights)")
    parser.add_argument("--image-std", type=float, nargs=3, default=IMAGENET_STD, metavar=("R", "G", "B"))
    for field, default in HEAD_DEFAULTS.items():
        parser.add_argument("--" + field.replace("_", "-"), type=type(default),
                            choices=("score", "spread", "step") if field == "gate_slack_unit" else None,
                            help=f"fresh head only (default {default})")
    return parser.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        print(convert(args))
    except ConversionError as e:
        print(f"convert_dinov3: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
