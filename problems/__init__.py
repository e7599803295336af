"""Declarative problem definitions with their exact solutions.

Each problem is imported when it is first asked for (``from cosserat_strings.problems import
MooringLine``, or by name through the registry): a run pays for the modules of its own
problem only.
"""
import importlib

#: Each problem class and the module that defines it.
WHERE = {"MooringBridle": "bridle", "Catenary": "catenary", "FallingChain": "falling_chain",
         "MooringLine": "mooring_line", "MooringNetwork": "mooring_network", "ReleasedCable": "released_cable",
         "RotatingCircle": "rotating_circle", "RotatingStraight": "rotating_straight",
         "SpreadMooring": "spread_mooring", "TautString": "taut_string", "TetheredMass": "tethered_mass",
         "WhirlingRope": "whirling_rope"}

__all__ = sorted(WHERE)


def __getattr__(name):
    if name in WHERE:
        return getattr(importlib.import_module(f".{WHERE[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return __all__
