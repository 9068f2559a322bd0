# SPDX-License-Identifier: Apache-2.0
"""The PyTorch reference of the RARM model: the spec of record on the Python side.

The C++ runtime must reproduce what this package computes (tests/core/test_golden.cpp); the training code trains
exactly this definition. See docs/checkpoint-format.md for the file format and ../shared/design/model.md for
the model.
"""
