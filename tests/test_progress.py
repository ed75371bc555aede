"""Progress bars: shown on a terminal with tqdm, silent otherwise."""

import io

import pytest

from cvxupdate._progress import progress


def test_silent_when_not_a_terminal():
    items = [1, 2, 3]
    assert progress(items) is items  # pytest captures stderr: not a terminal
    assert progress(items, enabled=False) is items


def test_bar_when_enabled(monkeypatch):
    pytest.importorskip("tqdm")
    stream = io.StringIO()
    monkeypatch.setattr("sys.stderr", stream)
    assert list(progress(range(3), description="trials", enabled=True)) == [0, 1, 2]
    assert "trials" in stream.getvalue()


def test_asking_for_a_bar_without_tqdm_warns(monkeypatch):
    monkeypatch.setitem(__import__("sys").modules, "tqdm", None)  # import tqdm now raises ImportError
    items = [1, 2]
    with pytest.warns(UserWarning, match="needs tqdm"):
        assert progress(items, enabled=True) is items
