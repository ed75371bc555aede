"""Malformed inputs to cvxupdate.correlation.

MAC, scale factor, orthogonality, pairing, frequencies, consistency, strain energy.
"""

from __future__ import annotations

import numpy as np

import cvxupdate as cu
from tests.fuzz.mutations import (
    DATA,
    HUGE_INT,
    KABE,
    MASS,
    NOMINAL,
    SHAPES,
    TYPE_MUTATIONS,
    Case,
    Corpus,
    StringFrame,
    array_mutations,
    matrix_mutations,
    object_strings,
)


def cases(rng: np.random.Generator) -> list[Case]:
    corpus = Corpus()
    add = corpus.add

    # correlation (issue 3)
    def real_or_complex(value):  # complex modes are valid for the MAC and the modal scale factor
        return [m for m in array_mutations(value, rng, shape=False) if not m[0].startswith("complex")]

    for name, first, second in (("mac", "phi_a", "phi_b"), ("modal_scale_factor", "phi_ref", "phi")):
        function = getattr(cu, name)
        add(name, first, real_or_complex(SHAPES), lambda v, f=function: f(v, SHAPES))
        add(name, second, real_or_complex(SHAPES), lambda v, f=function: f(SHAPES, v))
        add(
            name,
            "rows",
            [("one-short", SHAPES[:-1]), ("zero-mode", np.zeros((8, 1)))],
            lambda v, f=function: f(SHAPES, v),
            "rows|zero|shape",
        )
    for name in ("mass_normalize", "orthogonality", "orthogonalize"):
        function = getattr(cu, name)
        add(name, "shapes", array_mutations(SHAPES, rng, shape=False), lambda v, f=function: f(v, MASS), "shapes")
        add(name, "mass", matrix_mutations(MASS, rng), lambda v, f=function: f(SHAPES, v), "mass")
    add(
        "orthogonalize",
        "method",
        [("unknown", "qr"), ("none", None)],
        lambda v: cu.orthogonalize(SHAPES, MASS, v),
        "method",
    )
    add("pair_modes", "measured", real_or_complex(SHAPES), lambda v: cu.pair_modes(v, SHAPES), "measured")
    add(
        "pair_modes",
        "threshold",
        [("nan", np.nan), ("string", "x"), ("above-one", 2.0)],
        lambda v: cu.pair_modes(SHAPES, SHAPES, threshold=v),
        "threshold",
    )
    add("compare_frequencies", "model", TYPE_MUTATIONS, lambda v: cu.compare_frequencies(v, DATA), "model")
    add("compare_frequencies", "data", TYPE_MUTATIONS, lambda v: cu.compare_frequencies(KABE.model, v), "data|modes")
    add(
        "compare_frequencies",
        "theta",
        array_mutations(NOMINAL, rng),
        lambda v: cu.compare_frequencies(KABE.model, DATA, theta=v),
        "theta",
    )

    add("consistency", "model", TYPE_MUTATIONS, lambda v: cu.consistency(v, KABE.model.stiffness()), "model")
    add(
        "consistency",
        "stiffness",
        matrix_mutations(KABE.model.stiffness().toarray(), rng),
        lambda v: cu.consistency(KABE.model, v),
        "stiffness",
    )
    add("strain_energy_distribution", "model", TYPE_MUTATIONS, cu.strain_energy_distribution, "model")
    add(
        "strain_energy_distribution",
        "theta",
        array_mutations(NOMINAL, rng),
        lambda v: cu.strain_energy_distribution(KABE.model, v),
        "theta",
    )
    add(
        "strain_energy_distribution",
        "n_modes",
        [("zero", 0), ("too-many", 9), ("fraction", 1.5)],
        lambda v: cu.strain_energy_distribution(KABE.model, n_modes=v),
        "n_modes",
    )

    # issue 18 class 4: object arrays of strings are refused, never parsed
    add(
        "mac",
        "phi_a",
        [("object-strings", object_strings(SHAPES)), ("string-frame", StringFrame(SHAPES))],
        lambda v: cu.mac(v, SHAPES),
    )
    # class 10: True is not a MAC threshold of 1.0; class 5: 10**400 is no threshold or limit
    add(
        "pair_modes",
        "threshold",
        [("bool", True), ("huge-int", HUGE_INT), ("string", "0.7")],
        lambda v: cu.pair_modes(DATA, DATA, threshold=v),
    )
    add(
        "orthogonality",
        "limit",
        [("huge-int", HUGE_INT), ("bool", True)],
        lambda v: cu.orthogonality(SHAPES, MASS, limit=v),
    )
    # class 12: the mass checks of ParameterizedModel (negative or indefinite masses)
    negative = np.diag(MASS).copy()
    negative[3] = -negative[3]
    indefinite = [[1.0, 2.0], [2.0, 1.0]]
    for name, call in (
        ("orthogonality", cu.orthogonality),
        ("mass_normalize", cu.mass_normalize),
        ("orthogonalize", cu.orthogonalize),
    ):
        add(name, "mass", [("negative", np.diag(negative))], lambda v, call=call: call(SHAPES, v), "mass")
        add(name, "mass", [("indefinite", indefinite)], lambda v, call=call: call(np.eye(2), v), "mass")
    return corpus.cases
