"""Results: arrays plus energies, momenta and solver counters."""
from __future__ import annotations

import attrs
import numpy as np


@attrs.define
class Counters:
    """Work done by a solver (all its Newton solves together)."""

    n_fev: int = 0            # residual evaluations
    n_jev: int = 0            # tangent evaluations
    n_factor: int = 0         # LU factorisations
    n_solve: int = 0          # linear solves
    newton_iterations: int = 0
    n_steps: int = 0          # accepted load or time steps
    n_rejected: int = 0       # rejected (retried) steps
    n_backtracks: int = 0     # line-search halvings
    n_regularized: int = 0    # singular tangents regularised

    def absorb(self, res) -> None:
        """Add the counts of one :class:`~cosserat_strings.framework.solvers.newton.NewtonResult`."""
        self.n_fev += res.n_fev
        self.n_jev += res.n_jev
        self.n_factor += res.n_factor
        self.n_solve += res.n_solve
        self.newton_iterations += res.iterations
        self.n_backtracks += res.n_backtracks
        self.n_regularized += res.n_regularized

    def __add__(self, other: "Counters") -> "Counters":
        return Counters(**{k: v + w for (k, v), w in zip(self.asdict().items(), other.asdict().values())})

    def asdict(self) -> dict:
        return attrs.asdict(self)


@attrs.frozen
class State:
    """The state handed to callbacks: full nodal arrays, shape (n_nodes, dim) each."""

    x: np.ndarray
    v: np.ndarray
    acc: np.ndarray
    step: int
    load_factor: float = 1.0
    newton_iterations: int = 0  # so far, all steps together


@attrs.frozen
class StaticResult:
    """An equilibrium state.

    ``velocity`` and ``acceleration`` are inertial: non-zero when the equilibrium
    is steady in a moving frame (a spinning string), zero otherwise.
    """

    model: object = attrs.field(repr=False)
    x: np.ndarray = attrs.field(repr=False)
    velocity: np.ndarray = attrs.field(repr=False)
    acceleration: np.ndarray = attrs.field(repr=False)
    contact_forces: list = attrs.field(repr=False)
    load_factors: tuple
    newton_results: tuple = attrs.field(repr=False)
    strain_energy: float
    kinetic_energy: float
    linear_momentum: np.ndarray
    angular_momentum: np.ndarray
    counters: Counters
    wall_time_s: float
    flags: tuple = ()          # warnings about the converged state (compression, instability)
    strategy: str = "newton"   # how it was reached

    @property
    def displacement(self) -> np.ndarray:
        """``u = x - X`` (eqn 22), shape (n_nodes, dim)."""
        return self.x - self.model.X


@attrs.frozen
class Trajectory:
    """Recorded states of a dynamic run, ``n_rec`` of them, time axis first."""

    model: object = attrs.field(repr=False)
    scheme: str
    dt: float
    t: np.ndarray = attrs.field(repr=False)                # (n_rec,)
    x: np.ndarray = attrs.field(repr=False)                # (n_rec, n_nodes, dim)
    v: np.ndarray = attrs.field(repr=False)                # (n_rec, n_nodes, dim)
    acc: np.ndarray = attrs.field(repr=False)              # (n_rec, n_nodes, dim)
    strain_energy: np.ndarray = attrs.field(repr=False)    # (n_rec,)
    kinetic_energy: np.ndarray = attrs.field(repr=False)   # (n_rec,)
    linear_momentum: np.ndarray = attrs.field(repr=False)  # (n_rec, dim)
    angular_momentum: np.ndarray = attrs.field(repr=False)  # (n_rec, 3)
    counters: Counters
    wall_time_s: float
    accepted_dt: np.ndarray | None = attrs.field(default=None, repr=False)  # adaptive runs: every step
    rejected: tuple = ()  # adaptive runs: (t, dt, reason) of every rejected step
    potential_energy: np.ndarray | None = attrs.field(default=None, repr=False)  # (n_rec,): of the dead loads
    solver_state: dict | None = attrs.field(default=None, repr=False)  # for a run that continues this one
    #: What changed the model on the way (:func:`~cosserat_strings.framework.solvers.events.run_with_events`),
    #: a record each, in order; the states are in the last model's nodes.
    events: tuple = ()

    @property
    def total_energy(self) -> np.ndarray:
        """Strain + kinetic + the dead loads' potential (gravity): conserved by a conservative run."""
        total = self.strain_energy + self.kinetic_energy
        return total if self.potential_energy is None else total + self.potential_energy

    @property
    def displacement(self) -> np.ndarray:
        return self.x - self.model.X


class LazyStates:
    """Recorded nodal arrays, shape (n_rec, n_nodes, dim), made on demand.

    ``make(records, nodes)`` returns the states of the given record and node indices (1-D
    integer arrays), shape (len(records), len(nodes), dim). A symmetry-reduced run keeps
    a few variables per record and places the nodes only where they are read: indexing by
    record and node (``x[k]``, ``x[:, 0, 1]``) makes just those; ``np.asarray`` makes all.
    """

    __array_priority__ = 10.0

    def __init__(self, make, shape):
        self._make, self.shape = make, tuple(int(n) for n in shape)
        self.ndim, self.dtype = 3, np.dtype(float)

    def __len__(self):
        return self.shape[0]

    def __iter__(self):
        return (self[k] for k in range(len(self)))

    def __array__(self, dtype=None, copy=None):
        out = self._make(np.arange(self.shape[0]), np.arange(self.shape[1]))
        return out if dtype is None else out.astype(dtype)

    def __getitem__(self, key):
        key = key if isinstance(key, tuple) else (key,)
        if any(k is None or k is Ellipsis for k in key) or len(key) > 3:
            return np.asarray(self)[key]
        picks = [np.arange(n)[k] if i < len(key) else np.arange(n)
                 for i, (n, k) in enumerate(zip(self.shape[:2], key + (slice(None),) * 2))]
        out = self._make(np.atleast_1d(picks[0]), np.atleast_1d(picks[1]))
        index = tuple(0 if np.ndim(p) == 0 else slice(None) for p in picks)
        return out[index + key[2:]]


def trajectory_from_states(model, t, states, *, scheme: str, dt: float, counters=None,
                           wall_time_s: float = 0.0, **extra) -> Trajectory:
    """A :class:`Trajectory` from recorded ``states = (x, v, acc)`` (each of shape
    (n_rec, n_nodes, dim)), with its energies and momenta evaluated by the model's own
    assembler, all records at once."""
    x, v, acc = states
    diag = model.assembler().diagnostics(x, v)
    return Trajectory(model=model, scheme=scheme, dt=dt, t=np.asarray(t), x=x, v=v, acc=acc,
                      strain_energy=diag["strain_energy"], kinetic_energy=diag["kinetic_energy"],
                      potential_energy=diag["potential_energy"], linear_momentum=diag["linear_momentum"],
                      angular_momentum=diag["angular_momentum"], counters=counters or Counters(),
                      wall_time_s=wall_time_s, **extra)
