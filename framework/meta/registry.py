"""The registries of what the command line runs: problems and reports (entry-point groups
``cosserat.problems``, ``cosserat.reports``), beside those of the core's plug-ins, which it
re-exports so that one module names every registry."""
from __future__ import annotations

from ..core.registry import Registry, describe, elements, integrators, materials

problems = Registry("problem", "cosserat.problems")
reports = Registry("report", "cosserat.reports")

__all__ = ["Registry", "describe", "elements", "integrators", "materials", "problems", "reports"]
