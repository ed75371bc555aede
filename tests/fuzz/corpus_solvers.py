"""Malformed inputs to cvxupdate.solvers: solve, resolve_bounds, the weights and bounds helpers."""

from __future__ import annotations

import numpy as np

import cvxupdate as cu
from tests.fuzz.mutations import (
    HUGE_INT,
    NAMES,
    NOMINAL,
    SYSTEM,
    TYPE_MUTATIONS,
    Case,
    Corpus,
    array_mutations,
    bound_mutations,
    matrix_mutations,
)


def cases(rng: np.random.Generator) -> list[Case]:
    corpus = Corpus()
    add = corpus.add

    bound_cases = bound_mutations(rng)
    # solve, update, bounds
    add("solve", "system", TYPE_MUTATIONS, cu.solve)
    add(
        "solve",
        "method",
        [("unknown", "qr"), ("none", None), ("number", 1), ("array", np.array(["normal"]))],
        lambda v: cu.solve(SYSTEM, v),
    )
    add(
        "solve",
        "solver_options",
        [
            ("list", [1]),
            ("string", "x"),
            ("unknown-key", {"foo": 1}),
            ("bad-type", {"tol_gap_abs": "x"}),
            ("unknown-solver", {"solver": "NOPE"}),
            # issue 18: values out of range are refused before the solver (not an OverflowError,
            # a KeyError or DGPError from cvxpy, or a NaN tolerance that Clarabel never meets)
            ("negative-tolerance", {"tol_feas": -1.0}),
            ("nan-tolerance", {"tol_gap_rel": np.nan}),
            ("negative-max-iter", {"max_iter": -1}),
            ("huge-max-iter", {"max_iter": 10**400}),
            ("posing-method", {"method": "bogus"}),
            ("posing-gp", {"gp": True}),
            ("string-flag", {"verbose": "no"}),
            ("bad-choice", {"direct_solve_method": "bogus"}),
        ],
        lambda v: cu.solve(SYSTEM, "cvxpy", solver_options=v),
        "solver_options|solver",
    )
    add(
        "solve",
        "solver_options",
        [("with-normal", {"tol_gap_abs": 1e-9})],
        lambda v: cu.solve(SYSTEM, "normal", solver_options=v),
    )
    # Issue 18, class 8: cvxpy's own keywords raised KeyError (method) or DGPError (gp) from cvxpy.
    add(
        "solve",
        "solver_options",
        [
            ("cvxpy-method", {"method": "bogus"}),
            ("cvxpy-gp", {"gp": True}),
            ("cvxpy-qcp", {"qcp": True}),
            ("cvxpy-backend", {"canon_backend": "bogus"}),
            ("cvxpy-grad", {"requires_grad": True}),
            ("verbose-word", {"verbose": "yes"}),
            ("bool-iterations", {"max_iter": True}),
            ("huge-iterations", {"max_iter": 10**400}),
            ("negative-iterations", {"max_iter": -1}),
            ("key-number", {1: 2}),
            ("solver-number", {"solver": 3}),
        ],
        lambda v: cu.solve(SYSTEM, "cvxpy", solver_options=v),
        "solver_options",
    )

    # issue 18, class 1: psd out of range (Clarabel panicked at 1e300) is refused before the solver
    add(
        "solve",
        "psd",
        [
            ("1e300", 1e300),
            ("huge-int", 10**400),
            ("inf", np.inf),
            ("nan", np.nan),
            ("negative", -1.0),
            ("string", "yes"),
            ("array", np.ones(2)),
        ],
        lambda v: cu.solve(SYSTEM, "cvxpy", psd=v),
        "psd",
    )
    add("resolve_bounds", "bounds", bound_cases[:6], lambda v: cu.resolve_bounds(v, NOMINAL), "bound")
    add(
        "resolve_bounds",
        "nominal",
        array_mutations(NOMINAL, rng, shape=False),
        lambda v: cu.resolve_bounds(None, v),
        "nominal",
    )
    add(
        "resolve_bounds",
        "names",
        [("number", 3.0), ("short", NAMES[:2]), ("object", object())],
        lambda v: cu.resolve_bounds(None, NOMINAL, v),
        "names",
    )

    for name in ("per_mode", "per_dof", "per_equation"):
        function = getattr(cu.weights, name)
        add(
            f"weights.{name}", "weights", [m for m in array_mutations(np.ones(2), rng, shape=False)], function, "weight"
        )
    sized = ("one-short", "one-long", "empty")  # any (q, q) size is a covariance until it meets a system
    add(
        "weights.covariance",
        "matrix",
        [m for m in matrix_mutations(np.eye(16), rng) if not m[0].endswith(sized)],
        cu.weights.covariance,
        "covariance",
    )

    for argument in ("noise", "tau"):
        add(
            "regularization.discrepancy",
            argument,
            [("huge-int", 10**400), ("nan", np.nan), ("zero", 0.0), ("bool", True), ("string", "1")],
            lambda v, argument=argument: cu.regularization.discrepancy(**{"noise": 0.01, argument: v}),
        )
    add(
        "bounds.relative",
        "fraction",
        [("nan", np.nan), ("negative", -0.5), ("string", "x")],
        cu.bounds.relative,
        "relative bound",
    )
    add("bounds.physical", "minimum", [("nan", np.nan), ("string", "x")], cu.bounds.physical, "minimum")

    # issue 18 class 5: integers no float holds (lam, psd, relative bounds, the discrepancy noise)
    huge = [("huge-int", HUGE_INT), ("-huge-int", -HUGE_INT)]
    add("solve", "lam", huge, lambda v: cu.solve(SYSTEM, regularization="tikhonov", lam=v))
    add("solve", "psd", huge, lambda v: cu.solve(SYSTEM, method="cvxpy", psd=v))
    add("bounds.relative", "below", huge, lambda v: cu.bounds.relative(below=v), "below")
    add("regularization.discrepancy", "noise", huge, cu.regularization.discrepancy)
    return corpus.cases
