"""Runs whose model changes on the way: events at a time, or when a condition first holds.

An event (a line that breaks, a tether released) ends one model's run at the end of a step
and gives the model the run goes on with, and for each of that model's nodes the node of the
old one whose state it takes. :func:`run_with_events` runs the phases one after the other on
the same step, each integrator started where the last stopped (:meth:`Model.with_state`'s
``t0``: the loads and the supports see the time run on), and joins them in one
:class:`~cosserat_strings.framework.services.results.Trajectory` in the last model's nodes.

An event is any object with:

- ``time``: the time at which it happens (at the end of the first step that reaches it), or
  None;
- ``watches``: whether :meth:`check` must see every step (a condition on the state), or only
  the step its ``time`` falls in;
- ``check(model, t, state) -> dict | None``: its record (what happened, and ``t``) if it
  happens at this state, else None;
- ``apply(model, state, before) -> (model, source)``: the model after it, ``before`` the
  records of the events already applied, and ``source`` (an integer array, one entry per
  node of the new model) the node of ``model`` whose position and velocity each takes.
"""
from __future__ import annotations

import math

import attrs
import numpy as np

from ..core.errors import InputError
from ..services.results import Counters, Trajectory


class _Watch:
    """The ``until`` of :meth:`Solver.solve`: True at the first step where a pending event
    happens (its record kept in :attr:`fired`)."""

    def __init__(self, events):
        self.events = list(events)
        self.fired = None

    def next_step(self, solver) -> int:
        step = solver.step_index
        if any(ev.watches for ev in self.events):
            return step + 1
        due = [math.ceil(ev.time / solver.dt - 1e-9) for ev in self.events if ev.time is not None]
        return max(step + 1, min(due)) if due else 2**62

    def __call__(self, model, t, state) -> bool:
        for ev in self.events:
            record = ev.check(model, t, state)
            if record is not None:
                self.fired = (ev, {**record, "t": float(t)})
                return True
        return False


def _joined(phases, sources, records) -> Trajectory:
    """The phases' trajectories in the last phase's nodes: each phase's states taken through
    the node maps of the events after it; a state recorded twice at an event (the last of
    one phase, the first of the next) is kept once, after the event."""
    n = len(phases)
    maps = []
    for i in range(n):
        idx = np.arange(phases[-1].model.n_nodes)
        for j in range(n - 2, i - 1, -1):
            idx = sources[j][idx]
        maps.append(idx)
    keep = []
    for i, ph in enumerate(phases):
        k = np.ones(len(ph.t), dtype=bool)
        if i + 1 < n and len(ph.t) and len(phases[i + 1].t) and abs(ph.t[-1] - phases[i + 1].t[0]) <= 1e-12 * max(
                1.0, abs(ph.t[-1])):
            k[-1] = False
        keep.append(k)

    def cat(name, nodal=False):
        parts = [np.asarray(getattr(ph, name)) for ph in phases]
        if any(p is None or p.ndim == 0 for p in parts):
            return None
        return np.concatenate([(p[:, m] if nodal else p)[k] for p, m, k in zip(parts, maps, keep)])

    counters = Counters()
    for ph in phases:
        for field in attrs.fields(Counters):
            setattr(counters, field.name, getattr(counters, field.name) + getattr(ph.counters, field.name))
    last = phases[-1]
    return attrs.evolve(last, t=cat("t"), x=cat("x", True), v=cat("v", True), acc=cat("acc", True),
                        strain_energy=cat("strain_energy"), kinetic_energy=cat("kinetic_energy"),
                        potential_energy=cat("potential_energy"), linear_momentum=cat("linear_momentum"),
                        angular_momentum=cat("angular_momentum"), counters=counters,
                        wall_time_s=sum(ph.wall_time_s for ph in phases), events=tuple(records))


def run_with_events(integrator_for, model, events, callbacks=()):
    """Run ``model`` in time with ``events`` (see the module docstring): ``integrator_for(model,
    dt)`` makes each phase's integrator (``dt`` None: the run's own step; after an event, the
    step the first phase took), all on one fixed step. Each event happens once, at the
    end of the first step where it is due; the run then goes on from that state with the
    model the event gives: its positions, velocities and accelerations, each node's taken
    from its source. The accelerations are the step's own, not the balance after the event:
    the jump in force then enters through the next implicit step, which spreads it over the
    step. Started from the balance instead, a step far longer than the modes the event
    excites takes the whole jump as an impulse: measured on a bridle leg released at 33 kN
    (its end's axial mode 0.011 s, dt 0.1 s), its free end moved 1.3 m in the first step
    (13 m/s) where the stretch it lost allows about 0.03 m/s, and its slack segments folded
    within seconds. The callbacks see every phase, and are closed once, at the end.
    An event due at the run's last step has nothing left to change: it is not applied.
    Returns the joined trajectory, its ``events`` the records of those that happened."""
    pending, phases, sources, records = list(events), [], [], []
    current, dt = model, None
    while True:
        integrator = integrator_for(current, dt)
        dt = integrator.dt
        if getattr(integrator, "accepted_dt", None) is not None:
            raise InputError("adaptive", True, "fixed steps for a run whose model changes at events (a line "
                             "failure): the phases go on from a whole step")
        watch = _Watch(pending)
        result = integrator.solve(callbacks, until=watch if pending else None)
        phases.append(result)
        if watch.fired is None:
            break
        event, record = watch.fired
        pending.remove(event)
        state = integrator.state()
        current, source = event.apply(current, state, tuple(records))
        records.append(record)
        source = np.asarray(source, dtype=np.intp)
        sources.append(source)
        current = current.with_state(x0=state.x[source], v0=state.v[source], a0=state.acc[source], t0=integrator.t)
    return _joined(phases, sources, records) if len(phases) > 1 or records else phases[0]
