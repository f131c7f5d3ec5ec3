"""Shared fixtures: the repository's root (scenes are read from there) and the `twmr` binary
the command-line comparisons run (``$TWMR_BIN``, else the release build of
``$CARGO_TARGET_DIR`` or ``target/``)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def root() -> Path:
    return ROOT


@pytest.fixture
def twmr_bin() -> Path:
    candidates = []
    if os.environ.get("TWMR_BIN"):
        candidates.append(Path(os.environ["TWMR_BIN"]))
    target = Path(os.environ.get("CARGO_TARGET_DIR") or ROOT / "target")
    candidates.append(target / "release" / "twmr")
    if shutil.which("twmr"):
        candidates.append(Path(shutil.which("twmr")))
    for c in candidates:
        if c.is_file():
            return c
    pytest.fail(
        "no twmr binary: build it with `cargo build --release` or set TWMR_BIN "
        f"(looked at {', '.join(map(str, candidates))})"
    )
