"""Malformed inputs to cvxupdate.correlation.

MAC, scale factor, orthogonality, pairing, frequencies, consistency, strain energy.
"""

from __future__ import annotations

import numpy as np

import cvxupdate as cu
from tests.fuzz.mutations import (
    DATA,
    KABE,
    MASS,
    NOMINAL,
    SHAPES,
    TYPE_MUTATIONS,
    Case,
    Corpus,
    array_mutations,
    matrix_mutations,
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
    return corpus.cases
