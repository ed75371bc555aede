"""The shared scalar, flag and array checks (issue 18 classes 4, 5, 10, 11)."""

import numpy as np
import pytest

from cvxupdate._linalg._checks import flag, integer_scalar, integer_vector, optional_flag, real_array, real_scalar
from cvxupdate.errors import DataError


def test_object_arrays_of_numbers_pass_and_of_strings_do_not():
    np.testing.assert_array_equal(real_array(np.array([1, 2.5], dtype=object), "x", DataError), [1.0, 2.5])
    with pytest.raises(DataError, match=r"x holds str '1\.0'"):
        real_array(np.array(["1.0", 2.5], dtype=object), "x", DataError)
    with pytest.raises(DataError, match="boolean"):
        real_array(np.array([True, 2.5], dtype=object), "x", DataError)
    with pytest.raises(DataError, match="complex"):
        real_array(np.array([1j, 2.5], dtype=object), "x", DataError)
    with pytest.raises(DataError, match="too large for a float"):
        real_array([10**400, 1.0], "x", DataError)


def test_the_scalar_checks_refuse_what_float_and_int_would_cast():
    assert real_scalar(3, "tol", DataError, low=0.0) == 3.0
    for bad in (10**400, True, "1", float("nan"), float("inf"), None, np.array([1.0])):
        with pytest.raises(DataError, match="tol"):
            real_scalar(bad, "tol", DataError)
    with pytest.raises(DataError, match="an integer of 401 digits"):  # named by its length, not printed
        real_scalar(10**400, "tol", DataError)
    assert integer_scalar(4.0, "n", DataError, low=1) == 4
    for bad in (4.5, True, 2**63, np.uint64(2**63 + 5), "4", float("inf")):
        with pytest.raises(DataError, match="n must be an integer"):
            integer_scalar(bad, "n", DataError, low=1)


def test_flags_are_true_or_false_only():
    assert flag(np.True_, "shapes", DataError) is True
    assert optional_flag(None, "progress", DataError) is None
    for bad in ("no", "yes", 1, 0, None, np.array([True])):
        with pytest.raises(DataError, match="shapes must be True or False"):
            flag(bad, "shapes", DataError)


def test_integer_vectors_are_exact():
    np.testing.assert_array_equal(integer_vector([1.0, -2], "nodes", DataError), [1, -2])
    for bad in ([1.5, 2.7], [True, 2], [10**400], np.array([2**63 + 5], dtype=np.uint64), ["1"]):
        with pytest.raises(DataError, match="nodes"):
            integer_vector(bad, "nodes", DataError)
    with pytest.raises(DataError, match="9223372036854775813"):  # not wrapped to a negative number
        integer_vector(np.array([2**63 + 5], dtype=np.uint64), "nodes", DataError)
