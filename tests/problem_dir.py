"""Write a problem directory (Matrix Market matrices, CSV modes, TOML) for the paper's Problem 2."""

import csv
from pathlib import Path

import scipy.io

import cvxupdate as cu

UPDATE = """[update]
method = "cvxpy"
reduction = "guyan"
bounds = [0.0, "inf"]
"""


def write_problem(folder: Path, *, update: str = UPDATE, test_dofs: str | None = None, n_modes: int = 3):
    """Problem 2 of the paper as files: M.mtx, k1.mtx ... k6.mtx, modes.csv (exact modes), problem.toml.

    Returns the TOML path, the model and the data exactly as the library sees them.
    """
    problem = cu.problems.kabe_tam()
    data = problem.exact_modes(n_modes)
    # The matrices alone, as the files carry them (no element-level data, which
    # would let build_system choose another, equally exact, assembly of L).
    built = problem.model
    model = cu.ParameterizedModel(built.mass, built.groups, built.nominal, fixed=built.fixed, names=built.names)
    folder.mkdir(parents=True, exist_ok=True)
    scipy.io.mmwrite(folder / "M.mtx", model.mass)
    for name, group in zip(model.names, model.groups, strict=True):
        scipy.io.mmwrite(folder / f"{name}.mtx", group, symmetry="symmetric")
    with (folder / "modes.csv").open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["eigenvalue_rad2_s2", *(repr(float(e)) for e in data.eigenvalues)])
        for row in data.shapes:
            writer.writerow([repr(float(v)) for v in row])
    groups = "".join(
        f'[[model.group]]\nname = "{name}"\nmatrix = "{name}.mtx"\nnominal = {value!r}\n'
        for name, value in zip(model.names, model.nominal.tolist(), strict=True)
    )
    dofs = test_dofs if test_dofs is not None else str(data.dofs.tolist())
    text = f'[model]\nmass = "M.mtx"\n{groups}[data]\nmodes = "modes.csv"\ntest_dofs = {dofs}\n{update}'
    path = folder / "problem.toml"
    path.write_text(text)
    return path, model, data
