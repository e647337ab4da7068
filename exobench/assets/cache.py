"""Where exobench keeps assets it builds or downloads: ``$EXOBENCH_CACHE`` or ``~/.cache/exobench``."""

from __future__ import annotations

import os
from pathlib import Path


def cache_root() -> Path:
    return Path(os.environ.get("EXOBENCH_CACHE", Path.home() / ".cache" / "exobench")).expanduser()


def asset_cache() -> Path:
    return cache_root() / "assets"
