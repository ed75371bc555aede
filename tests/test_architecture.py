"""The package's layout: imports point one way, down the pipeline, and none runs in a circle.

The import graph is read from the source (``ast``), not from ``sys.modules``, so
that an import inside a function or under ``TYPE_CHECKING`` counts too.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import cvxupdate as cu

PACKAGE = Path(cu.__file__).parent

#: The stages, lowest first: a module may import only from its own stage or a lower one.
STAGES = (
    ("cvxupdate.errors", "cvxupdate._version", "cvxupdate._defaults", "cvxupdate._progress"),
    ("cvxupdate._linalg",),
    ("cvxupdate.model",),
    ("cvxupdate.modal",),
    ("cvxupdate.correlation",),
    ("cvxupdate.problems",),
    ("cvxupdate.reduction",),
    ("cvxupdate.system",),
    ("cvxupdate.result",),
    ("cvxupdate.solvers",),
    ("cvxupdate.updating",),
    ("cvxupdate.methods",),
    ("cvxupdate.io",),
    ("cvxupdate.paper",),
    ("cvxupdate.app",),
    ("cvxupdate", "cvxupdate.__main__"),
)

#: Third-party modules that are optional extras: only these may be imported inside a function.
OPTIONAL = ("matplotlib", "pyuff", "skfem", "pyyeti", "ansys", "mapdl_archive", "tqdm", "sksparse", "pypardiso")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports(path: Path) -> list[tuple[str, bool, int]]:
    """(imported cvxupdate module or third-party top name, at module level, line) for every import in ``path``."""
    name = module_name(path)
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    tree = ast.parse(path.read_text())
    top_level = {id(node) for node in tree.body}
    for node in tree.body:  # `if TYPE_CHECKING:` and `try:` blocks at module level are module level
        if isinstance(node, (ast.If, ast.Try)):
            top_level |= {id(child) for child in ast.walk(node)}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(alias.name, id(node) in top_level, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for alias in node.names:
                candidate = f"{target}.{alias.name}"
                is_module = (PACKAGE.parent / candidate.replace(".", "/")).with_suffix(".py").exists() or (
                    PACKAGE.parent / candidate.replace(".", "/") / "__init__.py"
                ).exists()
                found.append((candidate if is_module else target, id(node) in top_level, node.lineno))
    return found


def graph() -> dict[str, set[str]]:
    edges: dict[str, set[str]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        edges[module_name(path)] = {
            target for target, _, _ in imports(path) if target == "cvxupdate" or target.startswith("cvxupdate.")
        }
    return edges


def stage(module: str) -> int:
    best, rank = -1, None
    for number, prefixes in enumerate(STAGES):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best:
                best, rank = len(prefix), number
    assert rank is not None, f"{module} is in no stage of STAGES"
    return rank


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in edges.get(node, ()):
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1 or node in edges.get(node, ()):
                found.append(sorted(component))

    for node in sorted(edges):
        if node not in index:
            visit(node)
    return found


def test_no_import_cycle():
    assert cycles(graph()) == []


def test_cycle_detector_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_imports_point_down_the_pipeline():
    upward = [
        f"{module} imports {target}"
        for module, targets in graph().items()
        for target in targets
        if stage(target) > stage(module)
    ]
    assert upward == []


def test_no_lower_stage_imports_io_or_app():
    offenders = [
        f"{module} imports {target}"
        for module, targets in graph().items()
        for target in targets
        if target.split(".")[1:2] in (["io"], ["app"])
        and module.split(".")[1:2] not in (["io"], ["app"], [], ["__main__"])
    ]
    assert offenders == []


def test_only_optional_dependencies_are_imported_inside_functions():
    inside = [
        f"{module_name(path)}:{line} imports {target}"
        for path in sorted(PACKAGE.rglob("*.py"))
        for target, at_top, line in imports(path)
        if not at_top and target.split(".")[0] not in OPTIONAL
    ]
    assert inside == []


@pytest.mark.parametrize("name", cu.__all__)
def test_public_names_resolve(name):
    assert getattr(cu, name) is not None


def test_public_namespace_is_unchanged():
    # cu.__all__ as it was before the restructure into stage packages (issue 14): none may go.
    before = {
        "METHODS", "Bar", "BoundsError", "Consistency", "CvxUpdateError", "DataError", "DofLabels", "Frame2D",
        "Frame3D", "FrequencyComparison", "Identifiability", "IdentifiabilityError", "LinearSystem", "ModalData",
        "ModePairing", "ModelError", "MonteCarloResult", "Orthogonality", "ParameterizedModel", "Problem",
        "ProblemFileError", "Reduction", "ReductionError", "SolverError", "Spring", "UpdateResult", "__version__",
        "assemble", "bounds", "build_system", "check_identifiable", "compare_frequencies", "consistency",
        "elements", "errors", "expand_dynamic", "expand_guyan", "expand_serep", "factorization", "factorize",
        "guyan", "identifiability", "io", "irs", "iterated", "load_problem", "mac", "mass_normalize", "methods",
        "modal_scale_factor", "monte_carlo", "normal_modes", "orthogonality", "orthogonalize", "pair_modes",
        "problems", "read_matrix", "read_modes", "rebuild_model", "regularization", "resolve_bounds", "serep",
        "solve", "strain_energy_distribution", "uncertainty", "update", "validation", "weights",
    }  # fmt: skip
    assert before <= set(cu.__all__)


def test_public_functions_do_not_hide_their_modules():
    # A public function named like a module or package of cvxupdate makes that module unreachable as an
    # attribute (``import cvxupdate.solvers.weights`` must work although ``cu.solve`` is a function).
    hidden = [name for name in cu.__all__ if callable(getattr(cu, name)) and (PACKAGE / f"{name}.py").exists()]
    assert hidden == []


def test_every_stage_package_states_its_workflow():
    for init in sorted(PACKAGE.glob("*/__init__.py")):
        docstring = ast.get_docstring(ast.parse(init.read_text()))
        assert docstring and len(docstring.splitlines()) >= 3, (
            f"{init.parent.name}/__init__.py has no workflow docstring"
        )


def test_the_public_stage_modules_are_importable_by_their_short_path():
    import importlib

    for name in (
        "bounds",
        "weights",
        "regularization",
        "uncertainty",
        "validation",
        "iterated",
        "factorization",
        "elements",
        "fem",
    ):
        assert importlib.import_module(f"cvxupdate.{name}") is getattr(cu, name)
    assert importlib.import_module("cvxupdate.solvers.weights") is cu.weights
