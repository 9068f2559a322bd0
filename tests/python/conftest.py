# SPDX-License-Identifier: Apache-2.0
"""Makes tools/ importable (rarm_ref and the converters) for the Python tests."""
import pathlib
import sys

TOOLS = pathlib.Path(__file__).resolve().parents[2] / "tools"
sys.path.insert(0, str(TOOLS))
