"""The identifiability diagnosis: rank, condition, and the group combinations the data cannot separate."""

import numpy as np
import pytest

import cvxupdate as cu
from tests.helpers import shear_building, shear_data


def test_full_rank_report_problem_2(tam):
    report = cu.identifiability(tam.model, tam.exact_modes(2))
    assert isinstance(report, cu.Identifiability)
    assert (report.rank, report.n_parameters, report.n_equations) == (6, 6, 10)
    assert report.identifiable and report.unidentifiable == [] and report.explain() == ""
    assert report.singular_values.shape == (6,) and np.all(np.diff(report.singular_values) <= 0)
    system = cu.build_system(tam.model, tam.exact_modes(2))
    np.testing.assert_allclose(report.singular_values, system.scaled_singular_values())
    assert report.condition_number == pytest.approx(system.condition_number())
    assert report.require() is report


@pytest.mark.parametrize("n_modes", [2, 3])
def test_guyan_cannot_separate_springs_in_series(n_modes):
    """The issue's target: Guyan condenses each unmeasured floor away; its two springs act only in series."""
    model, data = shear_building(), shear_data(n_modes)
    report = cu.identifiability(model, data, reduction="guyan")
    assert report.rank == 3 and report.condition_number == np.inf
    assert report.unidentifiable == [("k1", "k2"), ("k3", "k4"), ("k5", "k6")]
    system = cu.build_system(model, data, check=False)
    for direction in report.directions:
        assert direction.shape == (1, 6)
        # the named change leaves L s unchanged
        assert np.linalg.norm(system.matrix @ direction[0]) <= 1e-12 * np.linalg.norm(system.matrix)
    with pytest.raises(cu.IdentifiabilityError, match=r"rank 3 < 6.*\['k1', 'k2'\].*\['k3', 'k4'\].*\['k5', 'k6'\]"):
        cu.update(model, data)


def test_the_diagnosis_says_which_path_identifies_the_shear_building():
    """The dynamic residual keeps the unmeasured floors as unknowns: one mode is too few, two are enough."""
    model = shear_building()
    one = cu.identifiability(model, shear_data(1), method="dynamic-residual")
    assert one.rank == 3 and not one.identifiable and one.subject == "J"
    assert "Eq. (21)" in one.explain() and "1 more mode" in one.explain()
    two = cu.identifiability(model, shear_data(2), method="dynamic-residual")
    assert two.identifiable and two.rank == 6 and np.isfinite(two.condition_number)
    with pytest.raises(cu.IdentifiabilityError, match="1 more mode"):
        cu.update(model, shear_data(1), method="dynamic-residual")


def test_silent_group_is_its_own_combination():
    big = np.diag([1.0, 1.0, 0.0])
    tiny = np.diag([0.0, 0.0, 1.0])
    model = cu.ParameterizedModel(np.eye(3), [big, tiny], [1.0, 1.0])
    report = cu.identifiability(model, cu.ModalData(np.array([[1.0], [1.0], [1e-14]]), [1.0]))
    assert report.silent == ("k2",) and report.unidentifiable == [("k2",)] and report.rank == 1
    assert "below round-off" in report.explain()


def test_duplicated_group_and_independent_blocks(kabe):
    groups = [*kabe.model.groups, kabe.model.groups[0], kabe.model.groups[3]]
    model = cu.ParameterizedModel(kabe.model.mass, groups, [*kabe.model.nominal, 1.0, 2.0])
    report = cu.identifiability(model, kabe.exact_modes(3))
    assert report.rank == 6 and report.unidentifiable == [("k1", "k7"), ("k4", "k8")]
    np.testing.assert_allclose(np.abs(report.directions[0][0, [0, 6]]), np.full(2, np.abs(report.directions[0][0, 0])))


def test_a_block_with_two_null_directions():
    """Three copies of one group: a single block of three groups with two independent invisible changes."""
    k = np.array([[2.0, -1.0], [-1.0, 2.0]])
    model = cu.ParameterizedModel(np.eye(2), [k, k, k, np.diag([1.0, 0.0])], [1.0, 1.0, 1.0, 1.0])
    report = cu.identifiability(model, cu.normal_modes(model))
    assert report.unidentifiable == [("k1", "k2", "k3")] and report.directions[0].shape == (2, 4)
    assert "2 independent changes" in report.explain()


def test_rank_deficiency_can_be_allowed_for_regularized_solves():
    model, data = shear_building(), shear_data(2)
    system = cu.build_system(model, data, check=False)
    report = cu.check_identifiable(system, allow_rank_deficient=True)
    assert report.rank == 3
    assert report.require(allow_rank_deficient=True) is report
    with pytest.raises(cu.IdentifiabilityError, match=r"\['k5', 'k6'\]"):
        cu.check_identifiable(system)


def test_bad_arguments(tam):
    with pytest.raises(cu.DataError, match="method must be None"):
        cu.identifiability(tam.model, tam.exact_modes(2), method="normal")
    with pytest.raises(cu.DataError, match="theta is for method='dynamic-residual'"):
        cu.identifiability(tam.model, tam.exact_modes(2), theta=tam.exact_theta)
    with pytest.raises(cu.ModelError):
        cu.identifiability("model", tam.exact_modes(2))
