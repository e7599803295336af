"""Studies generic over problems that provide ``exact()``: work-precision and stability"""
from .stability import stability
from .work_precision import work_precision

__all__ = ["work_precision", "stability"]
