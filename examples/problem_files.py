"""Write a problem directory as a user would have it: a Matrix Market export, DOF labels, a UFF file, a TOML file.

The structure is a two-bay, two-storey plane steel frame (Euler-Bernoulli
frame elements, 3 DOFs per node: x, y, rotation z) with three groups: the
columns, the beams and the diagonal braces, each group's value its Young's
modulus. The "test" is the same frame with the columns 15 % softer and the
braces 10 % stiffer; its four lowest modes, with noise of 0.2 % of each mode's
peak on the shapes (the stacked equations multiply the shapes by K, so
shape noise matters: at 1 % the braces come out 24 % off),
are "measured" in x and y at the six free nodes and written as UFF dataset 55
(which also holds z, written as zero). The Guyan reduction removes only the
rotations, whose inertia is small.

    python examples/problem_files.py frame_demo
    cvxupdate check frame_demo/problem.toml
    cvxupdate run frame_demo/problem.toml
"""

import sys
from pathlib import Path

import numpy as np
import scipy.io

import cvxupdate as cu
from cvxupdate.elements import Bar, assemble, free_dofs
from cvxupdate.io import DofLabels, write_modes_uff
from cvxupdate.model import Frame2D

E = 210e9
COLUMN = {"area": 5.4e-3, "inertia": 5.7e-5}  # HEB 200-like
BEAM = {"area": 3.9e-3, "inertia": 5.8e-5}  # IPE 270-like
TRUTH = {"columns": 0.85 * E, "beams": E, "braces": 1.10 * E}

TOML = """# Update the frame's column, beam and brace moduli from a modal survey.
[model]
mass = "M.mtx"              # Matrix Market files exported from the FE code
dofs = "dofs.csv"           # node id, component (1-6) of every DOF
[[model.group]]
name = "columns"
matrix = "K_columns.mtx"
nominal = 210e9
[[model.group]]
name = "beams"
matrix = "K_beams.mtx"
nominal = 210e9
[[model.group]]
name = "braces"
matrix = "K_braces.mtx"
nominal = 210e9

[data]
modes = "modes.uff"         # UFF dataset 55 from the test software
test_dofs = ["21:x", "21:y", "22:x", "22:y", "23:x", "23:y", "31:x", "31:y", "32:x", "32:y", "33:x", "33:y"]

[update]
method = "cvxpy"
reduction = "guyan"
bounds = [0.0, "inf"]
"""


def frame():
    """The nodes (id, x, y), the elements and the supports of the frame."""
    ids, points = [], []
    for storey, y in enumerate((0.0, 3.5, 7.0)):
        for bay, x in enumerate((0.0, 5.0, 10.0)):
            ids.append(10 * (storey + 1) + bay + 1)  # 11, 12, 13 (ground), 21-23, 31-33
            points.append((x, y))
    node = {n: i for i, n in enumerate(ids)}
    elements = []
    for bay in (1, 2, 3):
        elements += [Frame2D("columns", node[10 + bay], node[20 + bay], **COLUMN)]
        elements += [Frame2D("columns", node[20 + bay], node[30 + bay], **COLUMN)]
    for storey in (20, 30):
        elements += [Frame2D("beams", node[storey + 1], node[storey + 2], **BEAM)]
        elements += [Frame2D("beams", node[storey + 2], node[storey + 3], **BEAM)]
    elements += [Bar("braces", node[11], node[22], scale=1.2e-3), Bar("braces", node[23], node[32], scale=1.2e-3)]
    supports = [3 * node[n] + c for n in (11, 12, 13) for c in (0, 1, 2)]  # clamped at the ground
    return np.array(ids), np.array(points), elements, supports


def build():
    ids, points, elements, supports = frame()
    n_nodes = len(ids)
    masses = np.tile([800.0, 800.0, 5.0], n_nodes)  # floor mass per node, small rotary inertia
    model = assemble(elements, masses=masses, nominal=dict.fromkeys(TRUTH, E), coordinates=points,
                     dofs_per_node=3, constrained=supports)  # fmt: skip
    every = DofLabels.grid(n_nodes, (1, 2, 6), node_ids=ids)
    keep = free_dofs(3 * n_nodes, supports)
    return model, DofLabels(every.nodes[keep], every.components[keep])


def write(folder: Path, seed: int = 0) -> Path:
    model, labels = build()
    folder.mkdir(parents=True, exist_ok=True)
    scipy.io.mmwrite(folder / "M.mtx", model.mass, symmetry="symmetric")
    for name, group in zip(model.names, model.groups, strict=True):
        scipy.io.mmwrite(folder / f"K_{name}.mtx", group, symmetry="symmetric")
    np.savetxt(folder / "dofs.csv", np.column_stack([labels.nodes, labels.components]), fmt="%d",
               delimiter=",", header="node,component", comments="")  # fmt: skip
    truth = model.with_nominal([TRUTH[name] for name in model.names])
    modes = cu.normal_modes(truth, n_modes=4)
    translations = [d for d in range(model.n_dof) if labels.components[d] in (1, 2)]
    measured = modes.at_dofs(translations)
    rng = np.random.default_rng(seed)
    noisy = measured.shapes + 0.002 * np.abs(measured.shapes).max(axis=0) * rng.standard_normal(measured.shapes.shape)
    write_modes_uff(folder / "modes.uff", cu.ModalData(noisy, measured.eigenvalues, translations), labels)
    (folder / "problem.toml").write_text(TOML)
    return folder / "problem.toml"


if __name__ == "__main__":
    print(write(Path(sys.argv[1] if len(sys.argv) > 1 else "frame_demo")))
