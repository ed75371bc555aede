"""DOF labels: which node and direction every model DOF is.

A label is a node id and a component, numbered as in Nastran and in the UFF
datasets: 1, 2, 3 the translations x, y, z and 4, 5, 6 the rotations about x,
y, z. Labels let test DOFs be named ``"12:3"`` (node 12, z) instead of by
their 0-based index.

Examples
--------
>>> from cvxupdate.io import DofLabels
>>> labels = DofLabels.grid(n_nodes=3, components=(1, 2))   # a plane model
>>> labels.index(["2:y", "1:1"]).tolist()        # node 2 along y, node 1 along x
[5, 2]
>>> labels.name(3)
'1:2'
"""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._defaults import BUILD_DOF_LIMIT
from .._linalg._checks import INT64_MAX, describe, index_scalar, integer_scalar, integer_vector, readonly
from ..errors import DataError, ModelError
from ._paths import file_path
from ._text import read_text

__all__ = ["COMPONENTS", "DofLabels", "parse_label", "read_labels"]

#: Component names and their numbers (Nastran / UFF convention).
COMPONENTS = {"x": 1, "y": 2, "z": 3, "rx": 4, "ry": 5, "rz": 6}


_LABEL = re.compile(r"^\s*(-?\d+)\s*[:.]\s*(\w+)\s*$")


def parse_label(value: Any, name: str = "label") -> tuple[int, int]:
    """Return ``(node, component)`` from ``"12:3"``, ``"12:z"``, ``[12, 3]`` or ``(12, "z")``.

    Raises
    ------
    DataError
        If ``value`` is not a node id with a component 1-6 or x, y, z, rx, ry, rz.
    """
    if isinstance(value, str):
        match = _LABEL.match(value)
        if match is None:
            raise DataError(f"{name} {value!r} is not a DOF label; write node:component, e.g. '12:3' or '12:z'")
        node, component = match.group(1), match.group(2)
    elif isinstance(value, Sequence) and len(value) == 2:
        node, component = value
    else:
        raise DataError(f"{name} {value!r} is not a DOF label; write node:component, e.g. '12:3' or [12, 3]")
    return _node(node, name, value), _component(component, name, value)


def _node(node: Any, name: str, value: Any) -> int:
    try:
        number = int(node)
    except (TypeError, ValueError):
        number = None
    if number is None or isinstance(node, bool) or (isinstance(node, float) and node != number):
        raise DataError(f"{name} {value!r}: the node id must be an integer")
    return number


def _component(component: Any, name: str, value: Any) -> int:
    if isinstance(component, str) and component.lower() in COMPONENTS:
        return COMPONENTS[component.lower()]
    try:
        number = int(component)
    except (TypeError, ValueError):
        number = 0
    if isinstance(component, bool) or not 1 <= number <= 6:
        raise DataError(f"{name} {value!r}: the component must be 1-6 or one of {list(COMPONENTS)}")
    return number


@dataclass(frozen=True, eq=False)
class DofLabels:
    """The node and component of every model DOF, in DOF order.

    Parameters
    ----------
    nodes : (n,) array_like of int
        Node id of every DOF.
    components : (n,) array_like of int
        Component 1-6 of every DOF.

    Raises
    ------
    ModelError
        If the arrays differ in length, a component is outside 1-6, or a label repeats.
    """

    nodes: Any
    components: Any

    def __post_init__(self) -> None:
        # The one integer check: 1.5 is refused, not truncated to node 1; 10**400 raises a ModelError.
        nodes = integer_vector(self.nodes, "DOF labels: nodes", ModelError, what="integer node ids")
        components = integer_vector(self.components, "DOF labels: components", ModelError, what="components 1-6")
        if nodes.shape != components.shape:
            raise ModelError(f"DOF labels: {nodes.size} nodes but {components.size} components")
        bad = np.flatnonzero((components < 1) | (components > 6))
        if bad.size:
            raise ModelError(f"DOF labels: DOF {bad[0]} has component {components[bad[0]]}; components are 1-6")
        lookup: dict[tuple[int, int], int] = {}
        for dof, key in enumerate(zip(nodes.tolist(), components.tolist(), strict=True)):
            if key in lookup:
                raise ModelError(f"DOF labels: {key[0]}:{key[1]} labels both DOF {lookup[key]} and DOF {dof}")
            lookup[key] = dof
        object.__setattr__(self, "nodes", readonly(nodes))
        object.__setattr__(self, "components", readonly(components))
        # Not a field: the DOF of each (node, component), for find(); frozen: set by object.__setattr__.
        self._lookup: dict[tuple[int, int], int]
        object.__setattr__(self, "_lookup", lookup)

    @classmethod
    def grid(
        cls, n_nodes: int, components: Sequence[int] = (1, 2, 3), node_ids: Iterable[int] | None = None
    ) -> DofLabels:
        """Labels of a model with the same components at every node, node-major.

        This is the numbering of :func:`cvxupdate.elements.assemble` (DOF
        ``len(components) * node + c``): ``(1, 2)`` for plane trusses, ``(1, 2, 6)``
        for plane frames, ``(1, ..., 6)`` for space frames. Node ids default to 0, 1, ...
        """
        n_nodes = integer_scalar(n_nodes, "n_nodes", ModelError, low=0, high=BUILD_DOF_LIMIT)
        if not isinstance(components, (list, tuple, np.ndarray)):
            raise ModelError(f"components must be a list of components 1-6 or x, y, z, rx, ry, rz, got {components!r}")
        ids = np.arange(n_nodes) if node_ids is None else integer_vector(node_ids, "node_ids", ModelError)
        if ids.size != n_nodes:
            raise ModelError(f"node_ids has {ids.size} entries for {n_nodes} nodes")
        comps = np.array([_component(c, "components", components) for c in components], dtype=np.int64)
        return cls(np.repeat(ids, comps.size), np.tile(comps, n_nodes))

    def __len__(self) -> int:
        return self.nodes.size

    def name(self, dof: int) -> str:
        """The label ``"node:component"`` of a DOF."""
        dof = index_scalar(dof, "dof", DataError, upper=len(self))
        return f"{self.nodes[dof]}:{self.components[dof]}"

    def find(self, node: int, component: int) -> int | None:
        """The DOF of a label, or None when the model has no such DOF."""
        node = integer_scalar(node, "node", DataError, low=-INT64_MAX)
        return self._lookup.get((node, integer_scalar(component, "component", DataError, low=-INT64_MAX)))

    def index(self, labels: Iterable[Any], name: str = "test_dofs") -> np.ndarray:
        """Return the 0-based DOFs of labels (strings ``"12:3"`` or pairs).

        Raises
        ------
        DataError
            Naming every label that no model DOF carries.
        """
        if not isinstance(labels, (list, tuple, np.ndarray)):
            raise DataError(f"{name} must be a list of DOF labels ('12:3' or [12, 3]), got {describe(labels)}")
        pairs = [parse_label(label, f"{name}[{i}]") for i, label in enumerate(labels)]
        dofs = [self.find(*pair) for pair in pairs]
        unknown = [f"{n}:{c}" for (n, c), dof in zip(pairs, dofs, strict=True) if dof is None]
        if unknown:
            raise DataError(f"{name}: no model DOF has the label(s) {unknown}")
        return readonly(np.array(dofs, dtype=np.int64))


def read_labels(path: str | Path, n_dof: int | None = None) -> DofLabels:
    """Read DOF labels from a CSV file: one row per DOF, ``node, component``.

    A first row ``node, component`` (a header) is skipped; components may be
    1-6 or x, y, z, rx, ry, rz.

    Raises
    ------
    ModelError
        If the file is missing or malformed, or has other than ``n_dof`` rows.
    """
    n_dof = None if n_dof is None else integer_scalar(n_dof, "n_dof", ModelError, low=0)
    path = file_path(path, "the DOF labels' path", ModelError)
    text = read_text(path, f"{path}: the DOF labels", ModelError)
    try:
        rows = [row for row in csv.reader(io.StringIO(text, newline="")) if row and any(cell.strip() for cell in row)]
    except csv.Error as exc:  # a NUL byte, a cell beyond csv's field size limit
        raise ModelError(f"{path}: the DOF labels: not a readable CSV file: {exc}") from None
    if rows and rows[0][0].strip().lower() == "node":
        rows = rows[1:]
    nodes, components = [], []
    for number, row in enumerate(rows, start=1):
        if len(row) != 2:
            raise ModelError(f"{path}: row {number} has {len(row)} cells; give node, component")
        try:
            node, component = parse_label(tuple(cell.strip() for cell in row), f"{path}: row {number}")
        except DataError as exc:
            raise ModelError(str(exc)) from None
        nodes.append(node)
        components.append(component)
    if n_dof is not None and len(nodes) != n_dof:
        raise ModelError(f"{path}: {len(nodes)} DOF labels for a model with {n_dof} DOFs")
    try:
        return DofLabels(nodes, components)
    except ModelError as exc:
        raise ModelError(f"{path}: {exc}") from None
