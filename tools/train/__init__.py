# SPDX-License-Identifier: Apache-2.0
"""Self-supervised training of the RARM comparator (model.md §4) on the reference model of tools/rarm_ref."""
