"""A generated corpus of malformed inputs to every public entry point.

Each case replaces one argument of a valid call by something malformed: NaN or
inf at a (seeded) random position, complex, boolean or string values, ragged
nesting, a wrong number of dimensions or a wrong shape, a wrong type, and the
same for every scipy.sparse format. Every case must raise one of the package's
errors (a :class:`cvxupdate.CvxUpdateError`) whose message names the argument:
never a bare numpy/scipy/cvxpy exception, never a RuntimeWarning (pytest turns
warnings into errors), never a silent result.
"""

from __future__ import annotations

import importlib
import inspect

import numpy as np
import pytest

import cvxupdate as cu
from tests.fuzz import (
    corpus_correlation,
    corpus_io,
    corpus_linalg,
    corpus_methods,
    corpus_modal,
    corpus_model,
    corpus_problems,
    corpus_reduction,
    corpus_solvers,
    corpus_system,
    corpus_updating,
)
from tests.fuzz.mutations import RNG_SEED

#: The corpus, a module a stage (down the pipeline), each drawing from its own seeded generator.
STAGES = (
    corpus_model,
    corpus_modal,
    corpus_reduction,
    corpus_system,
    corpus_solvers,
    corpus_updating,
    corpus_correlation,
    corpus_methods,
    corpus_linalg,
    corpus_problems,
    corpus_io,
)

CORPUS = [case for stage in STAGES for case in stage.cases(np.random.default_rng(RNG_SEED))]


@pytest.mark.parametrize("case", CORPUS, ids=[f"{c.entry}-{c.argument}-{c.label}" for c in CORPUS])
def test_malformed_input_raises_a_package_error(case):
    with pytest.raises(cu.CvxUpdateError) as caught:
        case.call()
    message = str(caught.value).lower()
    assert any(word.lower() in message for word in case.names.split("|")), f"not naming {case.names!r}: {message}"


def public_entry_points() -> set[str]:
    """The names the corpus must cover, derived from ``cu.__all__`` and ``cu.methods.__all__``.

    Every function there, and every class that checks its arguments when it is built (a dataclass
    with ``__post_init__``: ``ParameterizedModel``, ``ModalData``, ``Reduction``, ...). Left out by
    rule: modules (their functions are reached as ``module.function`` entries, such as
    ``weights.per_mode``), exceptions, constants, and the record classes without ``__post_init__``
    (results such as ``UpdateResult``, and the element descriptions ``Spring``/``Bar``/``Frame*``
    that ``assemble`` checks).
    """
    names = set()
    for namespace in (cu, cu.methods):
        for name in namespace.__all__:
            value = getattr(namespace, name)
            checks_itself = inspect.isclass(value) and "__post_init__" in vars(value)
            if inspect.isfunction(value) or (checks_itself and not issubclass(value, BaseException)):
                names.add(name)
    return names


#: Public entry points that have no fuzz case yet, and why: each must still be public and still
#: uncovered (so this shrinks as cases are added and cannot hide a new function).
NOT_YET_FUZZED = {}


def test_the_corpus_covers_every_public_entry_point():
    covered = {case.entry.split(".")[0] for case in CORPUS} | set(corpus_io.ENTRY_POINTS)
    entry_points = public_entry_points()
    assert entry_points - set(NOT_YET_FUZZED) <= covered, sorted(entry_points - set(NOT_YET_FUZZED) - covered)
    assert set(NOT_YET_FUZZED) <= entry_points - covered, "NOT_YET_FUZZED lists a name that is covered or not public"
    assert len(CORPUS) > 1900


def test_every_stage_corpus_calls_its_own_stage():
    """Each ``corpus_<stage>`` module holds the cases of entry points defined in, or exported by, its stage."""
    for stage in STAGES:
        package = importlib.import_module("cvxupdate." + stage.__name__.rsplit("_", 1)[-1].replace("linalg", "_linalg"))
        for case in stage.cases(np.random.default_rng(RNG_SEED)):
            head = case.entry.split(".")[0]
            value = getattr(cu, head, None) or getattr(cu.methods, head, None) or getattr(cu.elements, head)
            module = value.__name__ if inspect.ismodule(value) else value.__module__
            own = module == package.__name__ or module.startswith(package.__name__ + ".") or hasattr(package, head)
            assert own, (stage.__name__, case.entry, module)
