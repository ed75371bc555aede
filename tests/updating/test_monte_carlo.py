"""cu.monte_carlo: seeded noisy reruns, percentiles per group, and the bounded-realizability target."""

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.updating import _monte_carlo as mc_module
from cvxupdate.updating._monte_carlo import _SystemBuilder


def test_bounded_results_are_always_realizable(kabe):
    """Issue target: 500 seeded trials, Kabe's problem, 1 mode, 3 % shape noise, theta >= 0."""
    mc = cu.monte_carlo(
        kabe.model, kabe.exact_modes(1), noise=0.03, n=500, seed=0, method="cvxpy", bounds=cu.bounds.physical()
    )
    assert mc.failures == 0  # no solve ended in a status other than optimal
    assert mc.samples.shape == (500, 6)
    assert np.all(mc.samples >= 0) and mc.realizable == 1.0
    unbounded = cu.monte_carlo(kabe.model, kabe.exact_modes(1), noise=0.03, n=500, seed=0)
    assert unbounded.realizable < 0.9  # without bounds, many trials are not realizable


def test_seeded_and_percentiles(kabe):
    data = kabe.exact_modes(2)
    first = cu.monte_carlo(kabe.model, data, noise=(0.01, 0.005), n=40, seed=3)
    second = cu.monte_carlo(kabe.model, data, noise=(0.01, 0.005), n=40, seed=3)
    np.testing.assert_array_equal(first.samples, second.samples)
    np.testing.assert_allclose(first.percentiles, np.percentile(first.samples, [5, 50, 95], axis=0))
    assert np.all(first.percentiles[0] <= first.percentiles[2])
    np.testing.assert_allclose(first.percentile(50), first.percentiles[1])
    np.testing.assert_allclose(first.nominal.theta, kabe.exact_theta, rtol=1e-9)
    assert "k1" in repr(first)


def test_zero_noise_reproduces_the_nominal_update(kabe):
    mc = cu.monte_carlo(kabe.model, kabe.simulated, noise=0.0, n=5, seed=0, method="lstsq")
    np.testing.assert_allclose(mc.samples, np.tile(mc.nominal.theta, (5, 1)), rtol=1e-10)


def test_options_pass_through(tam):
    data = tam.exact_modes(3)
    mc = cu.monte_carlo(tam.model, data, noise=0.02, n=20, seed=1, regularization="tikhonov", lam="gcv")
    assert mc.failures == 0 and mc.nominal.lam > 0


def test_failures_are_counted_not_raised(tam):
    # 1 mode at 5 test DOFs: q = 5 < p = 6, every trial is not identifiable, but the nominal fit is checked first
    with pytest.raises(cu.IdentifiabilityError):
        cu.monte_carlo(tam.model, tam.exact_modes(1), noise=0.01, n=3, seed=0)


def test_fast_systems_equal_build_system(tam):
    data = tam.exact_modes(3)
    system = cu.build_system(tam.model, data)
    rebuilt = _SystemBuilder(system).build(data)
    np.testing.assert_allclose(rebuilt.matrix, system.matrix, rtol=1e-12, atol=1e-12 * np.abs(system.matrix).max())
    np.testing.assert_allclose(rebuilt.rhs, system.rhs, rtol=1e-12, atol=1e-12 * np.abs(system.rhs).max())


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"noise": -0.1}, cu.DataError),
        ({"noise": (0.1, 0.1, 0.1)}, cu.DataError),
        ({"noise": 0.1, "n": 0}, cu.DataError),
        ({"noise": 0.1, "levels": [50, 150]}, cu.DataError),
        ({"noise": 0.1, "seed": 1.5}, cu.DataError),
        ({"noise": 0.1, "iterations": 3}, cu.SolverError),
        ({"noise": 0.1, "method": "magic"}, cu.SolverError),
    ],
)
def test_bad_input(kabe, kwargs, error):
    with pytest.raises(error):
        cu.monte_carlo(kabe.model, kabe.simulated, **kwargs)


def test_no_progress_bar_off_a_terminal(kabe, capsys):
    cu.monte_carlo(kabe.model, kabe.simulated, noise=0.01, n=3, seed=0)
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""


def test_a_trial_whose_system_overflows_is_a_counted_failure(kabe):
    # L's entries stay finite at this noise but their column norms overflow: refused as build_system does;
    # with every trial failing, the run raises and quotes the failure instead of returning NaN percentiles
    with pytest.raises(cu.SolverError, match=r"every one of the 2 Monte Carlo trials failed.*overflowed"):
        cu.monte_carlo(kabe.model, kabe.exact_modes(1), noise=1e300, n=2, seed=0)


def test_the_nominal_update_carries_the_warnings_of_update(tam):
    modes = tam.exact_modes(2)
    hz_squared = cu.ModalData(modes.shapes, modes.frequencies_hz**2, dofs=modes.dofs)
    mc = cu.monte_carlo(tam.model, hz_squared, noise=0.0, n=1, seed=0)
    assert mc.nominal.warnings == cu.update(tam.model, hz_squared).warnings
    assert any("Hz squared" in note for note in mc.nominal.warnings)


def test_monte_carlo_raises_when_every_trial_fails(monkeypatch):
    """No NaN percentiles: a run in which no trial succeeds is an error that quotes the failures."""

    def always_fails(*args, **kwargs):
        raise cu.SolverError("synthetic failure")

    kabe = cu.problems.kabe_8dof()
    monkeypatch.setattr(mc_module, "solve_parameters", always_fails)
    with pytest.raises(cu.SolverError, match="every one of the 3 Monte Carlo trials failed; the first: synthetic"):
        mc_module.monte_carlo(kabe.model, kabe.simulated.select([0]), noise=0.01, n=3, seed=0)


@pytest.mark.parametrize("method", ["normal", "cvxpy"])
def test_an_executor_gives_the_serial_samples(kabe, method):
    from concurrent.futures import ThreadPoolExecutor

    options = {"bounds": (0, None)} if method == "cvxpy" else {}
    data = kabe.exact_modes(3)
    serial = cu.monte_carlo(kabe.model, data, noise=(0.03, 0.005), n=60, seed=5, method=method, **options)
    with ThreadPoolExecutor(2) as executor:
        parallel = cu.monte_carlo(
            kabe.model, data, noise=(0.03, 0.005), n=60, seed=5, method=method, executor=executor, **options
        )
    np.testing.assert_array_equal(parallel.samples, serial.samples)
    assert parallel.failures == serial.failures


def test_a_process_pool_gives_the_serial_samples(kabe):
    """The chunks pickle: the same samples from a process pool (two workers)."""
    from concurrent.futures import ProcessPoolExecutor

    data = kabe.exact_modes(2)
    serial = cu.monte_carlo(kabe.model, data, noise=(0.03, 0.005), n=30, seed=2)
    with ProcessPoolExecutor(2) as executor:
        parallel = cu.monte_carlo(kabe.model, data, noise=(0.03, 0.005), n=30, seed=2, executor=executor)
    np.testing.assert_array_equal(parallel.samples, serial.samples)


def test_a_bad_executor_is_refused(kabe):
    with pytest.raises(cu.OptionError, match="executor"):
        cu.monte_carlo(kabe.model, kabe.exact_modes(2), noise=0.01, n=3, executor="processes")


def test_reported_standard_errors_beside_the_spread(kabe):
    mc = cu.monte_carlo(kabe.model, kabe.exact_modes(8), noise=(0.001, 0.005), n=300, seed=0)
    assert mc.spread.shape == (6,) and mc.standard_errors.shape == (6,)
    # the sandwich covariance under the trials' own noise; at 0.1 % shape noise the fit is nearly linear
    # (at 1 % with 8 modes it is not: the spread is then 4-7x the first-order one on k1-k4)
    np.testing.assert_allclose(mc.standard_errors / mc.spread, 1.0, atol=0.15)
