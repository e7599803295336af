"""Every way of giving a law runs on the compiled kernels, held to independent oracles:
finite differences of the law and of its energy, closed forms, and runs of the built-in law
that the swapped one equals."""
import warnings

import attrs
import numpy as np
import pytest

from cosserat_strings import materials
from cosserat_strings.framework.core import jit
from cosserat_strings.materials import compiled
from cosserat_strings.materials.expression import FUNCTIONS, Expression, expression_law
from cosserat_strings.problems import RotatingCircle

needs_numba = pytest.mark.skipif(not jit.available(), reason="numba is not installed (or COSSERAT_NO_JIT is set)")

STRETCHES = np.array([0.7, 0.95, 1.0, 1.1, 1.35, 1.8])


def central(f, a, h=1e-6):
    return (f(a + h) - f(a - h)) / (2 * h)


# Each function of the expression language inside a composite, differentiated from the tree.
@pytest.mark.parametrize("text", [f"{name}(0.3*a + 0.2) * a" for name in FUNCTIONS if name not in ("maximum", "minimum")]
                         + ["maximum(a, 1.2) - minimum(2*a, 1.5)", "a**a - 1", "(a-1)/(a+1)", "2**a - 2",
                            "-(a-1)**3 + pi*a/e", "5"])
def test_expression_slope_is_the_derivative(text):
    expr = Expression(text)
    slope = np.asarray(expr.derivative()(STRETCHES), dtype=float) * np.ones_like(STRETCHES)
    fd = central(expr, STRETCHES) * np.ones_like(STRETCHES)
    smooth = np.ones_like(STRETCHES, dtype=bool)
    if "maximum" in text:  # a kink at a = 1.2 and 0.75: compare away from them
        smooth = (np.abs(STRETCHES - 1.2) > 1e-3) & (np.abs(STRETCHES - 0.75) > 1e-3)
    np.testing.assert_allclose(slope[smooth], fd[smooth], rtol=1e-7, atol=1e-8)


def energy_oracles(law, rec):
    """The compiled energy's derivative is the compiled g; g' is dg; energy(1) = 0."""
    g_of, dg_of = compiled.scalar_function(rec.g), compiled.scalar_function(rec.dg)
    g = np.array([g_of(a) for a in STRETCHES])
    dg = np.array([dg_of(a) for a in STRETCHES])
    e_of = compiled.scalar_function(rec.energy)
    e = lambda a: np.array([e_of(s) for s in np.atleast_1d(a)])  # noqa: E731
    np.testing.assert_allclose(central(e, STRETCHES), g, rtol=1e-6, atol=1e-9)
    gf = lambda a: np.array([g_of(s) for s in np.atleast_1d(a)])  # noqa: E731
    np.testing.assert_allclose(central(gf, STRETCHES), dg, rtol=1e-6, atol=1e-8)
    assert e_of(1.0) == pytest.approx(0.0, abs=1e-15)
    return g, dg


@attrs.frozen
class StiffeningLaw(materials.Material):
    """A third-party law in plain scalar arithmetic: g = (a - 1) + c (a - 1)^3."""

    c: float = 5.0
    name = "test-stiffening"

    def response(self, a):
        return (a - 1.0) + self.c * (a - 1.0) ** 3, 1.0 + 3.0 * self.c * (a - 1.0) ** 2

    def energy(self, a):
        return 0.5 * (a - 1.0) ** 2 + 0.25 * self.c * (a - 1.0) ** 4

    def scalar_law(self):
        c = self.c

        def g(a):
            return (a - 1.0) + c * (a - 1.0) ** 3
        return g


@needs_numba
@pytest.mark.parametrize("make", [
    lambda: expression_law("expr:(a-1)+5*(a-1)**3"),
    lambda: materials.from_callable(lambda a: (a - 1.0) + 5.0 * (a - 1.0) ** 3),
    lambda: StiffeningLaw(),
], ids=["expression", "callable", "scalar_law"])
def test_each_kind_of_law_compiles_to_the_closed_form(make):
    law = make()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "numpy route" note: it compiled
        rec = law.compiled()
    assert isinstance(rec, compiled.FunctionLaw)
    g, dg = energy_oracles(law, rec)
    x = STRETCHES - 1.0
    np.testing.assert_allclose(g, x + 5 * x**3, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(dg, 1 + 15 * x**2, rtol=1e-7)
    energy_of = compiled.scalar_function(rec.energy)
    np.testing.assert_allclose([energy_of(a) for a in STRETCHES], x**2 / 2 + 5 * x**4 / 4, rtol=1e-12, atol=1e-15)


@needs_numba
def test_a_table_compiles_its_pchip():
    """Data of the linear law: PCHIP reproduces it exactly, inside and (linearly) outside."""
    s = np.array([0.8, 1.0, 1.3, 1.7, 2.0])
    table = materials.Tabulated(s, s - 1.0)
    rec = table.compiled()
    assert isinstance(rec, compiled.TableLaw)
    for a in (0.5, 0.8, 0.9, 1.0, 1.21, 1.7, 1.99, 2.5):
        g, dg = compiled_law(rec, a)
        assert g == pytest.approx(a - 1.0, abs=1e-14) and dg == pytest.approx(1.0, abs=1e-13)
        assert compiled_energy(rec, a) == pytest.approx(0.5 * (a - 1.0) ** 2, abs=1e-14)
    curved = materials.Tabulated(s, [-0.15, 0.0, 0.4, 1.3, 2.4])
    rec = curved.compiled()
    g, dg = curved.response(STRETCHES)
    got = np.array([compiled_law(rec, a) for a in STRETCHES]).T
    np.testing.assert_allclose(got[0], g, rtol=1e-13, atol=1e-15)  # scipy's PPoly: an independent evaluation
    np.testing.assert_allclose(got[1], dg, rtol=1e-12, atol=1e-14)
    e = lambda a: np.array([compiled_energy(rec, x) for x in np.atleast_1d(a)])  # noqa: E731
    np.testing.assert_allclose(central(e, STRETCHES), g, rtol=1e-6, atol=1e-9)


if jit.available():
    @jit.jit
    def compiled_law(rec, a):
        return compiled.law(rec, a)

    @jit.jit
    def compiled_energy(rec, a):
        return compiled.energy(rec, a)


@needs_numba
def test_slack_applies_to_any_law():
    law = materials.tension_only(expression_law("expr:(a-1)+5*(a-1)**3"))
    rec = law.compiled()
    assert rec.slack and compiled_law(rec, 0.9) == (0.0, 0.0)
    assert compiled_law(rec, 1.2)[0] == pytest.approx(0.2 + 5 * 0.2**3, rel=1e-14)


@needs_numba
def test_a_law_numba_cannot_compile_says_so_once_and_runs():
    from scipy.special import erf

    law = materials.from_callable(lambda a: erf(a - 1.0))
    with pytest.warns(RuntimeWarning, match=r"no compiled form .*numpy route"):
        assert law.compiled() is None
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert law.compiled() is None  # said once


@needs_numba
@pytest.mark.parametrize("integrator,dt", [("yoshida-4", None), ("average-acceleration", 0.01)])
def test_swapped_laws_run_compiled_and_agree_with_the_builtin(tmp_path, integrator, dt):
    """The ring with the linear law given four ways: the same motion as the built-in law."""
    table = tmp_path / "linear.csv"
    table.write_text("stretch,force\n" + "".join(f"{s},{s - 1.0}\n" for s in (0.5, 1.0, 1.5, 2.0, 3.0)))
    kw = dict(n_points=12, alpha=2.0, t_end=2.0, integrator=integrator, **({"dt": dt} if dt else {}))
    ref = RotatingCircle(material="linear", **kw)
    stretch = ref.summary(ref.solve())["stretch"]
    for law in ("expr:a - 1", str(table), materials.from_callable(lambda a: a - 1.0), StiffeningLaw(c=0.0)):
        problem = RotatingCircle(material=law, **kw)
        assert problem.law().compiled() is not None
        got = problem.summary(problem.solve())["stretch"]
        np.testing.assert_allclose(got, stretch, rtol=1e-11, atol=1e-13)
