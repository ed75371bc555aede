"""What `cvxupdate run` and `cvxupdate check` do, for the command line and for scripts."""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from ..io._problem_file import Problem, load_problem
from ..solvers.bounds import resolve_bounds
from ..updating._identifiability import identifiability
from . import plots
from ._report import Report, format_run_markdown, format_run_summary, make_report, result_json

__all__ = ["Check", "Run", "check_problem", "output_folder", "run_problem"]


@dataclass(frozen=True, eq=False)
class Run:
    """The outcome of :func:`run_problem`: the report and the files written (name -> path)."""

    report: Report
    files: Mapping[str, Path]
    summary: str
    plots_skipped: str | None = None


@dataclass(frozen=True, eq=False)
class Check:
    """The outcome of :func:`check_problem`: the diagnosis text and whether the update can run."""

    problem: Problem
    text: str
    identifiable: bool


def output_folder(problem: Problem, out: str | Path | None = None) -> Path:
    """``out`` if given, else ``[output] dir`` (relative to the TOML file), else ``<stem>-results`` beside it."""
    if out is not None:
        return Path(out)
    if "dir" in problem.output:
        return problem.path.parent / problem.output["dir"]
    return problem.path.parent / f"{problem.path.stem}-results"


def run_problem(path: str | Path, out: str | Path | None = None, *, plots: bool | None = None) -> Run:
    """Read a problem file, update the model, and write ``result.json``, ``report.md`` and PNG plots.

    Parameters
    ----------
    path : str or Path
        The TOML problem file.
    out : str or Path, optional
        The output folder (see :func:`output_folder`); created if needed.
    plots : bool, optional
        Write the PNG plots; ``[output] plots`` (default true) when None. Without
        matplotlib the plots are skipped and :attr:`Run.plots_skipped` says why.

    Raises
    ------
    CvxUpdateError
        Any error of :func:`~cvxupdate.load_problem` or :func:`cvxupdate.update`.
    """
    problem = load_problem(path)
    result = problem.update()
    report = make_report(problem, result)
    folder = output_folder(problem, out)
    folder.mkdir(parents=True, exist_ok=True)
    files: dict[str, Path] = {}
    skipped = None
    images: dict[str, str] = {}
    if plots if plots is not None else problem.output.get("plots", True):
        try:
            images = _write_plots(report, folder)
        except ModuleNotFoundError as exc:
            skipped = str(exc)
    for caption, name in images.items():
        files[caption] = folder / name
    files["json"] = folder / "result.json"
    files["json"].write_text(json.dumps(result_json(report, folder), indent=2) + "\n")
    files["markdown"] = folder / "report.md"
    files["markdown"].write_text(format_run_markdown(report, images))
    return Run(report, files, format_run_summary(report), skipped)


def _write_plots(report: Report, folder: Path) -> dict[str, str]:
    result, model = report.result, report.problem.model
    lower, upper = resolve_bounds(report.problem.options.get("bounds"), model.nominal, model.names)
    figures = {
        "natural frequencies": ("frequencies.png", plots.plot_frequencies(report.measured_hz, report.initial.hz,
                                                                          report.updated.hz)),
        "group parameters": ("parameters.png", plots.plot_parameters(model.names, model.nominal, result.theta,
                                                                     lower=lower, upper=upper,
                                                                     active=result.active_bounds)),
    }  # fmt: skip
    if report.initial.matrix.size and report.updated.matrix.size:
        figures["MAC"] = ("mac.png", plots.plot_mac(report.initial.matrix, report.updated.matrix))
    for name, figure in figures.values():
        plots.save(figure, folder / name)
    return {caption: name for caption, (name, _) in figures.items()}


def check_problem(path: str | Path) -> Check:
    """Read and validate a problem file and diagnose identifiability without solving (Eq. 21 and rank of ``L``).

    Raises
    ------
    CvxUpdateError
        On a malformed problem file or data (see :func:`~cvxupdate.load_problem`).
        A system that cannot identify every group is reported in :attr:`Check.text`, not raised.
    """
    problem = load_problem(path)
    model, data = problem.model, problem.data
    options = dict(problem.options)
    reduction = options.get("reduction", "guyan")
    resolve_bounds(options.get("bounds"), model.nominal, model.names)
    modes = problem.modes
    lines = [
        f"cvxupdate check: {problem.path}",
        f"model: {model.n_dof} DOFs, {model.n_groups} groups: {', '.join(model.names)}",
        f"data: {data.n_modes} modes at {data.n_rows} test DOFs from {modes.path.name} "
        f"({len(modes.measured)} measured DOFs in the file)",
    ]
    if modes.unmatched:
        lines.append(f"measured DOFs with no model DOF (not used): {', '.join(modes.unmatched)}")
    if modes.unused:
        lines.append(f"measured DOFs not among the test DOFs (not used): {', '.join(modes.unused)}")
    lines.append("update: " + ", ".join(f"{k} = {v!r}" for k, v in options.items()) if options else "update: defaults")
    method = options.get("method")
    report = identifiability(
        model, data, reduction, method="dynamic-residual" if method == "dynamic-residual" else None
    )
    lines.append(
        f"equations: q = r*m = {data.n_rows}*{data.n_modes} = {data.n_rows * data.n_modes} "
        f"for p = {model.n_groups} parameters (Eq. 21: q >= p)"
    )
    subject = "the dynamic-residual Jacobian J" if report.subject == "J" else "L"
    if not report.identifiable:
        lines.append(f"NOT identifiable: {report.explain()}")
        return Check(problem, "\n".join(lines) + "\n", False)
    lines.append(
        f"identifiable: {subject} has full column rank {report.rank}; condition number of the column-scaled "
        f"{report.subject} = {report.condition_number:.3g}"
    )
    return Check(problem, "\n".join(lines) + "\n", True)
