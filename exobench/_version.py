"""The exobench version, one place for the package and the recorded metadata."""

__version__ = "0.1.0"
