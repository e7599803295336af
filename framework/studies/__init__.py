"""Studies generic over problems that provide ``exact()``: convergence, work-precision and stability"""
from .convergence import convergence
from .stability import stability
from .work_precision import work_precision

__all__ = ["convergence", "work_precision", "stability"]
