"""Malformed inputs to cvxupdate.system: build_system, LinearSystem, check_identifiable, the plausibility checks."""

from __future__ import annotations

import numpy as np

import cvxupdate as cu
from tests.fuzz.mutations import (
    DATA,
    EIGENVALUES,
    GUYAN,
    KABE,
    NOMINAL,
    SHAPES,
    SYSTEM,
    TAM,
    TAM_DATA,
    TYPE_MUTATIONS,
    Case,
    Corpus,
    array_mutations,
    baseline_model,
)


def cases(rng: np.random.Generator) -> list[Case]:
    corpus = Corpus()
    add = corpus.add

    # the stacked system
    add("build_system", "model", TYPE_MUTATIONS, lambda v: cu.build_system(v, DATA))
    add(
        "build_system",
        "data",
        [
            *TYPE_MUTATIONS,
            ("system", SYSTEM),
            ("rows", cu.ModalData(SHAPES[:7], EIGENVALUES)),
            ("dofs-out-of-range", cu.ModalData(SHAPES[:2], EIGENVALUES, dofs=[0, 8])),
        ],
        lambda v: cu.build_system(KABE.model, v),
        "data|shapes|dofs",
    )
    add(
        "build_system",
        "reduction",
        [
            ("unknown", "gyuan"),
            ("number", 3),
            ("none", None),
            ("wrong-return", lambda model, dofs: None),
            ("other-dofs", cu.guyan(TAM.model, [1, 4, 5])),
        ],
        lambda v: cu.build_system(TAM.model, TAM_DATA, v),
        "reduction",
    )
    add(
        "build_system",
        "check",
        [("string", "no"), ("none", None), ("number", 1)],
        lambda v: cu.build_system(KABE.model, DATA, check=v),
    )
    fields = {"matrix": SYSTEM.matrix, "rhs": SYSTEM.rhs, "rows": SYSTEM.rows}
    for field, value in fields.items():
        add(
            "LinearSystem",
            field,
            array_mutations(value, rng),
            lambda v, field=field: cu.LinearSystem(
                **{**fields, field: v, "model": SYSTEM.model, "reduction": SYSTEM.reduction}
            ),
            "LinearSystem",
        )
    add(
        "LinearSystem",
        "model",
        TYPE_MUTATIONS,
        lambda v: cu.LinearSystem(**fields, model=v, reduction=SYSTEM.reduction),
        "model",
    )
    add(
        "LinearSystem",
        "reduction",
        [*TYPE_MUTATIONS, ("other", GUYAN)],
        lambda v: cu.LinearSystem(**fields, model=SYSTEM.model, reduction=v),
        "reduction",
    )
    add("LinearSystem.residual", "s", array_mutations(np.zeros(6), rng), SYSTEM.residual)
    add("check_identifiable", "system", TYPE_MUTATIONS, cu.check_identifiable)

    add(
        "build_system",
        "assembly",
        [("elements-without-element-data", "elements")],
        lambda v: cu.build_system(baseline_model(), DATA, assembly=v),
        "assembly",
    )

    # the plausibility checks themselves
    check_modes = cu.validation.check_modes
    add("validation.check_modes", "model", TYPE_MUTATIONS, lambda v: check_modes(v, TAM_DATA, GUYAN), "model")
    add("validation.check_modes", "data", TYPE_MUTATIONS, lambda v: check_modes(TAM.model, v, GUYAN), "data")
    add(
        "validation.check_modes",
        "reduction",
        [*TYPE_MUTATIONS[1:], ("none-and-no-shapes", None)],
        lambda v: check_modes(TAM.model, TAM_DATA, v),
        "reduction",
    )
    add(
        "validation.check_modes",
        "expanded",
        array_mutations(GUYAN.expand(TAM_DATA.shapes), rng),
        lambda v: check_modes(TAM.model, TAM_DATA, expanded=v),
        "expanded",
    )

    # issue 18 class 10: truthy strings are not flags
    truthy = [("string-no", "no"), ("string-yes", "yes"), ("number", 1)]
    add(
        "check_identifiable",
        "allow_rank_deficient",
        truthy,
        lambda v: cu.check_identifiable(SYSTEM, allow_rank_deficient=v),
    )
    add("build_system", "check", truthy, lambda v: cu.build_system(KABE.model, DATA, check=v))

    # the noise model, the Fisher information and the Cramer-Rao bound
    noise = cu.NoiseModel(frequency=0.005, shapes=0.03)
    not_noise = [(label, value) for label, value in TYPE_MUTATIONS if label != "number"]
    add("NoiseModel", "frequency", [*not_noise[1:], ("negative", -0.1), ("nan", np.nan)], lambda v: cu.NoiseModel(v))
    add(
        "NoiseModel",
        "shapes",
        array_mutations(np.full(8, 0.03), rng, shape=False),
        lambda v: cu.NoiseModel(frequency=0.005, shapes=v),
    )
    add("NoiseModel", "shape_units", [("unknown", "percent"), ("none", None)], lambda v: cu.NoiseModel(0.01, 0.01, v))
    add(
        "NoiseModel",
        "eigenvalue_covariance",
        [("asymmetric", [[1.0, 2.0], [0.0, 1.0]]), ("indefinite", [[1.0, 0.0], [0.0, -1.0]]), ("vector", [1.0])],
        lambda v: cu.NoiseModel(eigenvalue_covariance=v),
        "eigenvalue_covariance",
    )
    add(
        "NoiseModel",
        "shape_covariance",
        [("2-D", np.eye(8)), ("indefinite", -np.eye(8)[None])],
        lambda v: cu.NoiseModel(shape_covariance=v),
        "shape_covariance",
    )
    for entry, function in (("crlb", cu.crlb), ("fisher_information", cu.fisher_information)):
        add(entry, "model", TYPE_MUTATIONS, lambda v, f=function: f(v, DATA, noise))
        add(entry, "data", TYPE_MUTATIONS, lambda v, f=function: f(KABE.model, v, noise))
        add(entry, "noise", not_noise, lambda v, f=function: f(KABE.model, DATA, v))
        add(entry, "theta", array_mutations(NOMINAL, rng), lambda v, f=function: f(KABE.model, DATA, noise, theta=v))
    return corpus.cases
