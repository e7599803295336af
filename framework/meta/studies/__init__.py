"""Studies generic over :class:`~cosserat_strings.framework.meta.problem.Studyable` problems:
convergence, work-precision and stability."""
from .convergence import convergence
from .stability_map import stability
from .work_precision import work_precision

__all__ = ["convergence", "work_precision", "stability"]
