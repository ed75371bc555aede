"""The fuzz corpus's parts: the valid baseline every case mutates, the mutations, and the case collector.

The corpus itself is one module a stage (``corpus_<stage>.py``, each a ``cases(rng)``);
``test_corpus.py`` runs it and says what every case must do.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any, NamedTuple

import numpy as np
import scipy.sparse as sp

import cvxupdate as cu
from tests.helpers import SPARSE_FORMATS

RNG_SEED = 20261214


class Case(NamedTuple):
    entry: str
    argument: str
    label: str
    call: Callable[[], Any]
    names: str  # a word the message must contain (usually the argument's name); "a|b": one of them


# ---- a valid baseline: the paper's Problem 1 (all DOFs) and Problem 2 (Guyan, 5 test DOFs) ----

KABE = cu.problems.kabe_8dof()
TAM = cu.problems.kabe_tam()
MASS = KABE.model.mass.toarray()
GROUPS = [g.toarray() for g in KABE.model.groups]
NOMINAL = np.array(KABE.model.nominal)
NAMES = list(KABE.model.names)
DATA = KABE.exact_modes(2)
SHAPES = np.array(DATA.shapes)
EIGENVALUES = np.array(DATA.eigenvalues)
TAM_DATA = TAM.exact_modes(3)
TEST_DOFS = np.array(TAM.test_dofs)
SYSTEM = cu.build_system(KABE.model, DATA)
GUYAN = cu.guyan(TAM.model, TEST_DOFS)


def _nan_like(value: np.ndarray, fill: float, rng: np.random.Generator) -> np.ndarray:
    bad = np.array(value, dtype=np.float64)
    bad[tuple(rng.integers(0, n) for n in bad.shape)] = fill
    return bad


def array_mutations(value: np.ndarray, rng: np.random.Generator, *, shape: bool = True) -> Iterator[tuple[str, Any]]:
    """Malformed versions of a valid array argument; each one invalid whatever the context."""
    value = np.asarray(value, dtype=np.float64)
    yield "nan", _nan_like(value, np.nan, rng)
    yield "inf", _nan_like(value, np.inf, rng)
    yield "-inf", _nan_like(value, -np.inf, rng)
    complex_value = value.astype(np.complex128)
    complex_value.flat[int(rng.integers(0, value.size))] += 1j
    yield "complex", complex_value
    yield "complex-list", complex_value.tolist()
    yield "bool", value != 0
    yield "number-strings", value.astype(str)
    yield "string", "abc"
    yield "object", object()
    yield "dict", {"a": 1.0}
    yield "ragged", [[1.0], [1.0, 2.0]]
    yield "object-with-none", np.array([*value.ravel()[:-1].tolist(), None], dtype=object)
    yield "4-D", value.reshape((1, 1, *value.shape, 1))[..., None]
    if shape:
        yield "empty", np.empty((0,) * value.ndim)
        yield "one-short", value[tuple(slice(0, n - 1) for n in value.shape)]
        yield "one-long", np.pad(value, [(0, 1)] * value.ndim, constant_values=1.0)


def matrix_mutations(value: np.ndarray, rng: np.random.Generator) -> Iterator[tuple[str, Any]]:
    """Malformed square symmetric matrices: dense and in every sparse format."""
    yield from array_mutations(value, rng)
    yield "scalar", 1.0
    yield "vector", np.diag(value)
    yield "non-square", value[:, :-1]
    asymmetric = np.array(value)
    i, j = 0, value.shape[0] - 1
    asymmetric[i, j] += 1.0 + abs(value).max()
    yield "non-symmetric", asymmetric
    for fmt in SPARSE_FORMATS:
        yield f"{fmt}-nan", sp.csr_array(_nan_like(value + np.eye(value.shape[0]), np.nan, rng)).asformat(fmt)
        yield f"{fmt}-inf", sp.csr_array(_nan_like(value + np.eye(value.shape[0]), np.inf, rng)).asformat(fmt)
        yield f"{fmt}-complex", sp.csr_array(value * (1.0 + 1.0j)).asformat(fmt)
        yield f"{fmt}-non-square", sp.csr_array(value[:, :-1]).asformat(fmt)
        yield f"{fmt}-one-short", sp.csr_array(value[:-1, :-1]).asformat(fmt)
        yield f"{fmt}-non-symmetric", sp.csr_array(asymmetric).asformat(fmt)
        yield f"{fmt}-bool", sp.csr_array(value != 0).asformat(fmt)


def index_mutations(value: np.ndarray, upper: int) -> Iterator[tuple[str, Any]]:
    """Malformed 0-based index vectors below ``upper``."""
    value = np.asarray(value)
    yield "negative", np.r_[value[:-1], -1]
    yield "out-of-range", np.r_[value[:-1], upper]
    yield "far-out-of-range", np.r_[value[:-1], 1e300]
    yield "repeated", np.r_[value[:-1], value[0]]
    yield "fraction", np.r_[value[:-1], 0.5]
    yield "nan", np.r_[value[:-1].astype(float), np.nan]
    yield "inf", np.r_[value[:-1].astype(float), np.inf]
    yield "bool", np.ones(value.size, dtype=bool)
    yield "strings", value.astype(str)
    yield "complex", value + 0j
    yield "2-D", value[:, None]
    yield "ragged", [[0], [1, 2]]
    yield "object", object()
    yield "string", "abc"


#: An integer no float holds (issue 18 class 5): it must raise the package error, not OverflowError.
HUGE_INT = 10**400


class StringFrame:
    """A stand-in for a pandas DataFrame with string columns: ``np.asarray`` gives an object array of str."""

    def __init__(self, value: Any) -> None:
        self.value = np.asarray(value).astype(str).astype(object)

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        return self.value if dtype is None else self.value.astype(dtype)


def object_strings(value: Any) -> np.ndarray:
    """``value`` as an object array of digit strings ("1.0"), which must be refused, never parsed (class 4)."""
    return np.asarray(value).astype(str).astype(object)


TYPE_MUTATIONS = (("none", None), ("string", "abc"), ("object", object()), ("number", 3.0), ("array", np.eye(2)))


class Custom:
    """An element following the Element protocol whose deformation() returns ``answer``."""

    group, scale = "k1", 1.0

    def __init__(self, answer: Any) -> None:
        self.answer = answer

    def deformation(self, points, n_dof, label):
        return self.answer


def baseline_model(**changes: Any) -> cu.ParameterizedModel:
    arguments = {"mass": MASS, "groups": GROUPS, "nominal": NOMINAL, "fixed": None, "names": NAMES, **changes}
    return cu.ParameterizedModel(**arguments)


def baseline_modal(**changes: Any) -> cu.ModalData:
    return cu.ModalData(**{"shapes": SHAPES, "eigenvalues": EIGENVALUES, "dofs": None, **changes})


#: Tolerances and iteration limits that are malformed wherever they are taken.
ITERATION = [("nan", np.nan), ("negative", -1.0), ("string", "x"), ("bool", True), ("none", None)]


def bound_mutations(rng: np.random.Generator) -> list[tuple[str, Any]]:
    """Malformed ``bounds``: the first six malformed whatever the solver, then every array mutation on each side."""
    bound_cases = [
        ("scalar", 5.0),
        ("triple", (0.0, 1.0, 2.0)),
        ("string", "positive"),
        ("inverted", (2000.0, 1000.0)),
        ("lower-inf", (np.inf, None)),
        ("upper-minus-inf", (None, -np.inf)),
        ("too-large", (-1e308, 1e308)),
    ]
    for side in (0, 1):
        for label, value in array_mutations(NOMINAL, rng):
            pair = [None, None]
            pair[side] = value
            free_side = (side, label) in ((0, "-inf"), (1, "inf"))  # an infinite bound on its own side is free
            if not free_side:
                bound_cases.append((f"{('lower', 'upper')[side]}-{label}", tuple(pair)))
    return bound_cases


class Corpus:
    """The cases of one stage, collected in order."""

    def __init__(self) -> None:
        self.cases: list[Case] = []

    def add(self, entry: str, argument: str, mutations, call: Callable[[Any], Any], names: str | None = None) -> None:
        """One case for each ``(label, value)`` in ``mutations``: ``call(value)`` must raise naming ``names``."""
        for label, value in mutations:
            self.cases.append(
                Case(entry, argument, label, lambda value=value: call(value), argument if names is None else names)
            )
