# SPDX-License-Identifier: Apache-2.0
"""Writing and reading rarm checkpoints (docs/checkpoint-format.md) from the reference model."""
from __future__ import annotations

import numpy as np
import torch

from . import safetensors_io
from .config import ModelConfig
from .model import RarmModel
from .tensor_table import tensor_table

CONFIG_KEY = "rarm.config"


def export(model: RarmModel, path) -> None:
    """Writes the model's weights in tensor-table order, f32, with its config in __metadata__."""
    state = model.state_dict()
    tensors = {}
    for name, shape, required in tensor_table(model.cfg):
        if name not in state:
            if required:
                raise KeyError(f"model has no tensor {name}")
            continue
        value = state[name].detach().to(torch.float32).cpu().numpy()
        if tuple(value.shape) != shape:
            raise ValueError(f"{name}: shape {tuple(value.shape)} != table {shape}")
        tensors[name] = value
    extra = set(state) - set(tensors)
    if extra:
        raise KeyError(f"tensors missing from the table: {sorted(extra)}")
    safetensors_io.write(path, tensors, {CONFIG_KEY: model.cfg.to_json()})


def load(path) -> RarmModel:
    tensors, metadata = safetensors_io.read(path)
    cfg = ModelConfig.from_json(metadata[CONFIG_KEY])
    model = RarmModel(cfg)
    load_state(model, tensors)
    return model


def load_state(model: RarmModel, tensors: dict) -> None:
    """Copies numpy tensors into the model, checking names and shapes against its table both ways."""
    table = {name: (shape, required) for name, shape, required in tensor_table(model.cfg)}
    unknown = set(tensors) - set(table)
    if unknown:
        raise KeyError(f"unknown tensors: {sorted(unknown)}")
    missing = [n for n, (_, req) in table.items() if req and n not in tensors]
    if missing:
        raise KeyError(f"missing tensors: {missing}")
    state = model.state_dict()
    for name, value in tensors.items():
        if tuple(value.shape) != table[name][0]:
            raise ValueError(f"{name}: shape {tuple(value.shape)} != {table[name][0]}")
        state[name] = torch.from_numpy(np.asarray(value, dtype=np.float32))
    model.load_state_dict(state)
