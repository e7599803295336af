"""Progress of long dynamic runs on a terminal: simulated time, steps/s, ETA, Newton iterations.

A callback ``(model, t, state)`` drawing a tqdm bar (tqdm is a small, well-kept
library that handles terminals, rates and ETA correctly) on stderr.
"""
from __future__ import annotations

import shutil
import sys

from tqdm import tqdm

from ..core import jit


class Progress:
    """Progress bar over simulated time ``[0, t_end]``; silent unless ``enabled``.

    The Newton iteration count comes from ``state.newton_iterations``.
    """

    def __init__(self, t_end: float, enabled: bool | None = None, label="t"):
        if enabled is None:
            enabled = sys.stdout.isatty() and sys.stderr.isatty()
        self.enabled, self._t = enabled, 0.0
        if enabled and jit.cache_is_cold():  # else the bar sits at 0 with an ETA of hours, and says nothing
            print("cosserat: first run of this version here: compiling its kernels (up to a minute, once; "
                  "later runs load them from the disk cache)", file=sys.stderr, flush=True)
        width = shutil.get_terminal_size((100, 24)).columns or 100
        self.bar = (tqdm(total=float(t_end), unit=" t", desc=label, file=sys.stderr, ncols=width,
                         bar_format="{desc} {n:.4g}/{total:.4g} |{bar}| {elapsed}<{remaining}{postfix}")
                    if enabled else None)
        self._steps = 0

    def __call__(self, model, t, state):
        if self.bar is None:
            return
        self.bar.update(t - self._t)
        self._t = t
        if state.step - self._steps >= 50 or state.step == 0:
            self._steps = state.step
            elapsed = self.bar.format_dict.get("elapsed") or 0.0
            post = {"steps": state.step, "newton": state.newton_iterations}
            if elapsed > 0:
                post["steps/s"] = f"{state.step / elapsed:.0f}"
            self.bar.set_postfix(post, refresh=False)

    def next_step(self, solver) -> int:
        """About 200 updates a run: a solver may run compiled between them."""
        n = getattr(solver, "n_steps", None)
        return solver.step_index + (max(1, n // 200) if n else 1)

    def close(self, model=None, t=None, state=None):
        if self.bar is not None:
            self.bar.close()
            self.bar = None
