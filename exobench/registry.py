"""A registry per plugin kind, extensible without editing exobench.

Users add a plugin in one of three ways:

* ``@exobench.distractors.register("my-kind")`` on their class, in their own code;
* an entry point in their package (``[project.entry-points."exobench.distractors"]``);
* a ``package.module:Class`` path wherever a name is accepted.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator
from importlib.metadata import entry_points
from typing import Generic, TypeVar

from exobench.errors import ConfigError, UnknownNameError

T = TypeVar("T")


class Registry(Generic[T]):
    """Names to plugin objects (classes or factories) of one kind."""

    def __init__(self, kind: str, group: str):
        self.kind = kind
        self.group = group
        self._items: dict[str, T] = {}
        self._loaded_entry_points = False

    def register(self, name: str, obj: T | None = None, *, overwrite: bool = False):
        """Register ``obj`` under ``name``; without ``obj``, return a decorator."""

        def add(item: T) -> T:
            if name in self._items and not overwrite and self._items[name] is not item:
                raise ConfigError(
                    f"{self.kind} {name!r} is already registered; pass overwrite=True to replace it"
                )
            self._items[name] = item
            return item

        return add(obj) if obj is not None else add

    def _load_entry_points(self) -> None:
        if self._loaded_entry_points:
            return
        self._loaded_entry_points = True
        for ep in entry_points(group=self.group):
            if ep.name not in self._items:
                self._items[ep.name] = ep.load()

    def get(self, name: str) -> T:
        """The plugin registered as ``name``, or loaded from ``module:attr``."""
        if name in self._items:
            return self._items[name]
        if ":" in name:
            return self._import(name)
        self._load_entry_points()
        if name in self._items:
            return self._items[name]
        raise UnknownNameError(self.kind, name, self._items)

    def _import(self, path: str) -> T:
        module, _, attr = path.partition(":")
        try:
            return getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as err:
            raise ConfigError(f"cannot load {self.kind} {path!r}: {err}") from None

    def names(self) -> list[str]:
        self._load_entry_points()
        return sorted(self._items)

    def items(self) -> Iterator[tuple[str, T]]:
        for name in self.names():
            yield name, self._items[name]

    def __contains__(self, name: str) -> bool:
        self._load_entry_points()
        return name in self._items
