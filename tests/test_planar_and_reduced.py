"""Model no more than a scene needs: planar scenes in 2-D, the ring's symmetry-reduced model."""
import json

import numpy as np
import pytest

from cosserat_strings.framework.meta.cli import main
from cosserat_strings.framework.meta.planar import planar_axis
from cosserat_strings.problems import Catenary, RotatingCircle, RotatingStraight, TetheredMass, WhirlingRope


@pytest.mark.parametrize("problem, axis", [(RotatingCircle(), 2), (RotatingStraight(), 2), (Catenary(), 1),
                                           (TetheredMass(), 1), (WhirlingRope(), None)])
def test_planar_axis(problem, axis):
    """The whirling rope spins about an axis in its own plane: not a planar scene for 2-D."""
    assert planar_axis(problem.build()) == axis


def test_planar_variant_gives_the_same_answer_in_2d():
    p3 = RotatingStraight(n_points=6, gamma=3.0)
    p2, m2, note = p3.planar_variant()
    assert p2.dim == 2 and m2.dim == 2 and "2-D" in note
    s3, s2 = p3.summary(p3.solve()), p2.summary(p2.solve(m2))
    assert s2["tip_displacement"] == pytest.approx(s3["tip_displacement"], rel=1e-11)
    rope, model, note = WhirlingRope().planar_variant()
    assert rope == WhirlingRope() and model.dim == 3 and note is None


def test_cli_runs_planar_scenes_in_2d_unless_dim_is_fixed(capsys):
    assert main(["run", "catenary", "--set", "n_points=8", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["params"]["dim"] == 2 and "2-D" in rec["notes"][0]
    assert main(["run", "catenary", "--set", "n_points=8", "--set", "dim=3", "--json"]) == 0
    rec3 = json.loads(capsys.readouterr().out)
    assert rec3["params"]["dim"] == 3 and rec3["notes"] == []
    assert rec3["result"]["sag"] == pytest.approx(rec["result"]["sag"], rel=1e-10)


def test_reduced_ring_matches_the_full_3d_model():
    kw = dict(n_points=16, alpha=2.0, t_end=0.5, record_every=20)
    errs = []
    for dt in (1e-3, 5e-4):
        full = RotatingCircle(dt=dt, **kw)
        reduced = RotatingCircle(dt=dt, representation="reduced", **kw)
        sf, sr = full.summary(full.solve()), reduced.summary(reduced.solve())
        errs.append(np.max(np.abs(np.asarray(sf["stretch"]) - sr["stretch"])))
        np.testing.assert_allclose(sf["angular_momentum"], sr["angular_momentum"], rtol=1e-5)
    assert errs[1] < errs[0] / 3.5  # they differ by the full run's O(dt^2) time error only
    reduced = RotatingCircle(representation="reduced", **kw)
    traj = reduced.solve()
    exact, red = reduced.references(traj)
    assert reduced.errors(reduced.summary(traj), exact, red)["stretch_vs_reduced"] < 1e-10


def test_reduced_ring_places_nodes_on_demand_and_its_diagnostics_are_the_assembler_s():
    p = RotatingCircle(n_points=16, alpha=1.5, t_end=0.3, stretch_rate0=0.4, representation="reduced")
    traj = p.solve()
    x = np.asarray(traj.x)
    assert x.shape == traj.x.shape == (len(traj.t), 16, 3)
    for key in (5, -1, (slice(None), 0, 1), (slice(2, 9, 3), [1, 4]), (3, slice(None), 0), ([0, -1],)):
        np.testing.assert_array_equal(traj.x[key], x[key])
    # every node on the circle of the reduced stretch, and the assembler's energies on every record
    chord = np.linalg.norm(x[:, 1] - x[:, 0], axis=1)
    np.testing.assert_allclose(chord / (p.length / 16), p.reduced(t=traj.t)["stretch"], rtol=1e-9)
    diag = traj.model.assembler().diagnostics(x, np.asarray(traj.v))
    for key in ("strain_energy", "kinetic_energy", "angular_momentum"):
        np.testing.assert_allclose(getattr(traj, key), diag[key], rtol=1e-10, atol=1e-12)
    seen = []
    p.solve(callbacks=[lambda model, t, state: seen.append((t, state.x.copy()))])
    assert [t for t, _ in seen] == list(traj.t) and np.array_equal(seen[7][1], x[7])
