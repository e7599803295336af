"""Element groups that plug into the generic assembler."""
from .cosserat_string import CosseratString
from .point_mass import PointMass

__all__ = ["CosseratString", "PointMass"]
