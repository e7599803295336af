"""Constitutive laws ``g*(a)`` of the string (``T = P g*(a)``, eqn A9)."""
from .base import Material

from .from_callable import FromCallable, from_callable
from .laws import Linear, Logarithmic, Quadratic
from .tabulated import Tabulated, tabulated
from .tension_only import TensionOnly, tension_only

__all__ = [
    "Material", "Quadratic", "Linear", "Logarithmic", "Tabulated", "tabulated",
    "FromCallable", "from_callable", "TensionOnly", "tension_only", "get",
]


def get(name_or_material):
    """A material instance from a registered name (``"linear"``) or an instance."""
    if isinstance(name_or_material, Material):
        return name_or_material
    from ..framework.core import registry

    return registry.materials.get(name_or_material)()
