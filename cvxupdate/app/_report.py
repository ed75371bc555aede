"""What `cvxupdate run` writes: a terminal summary, a JSON result, a Markdown report.

The JSON result (schema ``cvxupdate-result/1``) holds everything needed to
rebuild the updated model (:func:`rebuild_model`): the matrix files with their
SHA-256, relative to the JSON file, and ``theta`` keyed by group name.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._defaults import DENSE_EIGEN_LIMIT, EXTRA_MODES
from .._version import __version__
from ..correlation._pairing import pair_modes
from ..errors import CvxUpdateError, ModelError
from ..io._matrices import split_key
from ..io._problem_file import Problem
from ..io._result_file import SCHEMA, sha256
from ..modal._modal_data import ModalData
from ..modal._normal_modes import normal_modes
from ..model._parameterized import ParameterizedModel
from ..reduction._guyan import guyan
from ..result import UpdateResult

__all__ = ["Correlation", "Report", "format_run_markdown", "format_run_summary", "make_report", "result_json"]


@dataclass(frozen=True, eq=False)
class Correlation:
    """Measured modes paired with one model's modes by MAC (:func:`cvxupdate.pair_modes`).

    Attributes
    ----------
    hz : (m,) numpy.ndarray
        The frequency of each measured mode's partner; NaN when it has none.
    modes : (m,) numpy.ndarray of int
        The partner's index among the model's modes (0-based); -1 when none.
    mac : (m,) numpy.ndarray
        The MAC of each pair; NaN when unpaired.
    matrix : (m, k) numpy.ndarray
        MAC of every measured mode (rows) against the model's lowest ``k`` modes.
    warnings : tuple of str
        The pairing's warnings (unpaired or ambiguous modes).
    """

    hz: np.ndarray
    modes: np.ndarray
    mac: np.ndarray
    matrix: np.ndarray
    warnings: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class Report:
    """A solved problem with the correlation of the initial and updated models against the test.

    Attributes
    ----------
    problem : Problem
    result : UpdateResult
    measured_hz : (m,) numpy.ndarray
        The measured natural frequencies.
    initial, updated : Correlation
        The measured modes paired with the initial and the updated model's modes.
    model_modes : str
        ``"FE"`` when the model modes are the full model's, ``"TAM"`` when the
        mass matrix is singular (massless DOFs) and the Guyan test-analysis
        model's modes are used instead, ``"not computed: <reason>"`` when
        neither can be (e.g. rigid-body modes): then nothing is paired.
    """

    problem: Problem
    result: UpdateResult
    measured_hz: np.ndarray
    initial: Correlation
    updated: Correlation
    model_modes: str

    @property
    def names(self) -> tuple[str, ...]:
        """The group names."""
        return self.problem.model.names

    def test_dof_names(self) -> list[str]:
        """The test DOFs, as labels when the model has them, else as 0-based indices."""
        dofs = self.problem.data.model_dofs(self.problem.model.n_dof)
        labels = self.problem.labels
        return [labels.name(int(d)) if labels is not None else str(int(d)) for d in dofs]


def make_report(problem: Problem, result: UpdateResult) -> Report:
    """Correlate the initial and updated models with the measured modes.

    The model modes are the lowest ``m + EXTRA_MODES`` of the full model
    (``K phi = lambda M phi``, Eq. 2), or of the Guyan TAM (Eq. 12-13) when the
    mass matrix is singular; each measured mode is paired with one of them by
    MAC (:func:`cvxupdate.pair_modes`, threshold 0.7).

    Raises
    ------
    ModelError
        If ``result`` has no group values (a peer method that corrects the
        matrix itself, such as Kabe's or Baruch's).
    """
    if result.model is None or result.theta is None or result.s is None:
        raise ModelError(f"a report needs a result with group values (cvxupdate.update); {result.method!r} has none")
    data = problem.data
    dofs = data.model_dofs(problem.model.n_dof)
    count = data.n_modes + EXTRA_MODES
    initial, kind = _model_modes(problem.model, dofs, count)
    updated, _ = _model_modes(result.model, dofs, count, kind if initial is not None else None)
    return Report(
        problem=problem,
        result=result,
        measured_hz=data.frequencies_hz,
        initial=_correlate(data, initial),
        updated=_correlate(data, updated),
        model_modes=kind,
    )


def _correlate(data: ModalData, modes: ModalData | None) -> Correlation:
    m = data.n_modes
    if modes is None:
        return Correlation(np.full(m, np.nan), np.full(m, -1, dtype=np.int64), np.full(m, np.nan), np.zeros((m, 0)), ())
    pairing = pair_modes(data, modes)
    partner = np.full(m, -1, dtype=np.int64)
    partner[pairing.measured] = pairing.analytical
    paired = partner >= 0
    hz = np.full(m, np.nan)
    hz[paired] = modes.frequencies_hz[partner[paired]]
    values = np.full(m, np.nan)
    values[paired] = pairing.matrix[np.flatnonzero(paired), partner[paired]]
    return Correlation(hz, partner, values, np.asarray(pairing.matrix), tuple(pairing.warnings))


def _model_modes(
    model: ParameterizedModel, dofs: np.ndarray, m: int, kind: str | None = None
) -> tuple[ModalData | None, str]:
    """The lowest ``m`` modes of the model at ``dofs``: the full model's, else the Guyan TAM's.

    Returns ``(None, reason)`` when neither can be computed (e.g. a free-free model with
    rigid-body modes): the update stands, only the comparison is left out.
    """
    if kind in (None, "FE"):
        try:
            largest = model.n_dof if model.n_dof <= DENSE_EIGEN_LIMIT else model.n_dof - 1
            modes = normal_modes(model, n_modes=min(m, largest))
            return ModalData(modes.shapes[dofs], modes.eigenvalues, dofs), "FE"
        except CvxUpdateError as exc:
            if kind == "FE":
                return None, f"not computed: {exc}"
    try:
        tam = guyan(model, dofs).reduced_model(model)
        modes = normal_modes(tam, n_modes=min(m, tam.n_dof))
    except CvxUpdateError as exc:
        return None, f"not computed: {exc}"
    return ModalData(modes.shapes, modes.eigenvalues, dofs), "TAM"


_MODEL_MODES = {"FE": "full FE model", "TAM": "Guyan TAM (the mass matrix is singular)"}


def _percent(value: float, reference: float) -> float:
    return 100.0 * (value - reference) / reference


def _bound_names(result: UpdateResult) -> list[str]:
    return [{-1: "lower", 1: "upper"}.get(int(a), "") for a in result.active_bounds]


def _paired(correlation: Correlation, k: int) -> str:
    j = int(correlation.modes[k])
    if j < 0:
        return "unpaired"
    return f"{correlation.hz[k]:.4f}" + ("" if j == k else f" ({j + 1})")


def _frequency_rows(report: Report) -> list[list[str]]:
    rows = []
    for k, measured in enumerate(report.measured_hz):
        row = [str(k + 1), f"{measured:.4f}"]
        for correlation in (report.initial, report.updated):
            error = _percent(correlation.hz[k], measured)
            row += [_paired(correlation, k), "" if np.isnan(error) else f"{error:+.2f}"]
        row += ["" if np.isnan(c.mac[k]) else f"{c.mac[k]:.3f}" for c in (report.initial, report.updated)]
        rows.append(row)
    return rows


def _frequency_header(report: Report) -> list[str]:
    return ["mode", "measured Hz", "initial Hz", "error %", "updated Hz", "error %", "MAC initial", "MAC updated"]


def _parameter_rows(report: Report) -> list[list[str]]:
    result = report.result
    model = report.problem.model
    assert result.theta is not None, "a cvxupdate.update result has group values"
    rows = []
    for name, theta0, theta, bound in zip(model.names, model.nominal, result.theta, _bound_names(result), strict=True):
        change = f"{_percent(theta, theta0):+.2f}" if theta0 != 0 else "n/a"
        rows.append([name, f"{theta0:.6g}", f"{theta:.6g}", change, bound])
    errors = _standard_errors(result)
    if errors is not None:
        for row, error in zip(rows, errors, strict=True):
            row.append(f"{error:.3g}")
    return rows


def _standard_errors(result: UpdateResult) -> Any:
    """``result.standard_errors`` when they come from a noise model (``[update] noise = ...``), else None."""
    return result.standard_errors if "uncertainty" in result.details else None


def _parameter_header(result: UpdateResult) -> list[str]:
    """The parameter table's columns; a standard-error column when the update had a noise model."""
    header = list(_PARAMETER_HEADER)
    if _standard_errors(result) is not None:
        header.append(f"std. error ({result.details['uncertainty']})")
    return header


_PARAMETER_HEADER = ["group", "nominal", "updated", "change %", "active bound"]


def _text_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    widths = [max(len(header[i]), *(len(row[i]) for row in rows)) for i in range(len(header))]
    lines = ["  ".join(h.rjust(w) if i else h.ljust(w) for i, (h, w) in enumerate(zip(header, widths, strict=True)))]
    for row in rows:
        lines.append(
            "  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(row, widths, strict=True)))
        )
    return "\n".join(line.rstrip() for line in lines)


def _markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = [
        "| " + " | ".join(header) + " |",
        "|" + "|".join("---" if i == 0 else "---:" for i in range(len(header))) + "|",
    ]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def _headline(report: Report) -> list[str]:
    problem, result = report.problem, report.result
    data = problem.data
    if result.system is not None:
        reduction = result.system.reduction.kind
        fit = f"relative residual ||L s - r|| / ||r|| = {_relative(result):.3g}"
    else:  # e.g. the dynamic residual: no stacked system, no reduction
        reduction = "none"
        fit = f"residual norm = {result.residual_norm:.3g}"
    if "elimination" in result.details:  # the exact path: which elimination of the unmeasured DOFs ran
        fit = f"elimination: {result.details['elimination']}, {fit}"
    lines = [
        f"model: {problem.model.n_dof} DOFs, {problem.model.n_groups} groups; "
        f"data: {data.n_modes} modes at {data.n_rows} test DOFs; reduction: {reduction}",
        f"method: {result.method}, status: {result.status}, {fit}",
        f"model modes: {_MODEL_MODES.get(report.model_modes, report.model_modes)}",
    ]
    if result.converged is not None:
        lines.append(f"iterations: {len(result.history)}, converged: {'yes' if result.converged else 'no'}")
    if result.reduction_error is not None:
        lines.append(f"reduction error (a-posteriori estimate on the measured modes): {result.reduction_error:.3g}")
    if "chi2" in result.details:
        chi2, dof = result.details["chi2"], result.details["chi2_dof"]
        verdict = f"{chi2 / dof:.3g} per degree; about 1 within the noise" if dof > 0 else "none left: no test"
        lines.append(
            f"output-error chi-square against the noise model: {chi2:.4g} for {dof:.0f} degrees of freedom ({verdict})"
        )
    if problem.modes.unmatched:
        lines.append(f"measured DOFs with no model DOF (not used): {', '.join(problem.modes.unmatched)}")
    if problem.modes.unused:
        lines.append(f"measured DOFs not among the test DOFs (not used): {len(problem.modes.unused)}")
    swapped = any(j >= 0 and j != k for c in (report.initial, report.updated) for k, j in enumerate(c.modes.tolist()))
    if swapped:
        lines.append(
            "(j) after a model frequency: the model mode paired by MAC when it is not the measured mode's number"
        )
    for key, correlation in (("initial", report.initial), ("updated", report.updated)):
        lines += [f"pairing with the {key} model: {w}" for w in correlation.warnings]
    lines += [f"warning: {w}" for w in result.warnings]
    return lines


def _relative(result: UpdateResult) -> float:
    value = result.relative_residual
    return float("nan") if value is None else value


def format_run_summary(report: Report) -> str:
    """The terminal summary: frequencies measured / initial / updated, MAC diagonal, parameters."""
    parts = [
        f"cvxupdate run: {report.problem.path}",
        *_headline(report),
        "",
        _text_table(_frequency_header(report), _frequency_rows(report)),
        "",
        _text_table(_parameter_header(report.result), _parameter_rows(report)),
    ]
    return "\n".join(parts) + "\n"


def format_run_markdown(report: Report, plots: Mapping[str, str] | None = None) -> str:
    """The Markdown report; ``plots`` maps a caption to a PNG file name beside the report."""
    parts = [
        f"# Model update: {report.problem.path.name}",
        "",
        *(f"- {line}" for line in _headline(report)),
        f"- test DOFs: {', '.join(report.test_dof_names())}",
        "",
        "## Natural frequencies and MAC",
        "",
        _markdown_table(_frequency_header(report), _frequency_rows(report)),
        "",
        "## Group parameters",
        "",
        _markdown_table(_parameter_header(report.result), _parameter_rows(report)),
        "",
    ]
    for caption, file in (plots or {}).items():
        parts += [f"![{caption}]({file})", ""]

    parts.append(f"cvxupdate {__version__}")
    return "\n".join(parts) + "\n"


def _number(value: float) -> float | str:
    return value if math.isfinite(value) else ("inf" if value > 0 else "-inf" if value < 0 else "nan")


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return [_jsonable(v) for v in value.tolist()]
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return _number(float(value))
    return repr(value)


def _file_entry(spec: Path | None, folder: Path) -> dict[str, str] | None:
    if spec is None:
        return None
    file, key = split_key(spec)
    relative = os.path.relpath(file.resolve(), folder.resolve())
    return {"file": relative + (f"#{key}" if key else ""), "sha256": sha256(file)}


def result_json(report: Report, folder: str | Path) -> dict[str, Any]:
    """The JSON result (schema :data:`SCHEMA`) as a dict, with file paths relative to ``folder``.

    Keys: ``schema``, ``cvxupdate``, ``problem``, ``method``, ``status``, ``message``,
    ``residual_norm``, ``relative_residual``, ``theta``, ``s``, ``nominal``,
    ``active_bounds`` (objects keyed by group name), ``options``, ``model``
    (``mass``, ``fixed``, ``dofs``: ``{file, sha256}`` or null; ``groups``: list of
    ``{name, file, sha256, nominal, theta}``), ``data`` (``modes``, ``test_dofs``,
    ``test_dof_labels``), ``frequencies_hz`` (``measured``, ``initial``,
    ``updated``: the paired model modes' frequencies), ``model_modes``,
    ``paired_model_modes`` and ``mac`` (``initial``, ``updated``: the partner of
    each measured mode, 0-based, and the pair's MAC; null / ``"nan"`` when
    unpaired), ``warnings``. Infinite values are written as the strings ``"inf"``, ``"-inf"``.
    """

    folder = Path(folder)
    problem, result = report.problem, report.result
    assert result.theta is not None and result.s is not None, "a cvxupdate.update result has group values"
    names = problem.model.names
    files = problem.files
    groups = []
    for name, spec, theta0, theta in zip(names, files["groups"], problem.model.nominal, result.theta, strict=True):
        entry = _file_entry(spec, folder)
        assert entry is not None, "every group is read from a matrix file"
        groups.append({"name": name, **entry, "nominal": float(theta0), "theta": float(theta)})
    dofs = problem.data.model_dofs(problem.model.n_dof)
    partners = {
        key: [None if j < 0 else int(j) for j in correlation.modes]
        for key, correlation in (("initial", report.initial), ("updated", report.updated))
    }
    return _jsonable(
        {
            "schema": SCHEMA,
            "cvxupdate": __version__,
            "problem": os.path.relpath(problem.path.resolve(), folder.resolve()),
            "method": result.method,
            "status": result.status,
            "message": result.message,
            "residual_norm": result.residual_norm,
            "relative_residual": result.relative_residual,
            "reduction_error": result.reduction_error,
            "chi2": result.details.get("chi2"),
            "chi2_dof": result.details.get("chi2_dof"),
            "theta": dict(zip(names, result.theta.tolist(), strict=True)),
            "s": dict(zip(names, result.s.tolist(), strict=True)),
            "nominal": dict(zip(names, problem.model.nominal.tolist(), strict=True)),
            "active_bounds": dict(zip(names, result.active_bounds.tolist(), strict=True)),
            "options": dict(problem.options),
            "model": {
                "mass": _file_entry(files["mass"], folder),
                "fixed": _file_entry(files["fixed"], folder),
                "dofs": _file_entry(files["dofs"], folder),
                "groups": groups,
                # an FE export: the groups are built from runs by the problem file (rebuild_model reloads it)
                **({"export": _file_entry(files["export"], folder)} if "export" in files else {}),
            },
            "data": {
                "modes": _file_entry(problem.modes.path, folder),
                "test_dofs": dofs.tolist(),
                "test_dof_labels": None if problem.labels is None else report.test_dof_names(),
            },
            "frequencies_hz": {
                "measured": report.measured_hz,
                "initial": report.initial.hz,
                "updated": report.updated.hz,
            },
            "model_modes": report.model_modes,
            "paired_model_modes": partners,
            "mac": {"initial": report.initial.mac, "updated": report.updated.mac},
            "warnings": list(result.warnings),
        }
    )
