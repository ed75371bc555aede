"""Measured modes that do not make sense for the model (cvxupdate.system.validation).

Eigenvalues in the wrong unit, the same mode twice, modes the test DOFs cannot tell apart.
"""

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.elements import Spring, assemble


def unit_notes(res) -> list[str]:
    """The warnings but the TAM's reduction error (``UpdateResult.reduction_error``, tested in tests/updating)."""
    return [w for w in res.warnings if "reduction='dynamic'" not in w]


HZ_SQUARED = (lambda omega: (omega / (2 * np.pi)) ** 2, "Hz squared")  # from_omega(f), or f**2 as eigenvalues


OMEGA = (lambda omega: omega, "omega in rad/s were given")


HZ = (lambda omega: omega / (2 * np.pi), "frequencies in Hz were given")


@pytest.mark.parametrize(
    "problem, given, guess",
    [("kabe", *HZ_SQUARED), ("kabe", *OMEGA), ("kabe", *HZ), ("tam", *HZ_SQUARED), ("tam", *HZ)],
)
def test_eigenvalues_in_the_wrong_unit_are_flagged(problem, given, guess, request):
    problem = request.getfixturevalue(problem)
    modes = problem.exact_modes(3)
    wrong = cu.ModalData(modes.shapes, given(modes.omega), dofs=modes.dofs)
    res = cu.update(problem.model, wrong, method="lstsq")
    warnings = [w for w in res.warnings if "reduction='dynamic'" not in w]  # the TAM's reduction error (tam)
    assert len(warnings) == 1 and guess in warnings[0], res.warnings
    assert "from_hz" in warnings[0]


def test_eigenvalues_far_below_the_model_without_a_unit_explanation(kabe):
    modes = kabe.exact_modes(3)
    res = cu.update(kabe.model, cu.ModalData(modes.shapes, modes.eigenvalues / 1000.0))
    assert len(res.warnings) == 1 and "times below the model's Rayleigh quotients" in res.warnings[0]
    assert "look like" not in res.warnings[0]


def test_no_unit_warning_on_the_paper_problems(kabe, tam):
    cases = [(kabe, kabe.simulated), (kabe, kabe.orthogonalized), (kabe, kabe.simulated.select([0]))]
    cases += [(kabe, kabe.exact_modes(m)) for m in (1, 2, 8)] + [(tam, tam.exact_modes(m)) for m in (2, 3, 5, 8)]
    cases.append((tam, tam.exact_modes().select([5, 6, 7])))  # modes a 5-DOF TAM cannot represent
    for problem, data in cases:
        for method in cu.METHODS:
            assert unit_notes(cu.update(problem.model, data, method=method)) == []


def test_no_unit_warning_on_noisy_modes(kabe):
    """10 % shape noise and 1 % frequency noise, as in examples/noisy_modes.py: no false alarm."""
    rng = np.random.default_rng(7)
    modes = kabe.exact_modes(3)
    for _ in range(30):
        shapes = modes.shapes + 0.1 * np.abs(modes.shapes).max(axis=0) * rng.standard_normal(modes.shapes.shape)
        data = cu.ModalData(shapes, modes.eigenvalues * (1 + 0.01 * rng.standard_normal(3)))
        assert cu.update(kabe.model, data, method="lstsq").warnings == ()


@pytest.mark.parametrize("scale", [1.0, -3.0, 1e-4])
def test_the_same_mode_twice_is_a_data_error(kabe, scale):
    modes = kabe.exact_modes(3)
    shapes = np.column_stack([modes.shapes, scale * modes.shapes[:, 1]])
    data = cu.ModalData(shapes, [*modes.eigenvalues, modes.eigenvalues[1]])
    with pytest.raises(cu.DataError, match=r"modes 1 and 3 are nearly collinear: MAC = 1\.000000 > 0\.99"):
        cu.update(kabe.model, data)
    with pytest.raises(cu.DataError, match="nearly collinear"):
        cu.build_system(kabe.model, data, check=False)


def test_nearly_collinear_modes_at_too_few_test_dofs(tam):
    """Modes 2 and 8 of Problem 2 have MAC 0.976 at the five test DOFs; at three of them they coincide."""
    data = tam.exact_modes().select([1, 7]).at_dofs([4, 5, 6])
    mac = float(cu.mac(data.shapes[:, 0], data.shapes[:, 1])[0, 0])
    assert mac > 0.99
    with pytest.raises(cu.DataError, match=rf"modes 0 and 1 are nearly collinear: MAC = {mac:.6f}"):
        cu.update(tam.model, data)


def test_modes_alike_only_without_the_mass_are_a_warning():
    """With masses 1 and 1e-8, (1, 1e4) and (1, -1e4) are M-orthogonal although their MAC is 0.99999996."""
    model = assemble([Spring("a", 0), Spring("b", 0, 1)], masses=[1.0, 1e-8], nominal={"a": 1.0, "b": 1.0})
    data = cu.ModalData(np.array([[1.0, 1.0], [1e4, -1e4]]), [0.5, 2e8])
    res = cu.update(model, data, method="lstsq")
    assert any("look alike at the test DOFs (MAC = 1.0000)" in note for note in res.warnings), res.warnings


def test_unsquared_omega_of_a_slow_structure_is_not_flagged(tam):
    """The documented blind spot: at omega = 6-10 rad/s (Problem 2) omega is only 6-10 times below omega**2,
    which a model error could do too (the warning needs a factor 8 on the median)."""
    modes = tam.exact_modes(3)
    res = cu.update(tam.model, cu.ModalData(modes.shapes, modes.omega, dofs=modes.dofs), method="lstsq")
    assert unit_notes(res) == []


def test_the_dynamic_residual_gets_the_same_mode_checks(tam):
    modes = tam.exact_modes(3)
    hz_squared = cu.ModalData(modes.shapes, (modes.omega / (2 * np.pi)) ** 2, dofs=modes.dofs)
    res = cu.update(tam.model, hz_squared, method="dynamic-residual")
    assert sum("Hz squared" in note for note in res.warnings) == 1, res.warnings  # once, not once per check
    assert res.warnings == cu.methods.dynamic_residual(tam.model, hz_squared).warnings
    assert cu.update(tam.model, modes, method="dynamic-residual").warnings == ()
    twice = cu.ModalData(
        np.column_stack([modes.shapes, modes.shapes[:, 0]]), [*modes.eigenvalues, 40.0], dofs=modes.dofs
    )
    with pytest.raises(cu.DataError, match="modes 0 and 3 are nearly collinear"):
        cu.update(tam.model, twice, method="dynamic-residual")


@pytest.mark.parametrize("reduction", ["irs", "serep"])
@pytest.mark.parametrize("iterate", [False, True])
def test_no_unit_warning_through_the_other_reductions(tam, reduction, iterate):
    for m in (2, 3, 8):
        res = cu.update(tam.model, tam.exact_modes(m), reduction=reduction, iterate=iterate, method="lstsq")
        assert unit_notes(res) == []
