"""The `cvxupdate paper` command and the reproduction behind it."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import cvxupdate.paper as paper
from cvxupdate.app import main
from cvxupdate.paper import reference
from tests.paper_values import (
    TABLE_7_COLUMNS,
    TABLE_7_ROWS,
    TABLE_8_ROWS,
    TABLE_9_ROWS,
    TABLE_10_ROWS,
    TABLE_11_ROWS,
    column,
)


def test_reference_transcriptions_agree():
    """The CLI's column-wise transcription equals the tests' row-wise one."""
    for k, label in enumerate(TABLE_7_COLUMNS):
        assert reference.TABLE_7[label].split() == column(TABLE_7_ROWS, k)
    for k, label in enumerate(["sim 1", "sim 2", "orth 1", "orth 2"]):
        assert reference.TABLE_8[label].split() == column(TABLE_8_ROWS, k + 1)
        assert reference.TABLE_9[label].split() == column(TABLE_9_ROWS, k)
    for k, label in enumerate(["modes 1,2", "modes 2,3", "modes 1,2,3"]):
        assert [float(x) for x in reference.TABLE_10[label].split()] == [float(x) for x in column(TABLE_10_ROWS, k + 1)]
    for k, label in enumerate(reference.TABLE_11):
        assert reference.TABLE_11[label].split() == column(TABLE_11_ROWS, k)


@pytest.mark.parametrize("method", ["normal", "cvxpy"])
def test_reproduce_every_table_within_tolerance(method):
    tables = paper.reproduce(method)
    assert [t.name for t in tables] == [f"Table {n}" for n in (1, 2, 6, 7, 8, 9, 10, 11)]
    for table in tables:
        assert table.ok, f"{table.name}: worst cell {table.worst}"
    by_name = {t.name: t for t in tables}
    assert by_name["Table 7"].max_deviation < 0.05
    assert by_name["Table 10"].max_relative_deviation < 0.03


def test_printed_tolerance():
    assert paper.printed_tolerance("-2.5") == pytest.approx(0.05)
    assert paper.printed_tolerance("-1.77") == pytest.approx(0.005)
    assert paper.printed_tolerance("45") == pytest.approx(0.5)


def test_bounded_comparison_keeps_k6_non_negative():
    cases = paper.bounded_comparison()
    first = cases[0]
    assert first.label == "sim 1"
    assert first.unbounded.theta[5] < 0 <= first.bounded.theta[5]
    assert (first.bounded.theta >= 0).all()
    for case in cases[1:]:
        assert not case.bounded.active_bounds.any()


def test_cli_paper_prints_every_table_and_the_comparison(capsys):
    assert main(["paper"]) == 0
    out = capsys.readouterr().out
    for n in (1, 2, 6, 7, 8, 9, 10, 11):
        assert f"Table {n}:" in out
    assert "Agreement with the paper" in out
    assert "Bounded vs unbounded" in out
    assert "largest deviation" in out
    assert "-2.5 " in out and "-2.4554" in out  # Table 8's k6, printed and computed


def test_cli_summary(capsys):
    assert main(["paper", "--summary", "--method", "lstsq"]) == 0
    out = capsys.readouterr().out
    assert "Table 1:" not in out and "Table 11" in out


def console_script():
    beside_python = Path(sys.executable).parent / "cvxupdate"
    return str(beside_python) if beside_python.exists() else shutil.which("cvxupdate")


@pytest.mark.skipif(console_script() is None, reason="console script not installed")
def test_console_script():
    done = subprocess.run([console_script(), "paper", "--summary"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "Agreement with the paper" in done.stdout


def test_module_entry_point():
    done = subprocess.run([sys.executable, "-m", "cvxupdate", "--version"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and "cvxupdate" in done.stdout
