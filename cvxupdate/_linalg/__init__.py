"""Numerical kernels that know no cvxupdate type.

The workflow below every stage:

1. :mod:`._checks` turns user input into validated, read-only arrays (or raises
   the package error the caller names);
2. :mod:`.factorization` factors a sparse symmetric matrix once (CHOLMOD,
   pardiso or SuperLU for SPD matrices, LU for indefinite ones) and solves many
   right-hand sides with it, raising one error for a singular matrix;
3. :mod:`._scaling` scales the columns of a least-squares matrix to unit norm;
4. :mod:`._gauss_newton` runs the one bounded, damped Gauss-Newton loop of the
   iterative methods (backtracking or Levenberg-Marquardt damping).
"""
