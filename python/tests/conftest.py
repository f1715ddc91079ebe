"""Shared helpers of the Python tests: the repository's paths and the `quadsim` binary."""

import os
import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
URDF = REPO / "urdf"


def quadsim_binary() -> Path | None:
    """The `quadsim` command-line program: $QUADSIM_BIN, else target/{release,debug}/quadsim,
    else the one on PATH."""
    env = os.environ.get("QUADSIM_BIN")
    if env:
        return Path(env)
    for profile in ("release", "debug"):
        p = REPO / "target" / profile / "quadsim"
        if p.exists():
            return p
    found = shutil.which("quadsim")
    return Path(found) if found else None


@pytest.fixture
def quadsim_bin() -> Path:
    p = quadsim_binary()
    if p is None:
        if os.environ.get("CI") == "true":
            pytest.fail("no quadsim binary (set QUADSIM_BIN or build it with cargo build)")
        pytest.skip("no quadsim binary: build it with `cargo build` (or set QUADSIM_BIN)")
    return p
