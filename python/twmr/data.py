"""The files the package carries (the environment's scene and its robot), written once to a
data folder so that the simulator reads them as it reads any scene: ``$TWMR_DATA`` if set,
else ``~/.cache/twmr/<version>-<digest>/``."""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

from . import _twmr


def data_dir() -> Path:
    """The folder holding the bundled files, written there if missing or different."""
    files = _twmr.bundled_files()
    digest = hashlib.sha256("".join(p + t for p, t in files).encode()).hexdigest()[:12]
    root = os.environ.get("TWMR_DATA")
    if root:
        base = Path(root)
    else:
        cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
        base = cache / "twmr" / f"{_twmr.version()}-{digest}"
    for relative, text in files:
        path = base / relative
        if path.is_file() and path.read_text() == text:
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        # Written beside and renamed over: a reader never sees half a file.
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".partial-")
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    return base


def slip_tracking_scene() -> Path:
    """The scene of ``twmr/SlipTracking-v0`` (the repository's scenes/gym/slip_tracking.toml)."""
    return data_dir() / "scenes" / "gym" / "slip_tracking.toml"
