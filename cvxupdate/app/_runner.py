"""What `cvxupdate run` and `cvxupdate check` do, for the command line and for scripts."""

from __future__ import annotations

import glob
import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from ..errors import CvxUpdateError
from ..io._atomic import PARTIAL, write_together
from ..io._problem_file import Problem, load_problem, named, output_dir
from ..solvers.bounds import resolve_bounds
from ..updating._identifiability import identifiability
from . import plots
from ._report import Report, format_run_markdown, format_run_summary, make_report, result_json

__all__ = ["Check", "Run", "check_problem", "output_folder", "run_problem"]


#: Every file ``cvxupdate run`` may write into its output folder; result.json is replaced last.
OUTPUTS = ("frequencies.png", "parameters.png", "mac.png", "report.md", "result.json")


@dataclass(frozen=True, eq=False)
class Run:
    """The outcome of :func:`run_problem`: the report and the files written (name -> path).

    ``replaced`` are the files of an earlier run that this one replaced; ``stale``
    the files of an earlier run that this one did not write (a plot it skipped),
    left as they were: ``result.json``'s ``outputs`` lists the files of its run.
    """

    report: Report
    files: Mapping[str, Path]
    summary: str
    plots_skipped: str | None = None
    replaced: tuple[Path, ...] = ()
    stale: tuple[Path, ...] = ()


@dataclass(frozen=True, eq=False)
class Check:
    """The outcome of :func:`check_problem`: the diagnosis text and whether the update can run."""

    problem: Problem
    text: str
    identifiable: bool


def output_folder(problem: Problem, out: str | Path | None = None) -> Path:
    """``out`` if given (any folder), else ``[output] dir`` (a folder inside the TOML file's
    folder, see :func:`~cvxupdate.io._problem_file.output_dir`), else ``<stem>-results`` beside it."""
    if out is not None:
        return Path(out)
    if "dir" in problem.output:
        return output_dir(problem.path, problem.output["dir"])
    return output_dir(problem.path, f"{problem.path.stem}-results", "the default output folder")


def run_problem(path: str | Path, out: str | Path | None = None, *, plots: bool | None = None) -> Run:
    """Read a problem file, update the model, and write ``result.json``, ``report.md`` and PNG plots.

    Every file is written atomically (a temporary file in the output folder, renamed
    onto its name) and all of them only once each is complete, ``result.json``
    last: an interrupted run (killed, disk full, a file-size limit) leaves each file
    either as the previous run wrote it or complete from this run, never torn.
    ``result.json`` lists in ``outputs`` the SHA-256 of the other files of its run.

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
        Any error of :func:`~cvxupdate.load_problem` or :func:`cvxupdate.update`,
        and an ``[output] dir`` outside the problem's folder.
    OSError
        When the output folder cannot be made or a file cannot be written; the
        files already there are unchanged.
    """
    problem = load_problem(path)
    folder = output_folder(problem, out)  # before the solve: a bad folder fails fast
    result = problem.update()
    report = make_report(problem, result)
    skipped = None
    images: dict[str, tuple[str, bytes]] = {}
    if plots if plots is not None else problem.output.get("plots", True):
        try:
            images = _render_plots(report)
        except ModuleNotFoundError as exc:
            skipped = str(exc)
    contents = {name: image for name, image in images.values()}
    contents["report.md"] = format_run_markdown(report, {c: name for c, (name, _) in images.items()}).encode()
    document = result_json(report, folder)
    document["outputs"] = {name: hashlib.sha256(data).hexdigest() for name, data in contents.items()}
    contents["result.json"] = (json.dumps(document, indent=2) + "\n").encode()
    folder.mkdir(parents=True, exist_ok=True)
    before = [name for name in OUTPUTS if (folder / name).exists()]
    _write_together(folder, contents)
    files = {caption: folder / name for caption, (name, _) in images.items()}
    files["json"] = folder / "result.json"
    files["markdown"] = folder / "report.md"
    replaced = tuple(folder / name for name in before if name in contents)
    stale = tuple(folder / name for name in before if name not in contents)
    return Run(report, files, format_run_summary(report), skipped, replaced, stale)


def _write_together(folder: Path, contents: Mapping[str, bytes]) -> None:
    """Write the files of a run together (:func:`~cvxupdate.io._atomic.write_together`), in
    :data:`OUTPUTS` order, result.json last; on an error none is replaced."""
    for name in contents:  # litter of an interrupted earlier run (a killed process cannot clean up)
        for litter in folder.glob(f".{glob.escape(name)}.*{PARTIAL}{Path(name).suffix}"):
            litter.unlink(missing_ok=True)
    try:
        write_together({folder / name: contents[name] for name in sorted(contents, key=OUTPUTS.index)})
    except OSError as exc:
        raise OSError(
            exc.errno, f"cannot write the results in {folder}: {exc.strerror or exc}; the files there are unchanged"
        ) from exc


def _render_plots(report: Report) -> dict[str, tuple[str, bytes]]:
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
    return {caption: (name, plots.render(figure)) for caption, (name, figure) in figures.items()}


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
    try:  # the reduction (and its options) meets the data here first
        report = identifiability(
            model, data, reduction, method="dynamic-residual" if method == "dynamic-residual" else None
        )
    except CvxUpdateError as exc:
        raise named(exc, problem.path) from None
    lines.append(
        f"equations: q = r*m = {data.n_rows}*{data.n_modes} = {data.n_rows * data.n_modes} "
        f"for p = {model.n_groups} parameters (Eq. 21: q >= p)"
    )
    subject = "the dynamic-residual Jacobian J" if report.subject == "J" else "L"  # also for reduction="dynamic"
    if not report.identifiable:
        lines.append(f"NOT identifiable: {report.explain()}")
        return Check(problem, "\n".join(lines) + "\n", False)
    lines.append(
        f"identifiable: {subject} has full column rank {report.rank}; condition number of the column-scaled "
        f"{report.subject} = {report.condition_number:.3g}"
    )
    return Check(problem, "\n".join(lines) + "\n", True)
