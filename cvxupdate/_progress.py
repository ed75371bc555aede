"""Progress bars for long runs: tqdm on a terminal, silent otherwise (``pip install cvxupdate[progress]``).

Monte Carlo studies, iterative methods and large reductions wrap their loops in
:func:`progress`. The bar goes to standard error and only when standard error
is a terminal and tqdm is installed, so scripts, pipes, CI logs and tests see
nothing.

Examples
--------
>>> from cvxupdate.app import progress
>>> sum(progress(range(4), description="trials"))   # not a terminal here: the plain iterable
6
"""

from __future__ import annotations

import sys
import warnings
from collections.abc import Iterable, Iterator
from typing import TypeVar

__all__ = ["progress"]

T = TypeVar("T")


def progress(
    iterable: Iterable[T], *, total: int | None = None, description: str | None = None, enabled: bool | None = None
) -> Iterable[T] | Iterator[T]:
    """Wrap ``iterable`` in a tqdm progress bar when it helps, else return it unchanged.

    Parameters
    ----------
    iterable : iterable
    total : int, optional
        The number of items, when ``len(iterable)`` does not give it.
    description : str, optional
        The bar's label.
    enabled : bool, optional
        Force the bar on or off; by default on only when standard error is a
        terminal. Without tqdm there is never a bar (``enabled=True`` then
        warns).
    """
    asked = enabled is True
    if enabled is None:
        enabled = bool(getattr(sys.stderr, "isatty", lambda: False)())
    if not enabled:
        return iterable
    try:
        from tqdm import tqdm
    except ImportError:
        if asked:  # an explicit request that cannot be met is said, not dropped
            warnings.warn("progress=True needs tqdm: pip install 'cvxupdate[progress]'", stacklevel=3)
        return iterable
    return tqdm(iterable, total=total, desc=description, leave=False, file=sys.stderr, dynamic_ncols=True)
