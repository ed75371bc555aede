"""L1 damage localization with sign constraints (issue 5 target).

Set-up (also the README's): the box-girder space truss of
``examples/damage_localization.py`` with 4 bays (47 members, one group each,
EA = 1000, unit masses, both ends pinned; 36 free DOFs). Members 3, 8 and 36
lose 30, 20 and 40 % of EA. One mode of the damaged truss is measured at every
DOF, so q = 36 < p = 47 and plain least squares is underdetermined. Noise per
trial: 1 % (relative standard deviation) on the natural frequency and 0.1 % of
the mode's peak on every shape entry. The equations are whitened by the
covariance this noise implies (``cu.weights.measurement_noise``); lam is chosen
by GCV on the first trial and kept for all 100 seeded trials (the compiled
problem is re-solved).

At 1 % noise on the *shapes* the localization fails on this truss (the shape
noise enters r through K E, an error larger than the damage's signature):
``test_l1_shape_noise_limit`` records that too.
"""

import importlib.util

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.elements import Bar, assemble
from cvxupdate.model import Frame2D
from tests.helpers import EXAMPLES

SPEC = importlib.util.spec_from_file_location("damage_localization", EXAMPLES / "damage_localization.py")
damage_localization = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(damage_localization)

DAMAGED = np.array([3, 8, 36])
LOSS = (0.30, 0.20, 0.40)


@pytest.fixture(scope="module")
def truss():
    model = damage_localization.box_truss(4)
    theta = np.array(model.nominal)
    theta[DAMAGED] *= 1.0 - np.array(LOSS)
    return model, cu.normal_modes(model.with_nominal(theta), n_modes=1)


def noisy(clean, rng, shape_noise=0.001, frequency_noise=0.01):
    peaks = np.abs(clean.shapes).max(axis=0)
    shapes = clean.shapes + shape_noise * peaks * rng.standard_normal(clean.shapes.shape)
    omega = clean.omega * (1.0 + frequency_noise * rng.standard_normal(clean.n_modes))
    return cu.ModalData.from_omega(shapes, omega)


def localize(model, data, lam, shape_noise=0.001, frequency_noise=0.01):
    weights = cu.weights.measurement_noise(data, shapes=shape_noise, frequencies=frequency_noise)
    return cu.update(model, data, method="cvxpy", regularization="l1", lam=lam, sign="nonpositive", weights=weights)


def test_least_squares_is_underdetermined(truss):
    model, clean = truss
    assert clean.n_rows * clean.n_modes < model.n_groups
    with pytest.raises(cu.IdentifiabilityError):
        cu.update(model, clean)


def test_l1_finds_the_damaged_members_in_95_of_100_trials(truss):
    model, clean = truss
    rng = np.random.default_rng(2026)
    first = localize(model, noisy(clean, rng), "gcv")
    assert first.lam > 0 and "lam_curve" in first.details
    hits = int(damage_localization.found(first.s / model.nominal, DAMAGED))
    for _ in range(99):
        result = localize(model, noisy(clean, rng), first.lam)
        assert np.all(result.s <= 0)  # the sign constraint holds
        hits += damage_localization.found(result.s / model.nominal, DAMAGED)
    assert hits >= 95, f"damaged members found in {hits} of 100 trials"


def test_l1_exact_data_recovers_the_damage(truss):
    model, clean = truss
    result = localize(model, clean, 1e-4)
    np.testing.assert_allclose(result.s[DAMAGED] / model.nominal[DAMAGED], -np.array(LOSS), atol=0.02)
    others = np.setdiff1d(np.arange(model.n_groups), DAMAGED)
    assert np.abs(result.s[others] / model.nominal[others]).max() < 0.02


def test_l1_shape_noise_limit(truss):
    """1 % of the peak on the shapes: the L1 fit no longer localizes (q < p); recorded, not hidden."""
    model, clean = truss
    rng = np.random.default_rng(7)
    lam = localize(model, noisy(clean, rng, 0.01, 0.0), "gcv", 0.01, 0.0).lam
    hits = sum(
        damage_localization.found(
            localize(model, noisy(clean, rng, 0.01, 0.0), lam, 0.01, 0.0).s / model.nominal, DAMAGED
        )
        for _ in range(10)
    )
    assert hits <= 5


def test_l1_needs_cvxpy(truss):
    model, clean = truss
    with pytest.raises(cu.SolverError, match="l1"):
        cu.update(model, clean, method="normal", regularization="l1", lam=1.0)


def test_damage_localization_example_runs(tmp_path):
    import subprocess
    import sys

    script = EXAMPLES / "damage_localization.py"
    figure = tmp_path / "damage.png"
    args = [sys.executable, str(script), "--bays", "5", "--trials", "2", "--plot", str(figure)]
    done = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "IdentifiabilityError" in done.stdout and "largest reductions in" in done.stdout
    if "matplotlib is not installed" not in done.stdout:
        assert figure.stat().st_size > 10_000


def braced_frame(bays=4, storeys=8):
    """A plane frame of ``bays`` x ``storeys`` panels (4 m x 3 m), one diagonal brace (a bar) in each.

    Columns and beams (E = 2e11, A = 1e-2, I = 1e-4) are the fixed part; each brace is a group
    (EA = 4e8); 500 kg per node translation, 1 kg m^2 per rotation; the ground nodes are fixed.
    4 x 8 panels: 120 free DOFs, 32 brace groups.
    """
    columns = bays + 1
    points = [[4.0 * i, 3.0 * j] for j in range(storeys + 1) for i in range(columns)]

    def node(i, j):
        return j * columns + i

    elements, nominal = [], {}
    for j in range(storeys):
        for i in range(columns):
            elements.append(Frame2D(None, node(i, j), node(i, j + 1), area=1e-2, inertia=1e-4, scale=2e11))
        for i in range(bays):
            elements.append(Frame2D(None, node(i, j + 1), node(i + 1, j + 1), area=1e-2, inertia=1e-4, scale=2e11))
            ends = (node(i, j), node(i + 1, j + 1)) if (i + j) % 2 == 0 else (node(i + 1, j), node(i, j + 1))
            elements.append(Bar(f"brace{j}_{i}", *ends))
            nominal[f"brace{j}_{i}"] = 4e8
    masses = np.tile([500.0, 500.0, 1.0], len(points))
    return assemble(elements, masses=masses, nominal=nominal, coordinates=points, dofs_per_node=3,
                    constrained=range(3 * columns))  # fmt: skip


def test_l1_on_a_noisy_braced_frame_is_solved_at_looser_tolerances():
    """Issue 18, class 16: Clarabel failed ("Solver 'CLARABEL' failed") at the default 1e-11 tolerances.

    The 120-DOF braced frame, braces 5 and 20 at 60 %, two modes measured in x at 12 nodes (every
    second storey, columns 0, 2, 4), 1 % frequency and 3 % shape noise; L1 with lam by GCV. Of seeds
    0-49, 5 failed before the retry (0, 2, 33, 40, 44: Clarabel 0.11.1, cvxpy 1.9.4); with it all 50 are
    solved (0.1 s each), and Clarabel's own 1e-8 met every one of them.
    """
    model = braced_frame()
    assert (model.n_dof, model.n_groups) == (120, 32)
    truth = np.array(model.nominal)
    truth[[5, 20]] *= 0.6
    exact = cu.normal_modes(model.with_nominal(truth), n_modes=2)
    test = np.array([3 * (j * 5 + i - 5) for j in (2, 4, 6, 8) for i in (0, 2, 4)])
    retried = 0
    for seed in (0, 2, 33, 40, 44):
        rng = np.random.default_rng(seed)
        shapes = exact.shapes[test]
        shapes = shapes + 0.03 * np.abs(shapes).max(axis=0) * rng.standard_normal(shapes.shape)
        eigenvalues = exact.eigenvalues * (1 + 0.01 * rng.standard_normal(2)) ** 2
        data = cu.ModalData(shapes, eigenvalues, dofs=test)
        res = cu.update(model, data, method="cvxpy", regularization="l1")
        assert res.status == "optimal" and np.all(np.isfinite(res.theta))
        retried += "could not be met" in res.message
        assert "24 equations" in res.warnings[0]  # q = 24 < p = 32: class 17's note
    assert retried >= 1  # the seeds reproduce the failure of the defaults (the message says so)
