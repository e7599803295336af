"""The sea state a mooring problem's lines move in: its keys, and the :class:`~.waves.Sea` they make.

:class:`SeaState` is a mixin of fields (each a ``--set`` key): a regular wave
(``wave_height``, ``wave_period``, ``wave_direction``), an irregular sea (``waves=jonswap``
with ``Hs``, ``Tp``, ``gamma``, ``seed``, ``n_components``), or explicit components
(``waves=FILE``, MoorDyn's ``WaveKin 7`` file). A problem calls :meth:`SeaState.sea` with its
water's depth, the height of its mean level and the phase's origin.
"""
from __future__ import annotations

from pathlib import Path

import attrs

from ...framework.core.errors import InputError
from ...framework.core.validation import attrs_validator, integer, positive, real
from .waves import Sea

#: Sea-state fields are listed after a problem's own physics, before its run settings.
SEA = {"rank": 1}


def _field(default, validator):
    return attrs.field(default=default, validator=validator, metadata=SEA)


def wave_kind(name, value):
    """None, regular, jonswap, or a wave components file (rows omega re im [beta])"""
    if value is None or value in ("regular", "jonswap"):
        return value
    if not isinstance(value, str) or not Path(value).is_file():
        raise InputError(name, value, "None, regular, jonswap, or the path of a wave components file (rows "
                         "'omega re im [beta]', MoorDyn's wave_frequencies.txt)")
    return value


@attrs.define(frozen=True, slots=False)
class SeaState:
    """The waves of a scene in water (each field a ``--set`` key)."""

    waves: str | None = _field(None, attrs_validator(wave_kind))
    wave_height: float = _field(0.0, attrs_validator(real, low=0.0))
    wave_period: float = _field(10.0, attrs_validator(positive))
    wave_direction: float = _field(0.0, attrs_validator(real, low=-360.0, high=360.0))
    Hs: float = _field(2.0, attrs_validator(positive))
    Tp: float = _field(10.0, attrs_validator(positive))
    gamma: float = _field(3.3, attrs_validator(real, low=1.0, high=20.0))
    seed: int = _field(1, attrs_validator(integer, low=0))
    n_components: int = _field(100, attrs_validator(integer, low=2, high=100000))

    meanings = {
        "waves": "dynamic: the sea: None (a regular wave where wave_height > 0, else still water), regular, "
                 "jonswap (Hs, Tp, gamma, seed, n_components), or a wave components file (MoorDyn's WaveKin 7 "
                 "format: rows omega re im [beta], rad/s, m, rad)",
        "wave_height": "dynamic: a regular Airy wave's height, crest to trough (m); 0: none",
        "wave_period": "dynamic: the regular wave's period (s)",
        "wave_direction": "dynamic: the direction the waves travel (deg, from +x towards +y)",
        "Hs": "dynamic, waves=jonswap: the significant wave height 4 sqrt(m0) (m)",
        "Tp": "dynamic, waves=jonswap: the spectral peak period (s)",
        "gamma": "dynamic, waves=jonswap: the peak enhancement factor (1: Pierson-Moskowitz)",
        "seed": "dynamic, waves=jonswap: the seed of the components' random phases",
        "n_components": "dynamic, waves=jonswap: the number of components (equally spaced over 0.5-4 x the peak "
                        "frequency)",
    }

    def sea(self, depth: float, surface: float, origin=(0.0, 0.0), g: float = 9.81) -> Sea | None:
        """The sea these fields describe in water of ``depth`` with its mean level at height
        ``surface`` and the waves' phase measured from ``origin`` (x, y); None: still water."""
        where = {"depth": depth, "surface": surface, "origin": origin, "g": g}
        kind = self.waves
        if kind is None:
            kind = "regular" if self.wave_height > 0.0 else None
        if kind is None:
            return None
        if kind == "regular":
            if self.wave_height <= 0.0:
                raise InputError("wave_height", self.wave_height, "a height > 0 for waves=regular")
            return Sea.regular(self.wave_height, self.wave_period, self.wave_direction, **where)
        if kind == "jonswap":
            return Sea.jonswap_sea(self.Hs, self.Tp, self.gamma, self.seed, self.n_components, self.wave_direction,
                                   **where)
        return Sea.from_file(kind, **where)


def wave_elevation(sea, where, t) -> dict:
    """``{"wave_elevation": [...]}``: the surface's rise (m) at the horizontal point ``where``
    at the times ``t``, for a summary; empty in still water."""
    if sea is None:
        return {}
    return {"wave_elevation": [float(sea.elevation(where[0], where[1], ti)) for ti in t]}
