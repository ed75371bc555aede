"""The suite's hypothesis strategies and the profile they run under (pinned: see conftest.py).

- ``structures``: random spring networks and plane trusses with random groupings and
  random exact parameters (``spring_networks``, ``plane_trusses``);
- ``measured``: a structure and a random set of test DOFs;
- ``finite``: a bounded finite float.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from hypothesis import assume, settings
from hypothesis import strategies as st

import cvxupdate as cu
from cvxupdate.elements import Bar, Spring, assemble

#: The suite's pinned profile (registered and loaded in conftest.py), spelled out where it is used.
PINNED = settings.get_profile("pinned")

RECOVERY_RTOL = 1e-8


class Structure(NamedTuple):
    model: cu.ParameterizedModel  # the analytical model (theta0 = nominal)
    exact_theta: np.ndarray


def _groups(draw, n_elements: int) -> list[int]:
    """A random grouping of ``n_elements`` into ``p`` non-empty groups."""
    p = draw(st.integers(1, min(n_elements, 5)))
    labels = draw(st.lists(st.integers(0, p - 1), min_size=n_elements, max_size=n_elements))
    order = draw(st.permutations(range(n_elements)))
    for group, element in enumerate(order[:p]):  # every group gets at least one element
        labels[element] = group
    return labels


def _values(draw, p: int) -> tuple[dict[str, float], np.ndarray]:
    nominal = draw(st.lists(st.floats(1.0, 10.0), min_size=p, max_size=p))
    factors = draw(st.lists(st.floats(0.5, 2.0), min_size=p, max_size=p))
    names = [f"g{j}" for j in range(p)]
    return dict(zip(names, nominal, strict=True)), np.array(nominal) * np.array(factors)


@st.composite
def spring_networks(draw, min_dofs: int = 2) -> Structure:
    """A chain of 2-6 masses with springs to ground, links and a few extra links."""
    n = draw(st.integers(min_dofs, 6))
    grounded = draw(st.lists(st.booleans(), min_size=n, max_size=n))
    grounded[draw(st.integers(0, n - 1))] = True
    extra = draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=3))
    ends = [(i, None) for i in range(n) if grounded[i]] + [(i, i + 1) for i in range(n - 1)]
    ends += sorted({(min(a, b), max(a, b)) for a, b in extra if abs(a - b) > 1})
    labels = _groups(draw, len(ends))
    nominal, exact = _values(draw, max(labels) + 1)
    masses = draw(st.lists(st.floats(0.5, 2.0), min_size=n, max_size=n))
    springs = [Spring(f"g{label}", a, b) for label, (a, b) in zip(labels, ends, strict=True)]
    return Structure(assemble(springs, masses, nominal), exact)


@st.composite
def plane_trusses(draw) -> Structure:
    """A 2 x (2-4) node plane truss, braced in every bay, pinned at its left end."""
    bays = draw(st.integers(1, 3))
    nodes = [(x, y) for x in range(bays + 1) for y in (0, 1)]
    number = {node: i for i, node in enumerate(nodes)}
    bars = []
    for x in range(bays):
        for a, b in (((x, 0), (x + 1, 0)), ((x, 1), (x + 1, 1)), ((x, 0), (x + 1, 1)), ((x, 1), (x + 1, 0))):
            bars.append((number[a], number[b]))
        bars.append((number[(x + 1, 0)], number[(x + 1, 1)]))
    labels = _groups(draw, len(bars))
    nominal, exact = _values(draw, max(labels) + 1)
    masses = draw(st.lists(st.floats(0.5, 2.0), min_size=2 * len(nodes), max_size=2 * len(nodes)))
    model = assemble(
        [Bar(f"g{label}", a, b) for label, (a, b) in zip(labels, bars, strict=True)],
        masses,
        nominal,
        coordinates=np.array(nodes, dtype=float),
        constrained=[0, 1, 2, 3],
    )
    return Structure(model, exact)


structures = st.one_of(spring_networks(), plane_trusses())

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


@st.composite
def measured(draw):
    """A structure and a random set of at least two test DOFs, not all of them."""
    structure = draw(structures)
    n = structure.model.n_dof
    assume(n >= 3)
    count = draw(st.integers(2, n - 1))
    dofs = np.sort(np.array(draw(st.permutations(range(n)))[:count]))
    return structure, dofs


def assert_close(actual, desired, rtol):
    actual, desired = np.asarray(actual), np.asarray(desired)
    scale = np.abs(desired).max()
    assert np.abs(actual - desired).max() <= rtol * scale, (actual, desired)
