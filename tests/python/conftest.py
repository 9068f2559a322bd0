# SPDX-License-Identifier: Apache-2.0
"""Makes tools/ importable (rarm_ref and the converters) for the Python tests, and the built `rarm` package
($RARM_BUILD_DIR/python, default <repo>/build/python) for the binding tests, which skip if it is not built."""
import os
import pathlib
import sys

TOOLS = pathlib.Path(__file__).resolve().parents[2] / "tools"
sys.path.insert(0, str(TOOLS))

BUILD_DIR = pathlib.Path(os.environ.get("RARM_BUILD_DIR", TOOLS.parent / "build"))
sys.path.insert(0, str(BUILD_DIR / "python"))
