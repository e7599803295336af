"""Declarative problem definitions with their exact solutions."""
from .rotating_circle import RotatingCircle
from .rotating_straight import RotatingStraight

__all__ = ["RotatingStraight", "RotatingCircle"]
