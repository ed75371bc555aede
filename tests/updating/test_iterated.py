"""Iterated test-analysis models: update(..., iterate=True) rebuilds the reduction from the corrected stiffness."""

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.updating import _update as update_module
from cvxupdate.updating.iterated import IterationRecord, iterate_reduction


def test_iterated_serep_recovers_the_exact_springs_problem_2(tam):
    """The issue's target: test DOFs 2, 5, 6, 7, 8, exact modes 1 and 2, exact springs to 1e-8 relative."""
    res = cu.update(tam.model, tam.exact_modes(2), reduction="serep", iterate=True)
    np.testing.assert_allclose(res.theta, tam.exact_theta, rtol=1e-8)
    assert res.converged and res.status == "optimal" and res.method == "normal"
    assert res.details["reduction"] == "serep" and res.details["iterations"] == len(res.history) <= 20
    assert all(isinstance(record, IterationRecord) for record in res.history)
    assert [record.iteration for record in res.history] == list(range(1, len(res.history) + 1))
    assert res.history[-1].relative_change <= 1e-10
    # the first fit is the one-shot SEREP fit, through the analytical model's modes
    one_shot = cu.update(tam.model, tam.exact_modes(2), reduction="serep")
    np.testing.assert_array_equal(res.history[0].theta, one_shot.theta)
    assert np.abs(one_shot.theta / tam.exact_theta - 1).max() > 0.05  # one shot is not enough
    # s stays relative to the analytical values, and the last system is the SEREP of the corrected model
    np.testing.assert_allclose(res.s, res.theta - tam.model.nominal)
    assert res.system.reduction.kind == "serep"
    assert res.residual_norm <= 1e-8 * np.linalg.norm(res.system.rhs)


@pytest.mark.parametrize("name", ["guyan", "irs"])
def test_iterated_guyan_and_irs_settle_at_a_fixed_point(tam, name):
    """They converge, but to the parameters their own (static or first-order) TAM prefers: a fixed point, not exact."""
    data = tam.exact_modes(2)
    res = cu.update(tam.model, data, reduction=name, iterate=True)
    assert res.converged
    again = cu.update(tam.model, data, reduction=getattr(cu, name)(res.model, tam.test_dofs))
    np.testing.assert_allclose(again.theta, res.theta, rtol=1e-9)
    error = np.abs(res.theta / tam.exact_theta - 1).max()
    assert error > 1e-6  # the reduction error is still there
    if name == "irs":
        assert error < 1e-3


def test_one_shot_guyan_is_unchanged_by_default(tam):
    data = tam.exact_modes(2)
    default = cu.update(tam.model, data)
    explicit = cu.update(tam.model, data, reduction="guyan", iterate=False)
    np.testing.assert_array_equal(default.theta, explicit.theta)
    assert default.history == () and default.converged is None


def test_iterate_with_options_callables_bounds_and_cvxpy(tam):
    data = tam.exact_modes(2)
    with_options = cu.update(tam.model, data, reduction=("serep", {"n_modes": 4}), iterate=True)
    with_callable = cu.update(tam.model, data, reduction=lambda m, d: cu.serep(m, d, n_modes=4), iterate=True)
    np.testing.assert_array_equal(with_options.theta, with_callable.theta)
    np.testing.assert_allclose(with_options.theta, tam.exact_theta, rtol=1e-8)
    bounded = cu.update(tam.model, data, reduction="serep", iterate=True, method="cvxpy", bounds=(0, None))
    np.testing.assert_allclose(bounded.theta, tam.exact_theta, rtol=1e-7)
    assert bounded.converged and bounded.method == "cvxpy"


def test_all_dofs_measured_needs_one_fit(kabe):
    res = cu.update(kabe.model, kabe.simulated, reduction="serep", iterate=True)
    assert res.converged and len(res.history) == 1 and res.details["reduction"] == "none"
    assert "no reduction to iterate" in res.message and "none TAM" not in res.message
    np.testing.assert_array_equal(res.theta, cu.update(kabe.model, kabe.simulated).theta)


def test_max_iter_reached_is_reported_not_hidden(tam):
    res = cu.update(tam.model, tam.exact_modes(2), reduction="serep", iterate=True, max_iter=2)
    assert res.status == "max_iter" and res.converged is False and len(res.history) == 2
    assert "did not settle" in res.warnings[-1] and "res.history" in res.warnings[-1]


def test_bad_iteration_arguments(tam):
    data = tam.exact_modes(2)
    with pytest.raises(cu.DataError, match="not a ready Reduction"):
        cu.update(tam.model, data, reduction=cu.serep(tam.model, tam.test_dofs), iterate=True)
    with pytest.raises(cu.SolverError, match="iterate must be True or False"):
        cu.update(tam.model, data, iterate="yes")
    with pytest.raises(cu.SolverError, match="tol"):
        cu.update(tam.model, data, iterate=True, tol=-1.0)
    with pytest.raises(cu.SolverError, match="max_iter"):
        cu.update(tam.model, data, iterate=True, max_iter=0)
    with pytest.raises(cu.SolverError, match="unknown method 'qr'"):
        cu.update(tam.model, data, iterate=True, method="qr")


def test_paper_report_sets_the_three_problem_2_paths_side_by_side(capsys):
    from cvxupdate.app import main
    from cvxupdate.paper.incomplete import PATHS, format_incomplete, incomplete_comparison

    paths = incomplete_comparison()
    by_label = {path.label: path for path in paths}
    assert [path.label for path in paths[: len(PATHS)]] == [label for label, _ in PATHS]
    # one-shot Guyan keeps the reduction error the paper reports (Table 10: up to about 10 %)
    assert 0.05 < by_label["Guyan, one shot (paper)"].error < 0.12
    assert by_label["SEREP, iterated"].error < 1e-8 and by_label["dynamic residual"].error < 1e-8
    assert (
        by_label["IRS, iterated"].error < by_label["Guyan, iterated"].error < by_label["Guyan, one shot (paper)"].error
    )
    text = format_incomplete(paths)
    assert "SEREP, iterated" in text and "dynamic residual" in text
    assert main(["paper", "--summary"]) == 0
    assert "Incomplete test DOFs: Problem 2" in capsys.readouterr().out


def test_a_rebuild_that_fails_names_the_iteration(tam):
    """From a far start the unbounded SEREP fit drives springs negative; the next SEREP has no modes to use.

    Without a fallback the iteration raises, naming the iteration; update() falls back to the exact path
    (issue 15: an iterated TAM must not die at an intermediate theta) and says why in its warnings.
    """
    far = tam.model.with_nominal([5.0, 100.0, 5.0, 5.0, 100.0, 100.0])
    data = tam.exact_modes(2)

    def fit(reduction):
        return cu.solve(cu.build_system(far, data, reduction), "normal")

    with pytest.raises(cu.ReductionError, match=r"iteration 2: the reduction cannot be rebuilt .*bound theta"):
        iterate_reduction(fit, far, data, "serep")
    res = cu.update(far, data, reduction="serep", iterate=True)
    assert res.method == "dynamic-condensation"
    assert any(
        "iteration 2: the reduction cannot be rebuilt" in w and "fell back to the exact path" in w for w in res.warnings
    )
    exact = cu.update(far, data, reduction="dynamic")
    np.testing.assert_allclose(res.theta, exact.theta, rtol=1e-12)
    np.testing.assert_allclose(res.theta, [50, 40, 60, 20, 30, 10], rtol=1e-8)  # Table 10's exact springs


def test_the_fallback_is_not_taken_when_the_exact_path_cannot_honour_the_options(tam):
    far = tam.model.with_nominal([5.0, 100.0, 5.0, 5.0, 100.0, 100.0])
    with pytest.raises(cu.ReductionError, match=r"iteration 2: the reduction cannot be rebuilt"):
        cu.update(
            far,
            tam.exact_modes(2),
            reduction="serep",
            iterate=True,
            method="lstsq",
            regularization="tikhonov",
            lam=1e-12,
        )


def test_a_rebuilt_tam_that_loses_a_group_falls_back_to_the_exact_path(tam):
    """A fit through a TAM rebuilt at an intermediate theta that no longer determines every group (iterated IRS
    on the 9,600-DOF benchmark truss at p = 100 lost a batten group at its twelfth fit, benchmarks/bench_tams.py)
    falls back to the exact path and says why; the same failure at the first fit is the data's, and raises."""
    data = tam.exact_modes(2)
    calls = []

    def fit(reduction, fail_at):
        calls.append(reduction.kind)
        if len(calls) == fail_at:
            raise cu.IdentifiabilityError("groups ['k6'] do not act on the measured modes at the test DOFs")
        return cu.solve(cu.build_system(tam.model, data, reduction), "normal")

    exact = cu.update(tam.model, data, reduction="dynamic")
    res = iterate_reduction(lambda r: fit(r, 2), tam.model, data, "irs", fallback=lambda: exact)
    assert res.method == "dynamic-condensation" and len(calls) == 2
    assert any("iteration 2: the irs TAM rebuilt" in w and "fell back to the exact path" in w for w in res.warnings)
    calls.clear()
    with pytest.raises(cu.IdentifiabilityError, match="k6"):
        iterate_reduction(lambda r: fit(r, 1), tam.model, data, "irs", fallback=lambda: exact)
    calls.clear()
    with pytest.raises(cu.IdentifiabilityError, match="k6"):
        iterate_reduction(lambda r: fit(r, 2), tam.model, data, "irs")


def test_update_falls_back_where_a_later_fit_loses_a_group_and_raises_where_it_may_not(tam, monkeypatch):
    """Through ``cu.update``: a later fit that no longer determines every group hands over to the exact path
    (the exact springs, the reason in the warnings); with options the exact path cannot honour the error is
    raised instead."""
    solve_system, calls = update_module.solve_system, []

    def second_fit_loses_k6(system, options):
        calls.append(1)
        if len(calls) == 2:
            raise cu.IdentifiabilityError("groups ['k6'] do not act on the measured modes at the test DOFs")
        return solve_system(system, options)

    monkeypatch.setattr(update_module, "solve_system", second_fit_loses_k6)
    data = tam.exact_modes(2)
    res = cu.update(tam.model, data, reduction="irs", iterate=True)
    assert res.method == "dynamic-condensation"
    assert any("iteration 2: the irs TAM rebuilt" in w and "the iteration lost it" in w for w in res.warnings)
    np.testing.assert_allclose(res.theta, [50, 40, 60, 20, 30, 10], rtol=1e-8)  # Table 10's exact springs
    calls.clear()
    with pytest.raises(cu.IdentifiabilityError, match="k6"):
        cu.update(tam.model, data, reduction="irs", iterate=True, method="lstsq", regularization="tikhonov", lam=1e-12)
