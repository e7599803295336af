"""Declarative problem definitions with their exact solutions."""
from .catenary import Catenary
from .rotating_circle import RotatingCircle
from .rotating_straight import RotatingStraight
from .taut_string import TautString

__all__ = ["RotatingStraight", "RotatingCircle", "Catenary", "TautString"]
