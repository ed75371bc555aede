"""Malformed inputs to cvxupdate.updating.

update with every option, identifiability, monte_carlo, and inputs that are wrong together.
"""

from __future__ import annotations

import numpy as np

import cvxupdate as cu
from cvxupdate.elements import Spring, assemble
from tests.fuzz.mutations import (
    DATA,
    EIGENVALUES,
    GROUPS,
    HUGE_INT,
    ITERATION,
    KABE,
    MASS,
    NOMINAL,
    SHAPES,
    TAM,
    TAM_DATA,
    TYPE_MUTATIONS,
    Case,
    Corpus,
    array_mutations,
    bound_mutations,
)


def cases(rng: np.random.Generator) -> list[Case]:
    corpus = Corpus()
    add = corpus.add

    add("update", "model", TYPE_MUTATIONS, lambda v: cu.update(v, DATA))
    add("update", "data", TYPE_MUTATIONS, lambda v: cu.update(KABE.model, v))
    twice = np.column_stack([SHAPES, -2.0 * SHAPES[:, 0]])
    add(
        "update",
        "data",
        [("same-mode-twice", cu.ModalData(twice, [*EIGENVALUES, EIGENVALUES[0]]))],
        lambda v: cu.update(KABE.model, v),
        "collinear",
    )
    add("update", "method", [("unknown", "qr"), ("none", None)], lambda v: cu.update(KABE.model, DATA, method=v))
    add(
        "update",
        "reduction",
        [("unknown", "gyuan"), ("number", 3)],
        lambda v: cu.update(TAM.model, TAM_DATA, reduction=v),
    )
    bound_cases = bound_mutations(rng)
    add("update", "bounds", bound_cases, lambda v: cu.update(KABE.model, DATA, method="cvxpy", bounds=v), "bound")
    add("update", "bounds", [("with-normal", (0.0, None))], lambda v: cu.update(KABE.model, DATA, bounds=v), "bounds")

    reduction_specs = [
        ("unknown", "gyuan"),
        ("pair-no-mapping", ("serep", 3)),
        ("pair-unknown", ("foo", {})),
        ("triple", ("serep", {}, 1)),
        ("sets-theta", ("serep", {"theta": NOMINAL})),
        ("bad-option", ("serep", {"n_modes": 0})),
        ("unknown-option", ("irs", {"foo": 1})),
    ]
    add(
        "update",
        "reduction",
        reduction_specs,
        lambda v: cu.update(TAM.model, TAM_DATA, reduction=v),
        "reduction|n_modes|foo|option",
    )
    add("identifiability", "model", TYPE_MUTATIONS, lambda v: cu.identifiability(v, DATA), "model")
    add("identifiability", "data", TYPE_MUTATIONS, lambda v: cu.identifiability(KABE.model, v), "data")
    add(
        "identifiability",
        "reduction",
        reduction_specs,
        lambda v: cu.identifiability(TAM.model, TAM_DATA, v),
        "reduction|n_modes|foo|option",
    )
    add(
        "identifiability",
        "method",
        [("unknown", "newton"), ("number", 1)],
        lambda v: cu.identifiability(KABE.model, DATA, method=v),
        "method",
    )
    add(
        "identifiability",
        "theta",
        array_mutations(NOMINAL, rng),
        lambda v: cu.identifiability(KABE.model, DATA, method="dynamic-residual", theta=v),
        "theta",
    )

    add(
        "update",
        "iterate",
        [("string", "yes"), ("number", 1), ("none", None)],
        lambda v: cu.update(TAM.model, TAM_DATA, iterate=v),
        "iterate",
    )
    add("update", "tol", ITERATION, lambda v: cu.update(TAM.model, TAM_DATA, iterate=True, tol=v), "tol")
    add(
        "update",
        "max_iter",
        [*ITERATION, ("zero", 0)],
        lambda v: cu.update(TAM.model, TAM_DATA, iterate=True, max_iter=v),
        "max_iter",
    )
    add(
        "update",
        "dynamic-residual",
        [("iterate", {"iterate": True}), ("solver_options", {"solver_options": {"max_iter": 3}})],
        lambda v: cu.update(TAM.model, TAM_DATA, method="dynamic-residual", **v),
        "iterate|solver_options",
    )

    add(
        "update",
        "reduction-dynamic",
        [
            ("cvxpy", {"method": "cvxpy"}),
            ("iterate", {"iterate": True}),
            ("tikhonov", {"regularization": "tikhonov", "lam": 1.0}),
            ("assembly", {"assembly": "adjoint"}),
            ("tol", {"tol": -1.0}),
            ("bounds", {"bounds": (2000.0, 1000.0)}),
        ],
        lambda v: cu.update(TAM.model, TAM_DATA, reduction="dynamic", **v),
        "dynamic|tol|bound",
    )

    add(
        "monte_carlo",
        "noise",
        [("nan", np.nan), ("negative", -0.1), ("string", "x"), ("triple", (0.1, 0.1, 0.1))],
        lambda v: cu.monte_carlo(KABE.model, DATA, noise=v, n=2, seed=0),
        "noise",
    )
    add(
        "monte_carlo",
        "n",
        [("zero", 0), ("fraction", 2.5), ("string", "2"), ("bool", True)],
        lambda v: cu.monte_carlo(KABE.model, DATA, noise=0.01, n=v, seed=0),
        "n",
    )
    add(
        "monte_carlo",
        "levels",
        [("above-100", [50.0, 150.0]), ("nan", [np.nan]), ("string", "x")],
        lambda v: cu.monte_carlo(KABE.model, DATA, noise=0.01, n=2, seed=0, levels=v),
        "levels",
    )
    add(
        "monte_carlo",
        "seed",
        [("string", "x"), ("negative", -1), ("fraction", 0.5)],
        lambda v: cu.monte_carlo(KABE.model, DATA, noise=0.01, n=2, seed=v),
        "seed",
    )

    # convex variants (issue 5): weights, regularization, lam, sign, psd, relative bounds
    add(
        "update",
        "weights",
        [
            ("string", "x"),
            ("short-per-mode", cu.weights.per_mode([1.0])),
            ("short-per-dof", cu.weights.per_dof(np.ones(3))),
            ("array", np.ones(3)),
        ],
        lambda v: cu.update(KABE.model, DATA, weights=v),
        "weight",
    )

    add(
        "update",
        "regularization",
        [("unknown", "ridge"), ("number", 1)],
        lambda v: cu.update(KABE.model, DATA, method="cvxpy", regularization=v, lam=1.0),
        "regularization",
    )
    add(
        "update",
        "lam",
        [("nan", np.nan), ("negative", -1.0), ("unknown-rule", "aic"), ("array", np.ones(2)), ("huge-int", 10**400)],
        lambda v: cu.update(KABE.model, DATA, method="cvxpy", regularization="tikhonov", lam=v),
        "lam",
    )
    add(
        "update",
        "sign",
        [("unknown", "up"), ("number", 1)],
        lambda v: cu.update(KABE.model, DATA, method="cvxpy", sign=v),
        "sign",
    )
    add(
        "update",
        "psd",
        [("string", "yes"), ("nan", np.nan), ("negative", -1.0)],
        lambda v: cu.update(KABE.model, DATA, method="cvxpy", psd=v),
        "psd",
    )
    # issue 18, class 1: an eps far beyond the stiffness made Clarabel panic (a BaseException)
    add(
        "update",
        "psd",
        [("1e300", 1e300), ("1e12-times-K", 1e12 * float(abs(KABE.model.stiffness()).max())), ("huge-int", 10**400)],
        lambda v: cu.update(KABE.model, KABE.simulated.select([0]), method="cvxpy", psd=v),
        "psd",
    )
    # issue 18, class 9: weights that remove equations leave groups unidentified, on every path
    one_mode = KABE.simulated.select([0])
    removing = np.zeros(8)
    removing[:3] = 1.0
    tiny = np.r_[np.ones(3), np.full(13, 1e-40)]
    tiny_per_dof = cu.weights.per_dof([*np.ones(2), *np.full(6, 1e-40)])
    for method in ("normal", "lstsq", "cvxpy"):
        add(
            "update",
            "weights",
            [(f"{method}-zeros-remove-equations", removing)],
            lambda v, method=method: cu.update(KABE.model, one_mode, method=method, weights=v),
            "weight",
        )
        add(
            "update",
            "weights",
            [
                (f"{method}-tiny-weights", tiny),
                (f"{method}-tiny-per-dof", tiny_per_dof),
            ],
            lambda v, method=method: cu.update(KABE.model, DATA, method=method, weights=v),
            "weight",
        )

    add(
        "update",
        "assembly",
        [("unknown", "rows"), ("number", 1), ("adjoint-with-all-dofs", "adjoint")],
        lambda v: cu.update(KABE.model, DATA, assembly=v),
        "assembly",
    )
    add(
        "update",
        "backend",
        [("unknown", "mumps"), ("number", 1)],
        lambda v: cu.update(TAM.model, TAM_DATA, backend=v),
        "backend",
    )

    # inputs that are well-formed one by one but wrong together (the rest of the list)
    floating = assemble([Spring("k", 0), Spring("k", 0, 1), Spring("c", 2, 3)], np.ones(4), {"k": 1.0, "c": 1.0})
    doubled = cu.ParameterizedModel(MASS, [*GROUPS, GROUPS[0]], [*NOMINAL, 1.0])
    semantic = [
        ("q-below-p", lambda: cu.update(TAM.model, TAM.exact_modes(1)), "Eq. (21)"),
        ("rank-deficient", lambda: cu.update(doubled, DATA), "rank"),
        ("singular-K_dd", lambda: cu.update(floating, cu.ModalData(np.eye(2), [1.0, 2.0], dofs=[0, 1])), "DOFs [2, 3]"),
        (
            "solver-limit",
            lambda: cu.update(
                KABE.model, KABE.simulated, method="cvxpy", bounds=(0, None), solver_options={"max_iter": 1}
            ),
            "status",
        ),
    ]
    corpus.cases += [Case("update", "together", label, call, names) for label, call, names in semantic]

    # issue 18 class 5: integers no float holds, for every scalar option (the one check, real_scalar)
    huge = [("huge-int", HUGE_INT), ("-huge-int", -HUGE_INT)]
    add("update", "tol", huge, lambda v: cu.update(KABE.model, DATA, tol=v))
    add("update", "max_iter", huge, lambda v: cu.update(KABE.model, DATA, iterate=True, max_iter=v))
    add("update", "lam", huge, lambda v: cu.update(KABE.model, DATA, regularization="tikhonov", lam=v))
    add("update", "psd", huge, lambda v: cu.update(KABE.model, DATA, method="cvxpy", psd=v))
    add(
        "update",
        "bounds",
        [("huge-int", (0.0, HUGE_INT))],
        lambda v: cu.update(KABE.model, DATA, method="cvxpy", bounds=v),
        "bound",
    )
    add("monte_carlo", "noise", huge, lambda v: cu.monte_carlo(KABE.model, DATA, noise=v, n=2))
    add(
        "monte_carlo",
        "n",
        [("huge-int", HUGE_INT), ("int64-overflow", 2**63 + 5)],
        lambda v: cu.monte_carlo(KABE.model, DATA, noise=0.01, n=v),
    )
    # class 10: truthy strings are not flags
    truthy = [("string-no", "no"), ("string-yes", "yes"), ("number", 1)]
    add("update", "iterate", truthy, lambda v: cu.update(KABE.model, DATA, iterate=v))
    add("monte_carlo", "progress", truthy, lambda v: cu.monte_carlo(KABE.model, DATA, noise=0.01, n=2, progress=v))
    return corpus.cases
