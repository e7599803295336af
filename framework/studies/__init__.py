"""Studies generic over problems that provide ``exact()``: work-precision, ..."""
from .work_precision import work_precision

__all__ = ["work_precision"]
