"""Every g* law: derivative and energy against finite differences and hand values."""
import numpy as np
import pytest

from cosserat_strings import materials
from cosserat_strings.framework import registry
from cosserat_strings.framework.core.errors import InputError

A = np.linspace(0.6, 3.0, 9)


def all_laws():
    laws = [cls() for _, cls in registry.materials.items()]
    laws += [
        materials.tabulated([0.8, 1.0, 1.2, 1.5, 2.0, 3.0], [-0.3, 0.0, 0.25, 0.9, 2.5, 7.0]),
        materials.from_callable(lambda a: np.sinh(a - 1.0)),
        materials.from_callable(lambda a: a**3 - 1.0, dg=lambda a: 3 * a**2),
        materials.tension_only(materials.Quadratic()),
    ]
    return laws


@pytest.mark.parametrize("law", all_laws(), ids=lambda m: type(m).__name__)
def test_derivative_matches_finite_differences(law):
    h = 1e-6
    a = A[np.abs(A - 1.0) > 2 * h]  # tension_only has a kink at a = 1
    g, dg = law.response(a)
    fd = (law.response(a + h)[0] - law.response(a - h)[0]) / (2 * h)
    np.testing.assert_allclose(dg, fd, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("law", all_laws(), ids=lambda m: type(m).__name__)
def test_energy_is_integral_of_g(law):
    h = 1e-6
    a = A[np.abs(A - 1.0) > 2 * h]
    np.testing.assert_allclose(law.energy(np.array([1.0])), 0.0, atol=1e-14)
    fd = (law.energy(a + h) - law.energy(a - h)) / (2 * h)
    np.testing.assert_allclose(fd, law.response(a)[0], rtol=1e-6, atol=1e-8)


def test_closed_forms_by_hand():
    a = np.array([2.0])
    assert materials.Quadratic().response(a)[0][0] == pytest.approx(1.5)       # (4 - 1)/2
    assert materials.Quadratic().energy(a)[0] == pytest.approx(4.0 / 6.0)      # (8 - 6 + 2)/6
    assert materials.Linear().energy(a)[0] == pytest.approx(0.5)
    assert materials.Logarithmic().energy(a)[0] == pytest.approx(2 * np.log(2) - 1)


def test_complex_step_derivative_is_exact():
    law = materials.from_callable(lambda a: np.exp(a) - np.e)
    g, dg = law.response(A)
    np.testing.assert_allclose(dg, np.exp(A), rtol=1e-15)
    np.testing.assert_allclose(law.energy(A), np.exp(A) - np.e - np.e * (A - 1.0), rtol=1e-13, atol=1e-15)


def test_tension_only_is_slack_in_compression():
    law = materials.tension_only(materials.Linear())
    g, dg = law.response(np.array([0.5, 0.99, 1.5]))
    np.testing.assert_array_equal(g[:2], 0.0)
    np.testing.assert_array_equal(dg[:2], 0.0)
    assert g[2] == pytest.approx(0.5)


def test_tabulated_interpolates_its_points_and_stays_monotone():
    s = np.array([1.0, 1.1, 1.3, 1.6, 2.0])
    g = np.array([0.0, 0.05, 0.4, 0.45, 1.5])
    law = materials.tabulated(s, g)
    np.testing.assert_allclose(law.response(s)[0], g, atol=1e-14)
    fine = np.linspace(0.8, 2.5, 500)
    assert np.all(np.diff(law.response(fine)[0]) >= -1e-14)
    assert np.all(law.response(fine)[1] >= 0)


@pytest.mark.parametrize("stretch, g, param", [
    ([1.0, 1.0, 1.2], [0.0, 0.1, 0.2], "stretch"),
    ([1.0, 1.1, 1.2], [0.0, 0.3, 0.2], "g"),
    ([1.0, 1.1], [0.0], "g"),
])
def test_tabulated_rejects_bad_tables(stretch, g, param):
    with pytest.raises(InputError) as info:
        materials.tabulated(stretch, g)
    assert info.value.param == param


def test_tabulated_from_csv(tmp_path):
    f = tmp_path / "rope.csv"
    f.write_text("stretch,force\n1.0,0\n1.05,10\n1.1,30\n")
    law = materials.Tabulated.from_csv(f)
    assert law.response(np.array([1.05]))[0][0] == pytest.approx(10.0)
    f.write_text("strain,force\n1,0\n")
    with pytest.raises(InputError):
        materials.Tabulated.from_csv(f)


def test_registry_names_resolve():
    assert isinstance(materials.get("linear"), materials.Linear)
    with pytest.raises(InputError):
        materials.get("steel")
