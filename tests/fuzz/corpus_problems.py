"""Malformed inputs to cvxupdate.problems: the model generators."""

from __future__ import annotations

import numpy as np

import cvxupdate as cu
from tests.fuzz.mutations import (
    Case,
    Corpus,
)


def cases(rng: np.random.Generator) -> list[Case]:
    corpus = Corpus()
    add = corpus.add

    sizes = [("zero", 0), ("negative", -1), ("fraction", 1.5), ("string", "2"), ("bool", True), ("none", None)]
    add("problems.space_truss", "bays", sizes, cu.problems.space_truss, "bays")
    add("problems.space_truss", "groups", sizes, lambda v: cu.problems.space_truss(2, groups=v), "groups")
    add(
        "problems.space_truss",
        "bay_length",
        [("nan", np.nan), ("negative", -1.0), ("string", "x")],
        lambda v: cu.problems.space_truss(2, bay_length=v),
        "bay_length",
    )
    add("problems.plate_lattice", "nx", sizes, cu.problems.plate_lattice, "nx")
    add("problems.plate_lattice", "groups", sizes, lambda v: cu.problems.plate_lattice(3, groups=v), "groups")
    return corpus.cases
