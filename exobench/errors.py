"""User-facing errors: each says what is wrong and how to fix it.

The CLI turns any :class:`ExobenchError` into a one-line message and exit code 2.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class ExobenchError(Exception):
    """Base class of errors caused by input or environment, not by a bug."""


class ConfigError(ExobenchError, ValueError):
    """A parameter, name or size that cannot be used."""


class UnknownNameError(ConfigError, KeyError):
    """A name that is not registered; the message lists the valid choices."""

    def __init__(self, kind: str, name: str, choices: Iterable[str]):
        choices = sorted(choices)
        close = difflib.get_close_matches(name, choices, n=1)
        hint = f" Did you mean {close[0]!r}?" if close else ""
        shown = ", ".join(choices[:40]) + (", ..." if len(choices) > 40 else "")
        super().__init__(f"unknown {kind} {name!r}.{hint} Valid choices: {shown}")
        self.kind, self.name, self.choices = kind, name, choices

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return str(self.args[0])


class RenderBackendError(ExobenchError, RuntimeError):
    """No offscreen OpenGL backend could be used."""


class VerificationError(ExobenchError):
    """Data that fails its checksums or schema; the CLI exits 1 (2 is for bad arguments)."""

    exit_code = 1


class AssetError(ExobenchError, OSError):
    """An asset source that is missing, empty or unreadable."""
