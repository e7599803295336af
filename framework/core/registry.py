"""Registries: name -> plug-in, filled from entry points; those of the core's plug-ins.

Built-ins and third-party packages declare what they provide as entry points in
their ``pyproject.toml`` (groups ``cosserat.elements``, ``cosserat.materials``,
``cosserat.integrators`` here; ``cosserat.problems`` and ``cosserat.reports`` in
:mod:`~cosserat_strings.framework.meta.registry`, the layer that runs them); classes
with a ``name`` also register themselves when they are defined (element groups,
integrators, problems), and code may call :meth:`Registry.register` directly. The
framework imports nothing from the packages above it: it finds them here.
"""
from __future__ import annotations

from importlib.metadata import entry_points

from .errors import InputError


def describe(obj) -> str:
    """One-line description of a registered object: its ``description`` or docstring."""
    text = getattr(obj, "description", None) or (obj.__doc__ or "")
    text = text.strip().splitlines()[0] if text.strip() else ""
    return text


class Registry:
    """Name -> object, filled lazily from one entry-point group and by ``register``."""

    def __init__(self, kind: str, group: str | None = None):
        self.kind, self.group = kind, group
        self._items: dict[str, object] = {}
        self._loaded = group is None

    def register(self, name: str, obj):
        self._items[name] = obj
        return obj

    def _load(self):
        if self._loaded:
            return
        self._loaded = True
        for ep in entry_points(group=self.group):
            if ep.name not in self._items:
                self._items[ep.name] = ep.load()

    def names(self) -> list[str]:
        self._load()
        return sorted(self._items)

    def get(self, name: str):
        if name not in self._items and not self._loaded:  # that one entry point alone: a run imports its own
            for ep in entry_points(group=self.group, name=name):
                self._items[name] = ep.load()
                break
        if name not in self._items:
            self._load()
        try:
            return self._items[name]
        except KeyError:
            raise InputError(self.kind, name, "one of " + ", ".join(self.names())) from None

    def items(self):
        self._load()
        return sorted(self._items.items())

    def __contains__(self, name):
        self._load()
        return name in self._items


elements = Registry("element", "cosserat.elements")
materials = Registry("material", "cosserat.materials")
integrators = Registry("integrator", "cosserat.integrators")
