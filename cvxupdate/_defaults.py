"""Every tolerance and size limit of the package, one name per meaning.

Each stage imports what it uses from here; a test that changes a limit patches
the name in the module that uses it. The values are the package's defaults,
not options: the options a user sets are the keyword arguments of the entry
points.
"""

# ---- Input checks and factorizations ---------------------------------------------------------------------

#: Relative tolerance for symmetry: ``max|A - A^T| <= SYMMETRY_RTOL * max|A|``.
SYMMETRY_RTOL = 1e-8


#: A pivot below this fraction of the matrix's largest diagonal entry (or entry), or a solve
#: whose ``||x|| max|A_ii| / ||b||`` exceeds its inverse, counts as singular (SPD and LU alike).
SINGULAR_PIVOT_RTOL = 1e-12


#: Matrices up to this size get a dense null-space search when they are singular.
DENSE_DIAGNOSIS_LIMIT = 3000


#: Right-hand sides are solved in blocks of this many columns (bounds the dense workspace);
#: chosen by timing blocks of 8-64 columns at 10^5 and 10^6 DOF (``benchmarks/bench_large.py``).
BLOCK_COLUMNS = 32


#: At most this many row labels are listed in a singularity message.
MAX_LISTED = 30


# ---- The model -------------------------------------------------------------------------------------------

#: Groups are stored as COO (no length-n row pointers) when ``p * (n + 1)`` exceeds this.
COMPACT_GROUPS_LIMIT = 10_000_000


#: Relative tolerance of the check ``B_j^T diag(k_j) B_j == K_j``.
DEFORMATION_RTOL = 1e-10


#: Above this many DOFs, a non-diagonal mass matrix is not checked for
#: positive semidefiniteness (the check would need a dense eigensolution).
DENSE_MASS_CHECK_LIMIT = 2000


# ---- Modal data ------------------------------------------------------------------------------------------

#: Models up to this many DOFs get a dense eigensolution in :func:`normal_modes`.
DENSE_EIGEN_LIMIT = 2000


# ---- Correlation -----------------------------------------------------------------------------------------

#: Default MAC below which a measured and an analytical mode are not paired.
PAIRING_THRESHOLD = 0.7


#: A relative defect below this counts as consistent (round-off).
CONSISTENCY_RTOL = 1e-9


#: Kabe's acceptance check on measured modes: the largest off-diagonal term of
#: the normalized generalized mass matrix should stay below this (the paper's
#: simulated modes are built to it).
ORTHOGONALITY_LIMIT = 0.1


# ---- Reductions ------------------------------------------------------------------------------------------

#: ``Phi_a`` whose smallest singular value is below this fraction of its
#: largest cannot tell the retained modes apart at the test DOFs.
SEREP_RCOND = 1e-10


# ---- The stacked system and its identifiability ----------------------------------------------------------

#: A column-scaled singular value below this fraction of the largest one
#: counts as zero when the rank is judged.
RANK_RTOL = 1e-10


#: A group whose effect ``|theta0_j| ||L_j||`` on the equations is below this
#: fraction of the nominal forces ``||L diag(theta0)||`` is lost in round-off
#: (and in any measurement error): it is not identifiable.
INFLUENCE_RTOL = 1e-10


#: A group takes part in a null-space block when its row of the orthonormal
#: null-space basis (in column-scaled coordinates) is longer than this.
NULL_PARTICIPATION = 1e-6


#: Element deformations are multiplied in chunks of this many rows (bounds the workspace).
ELEMENT_CHUNK = 20_000


#: Two measured modes with a MAC above this are "the same mode" to the update.
COLLINEAR_MAC = 0.99


#: A unit mistake is reported when the given eigenvalues are, on the median over
#: the modes, more than ``UNIT_FAR`` times below the model's Rayleigh quotients
#: while the corrected ones are within a factor ``UNIT_NEAR`` of them.
UNIT_FAR = 8.0


UNIT_NEAR = 2.0


# ---- Solvers ---------------------------------------------------------------------------------------------

#: A bounded value whose distance to its bound changes ``L s`` by less than this
#: fraction of ``||r||`` is put on the bound and reported active.
ACTIVE_RESIDUAL_RTOL = 1e-8


#: The normal equations refuse a system whose ``cond(L^T L)`` (columns scaled)
#: exceeds this: fewer than about four correct digits would be left. Use "lstsq".
NORMAL_CONDITION_LIMIT = 1e12


#: Clarabel tolerances used unless ``solver_options`` overrides them: tighter
#: than Clarabel's defaults (1e-8), which the p-sized problem affords.
CLARABEL_TOLERANCES = {"tol_gap_abs": 1e-11, "tol_gap_rel": 1e-11, "tol_feas": 1e-11}


#: With the semidefinite cone of ``psd=``, Clarabel's interior point stops
#: earlier; these tolerances it reaches reliably.
CLARABEL_PSD_TOLERANCES = {"tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9, "tol_feas": 1e-9}


#: The cvxpy path rescales the problem so that ||b|| (the scaled right-hand side) lies in this range.
RHS_RANGE = (1.0, 1e4)


#: Up to this many groups the convex program keeps its whole data (the p x p
#: triangular factor of ``A``) as cvxpy Parameters: compiled once per shape and
#: re-solved for new data without recompiling (Monte Carlo trials). Above it the
#: factor as a Parameter compiles ever more slowly than the QP form
#: (``benchmarks/bench_convex.py``, "many groups"); the program is then the QP
#: ``z^T (A^T A) z - 2 (A^T b)^T z`` with the Gram matrix as a constant and only
#: the linear term, ``lam`` and the bounds as Parameters, compiled once per system.
PARAMETER_FACTOR_LIMIT = 64


#: An L1 change below this fraction of the largest one counts as zero in the
#: degrees of freedom of GCV.
L1_ZERO_RTOL = 1e-6


#: Points of the lam curve of an L1 fit (each one a convex solve).
L1_CURVE_POINTS = 25


#: Points of the closed-form Tikhonov lam curve.
TIKHONOV_CURVE_POINTS = 121


#: Added to the diagonal of a covariance from :func:`measurement_noise`, relative
#: to its mean diagonal, so that its Cholesky factor exists when ``K - lambda M`` is singular.
NOISE_JITTER = 1e-10


# ---- The entry points ------------------------------------------------------------------------------------

#: How many distinct failure messages a result keeps.
KEPT_MESSAGES = 5


#: Up to this many entries (p r^2) the reduced group matrices are kept, and each
#: trial's system is formed from them directly (Eq. 15-16); above, build_system.
REDUCED_TENSOR_LIMIT = 20_000_000


#: Step halvings of the line search before the iteration is declared stalled.
MAX_HALVINGS = 30


#: An iterative method's value within this fraction of ``max(|theta|, scale)`` of a bound is put
#: on it and reported active (the dynamic residual and sensitivity updating; see ``snap_to_bounds``).
ACTIVE_VALUE_RTOL = 1e-9


#: A residual norm at most this fraction of ``||K(theta) psi||`` is an exact fit: no other start is tried.
EXACT_FIT_RTOL = 1e-9


#: Two runs whose ends differ by more than this relative change ended at different stationary points.
STARTS_APART_RTOL = 1e-6


# ---- Peer methods ----------------------------------------------------------------------------------------

#: Levenberg-Marquardt damping: divided after a successful step, multiplied after
#: a rejected one (never below MIN_DAMPING then); above MAX_DAMPING the run has stalled.
DAMPING_DECREASE = 3.0


DAMPING_INCREASE = 4.0


MIN_DAMPING = 1e-8


MAX_DAMPING = 1e12


#: The relative-step stopping test applies only to steps damped by at most this.
STEP_TEST_DAMPING = 1e-2


#: Above this many entries in the constraint matrix, the minimum-norm solution
#: is found iteratively (LSMR) instead of by a dense SVD.
DENSE_CONSTRAINT_LIMIT = 4_000_000


#: The matrix methods (Kabe, Baruch, Berman-Nagy) refuse models larger than this:
#: their unknowns or their result are dense in the number of DOFs.
DENSE_METHOD_LIMIT = 5000


#: An entry of the corrected K counts as nonzero above this fraction of max|K|.
NONZERO_RTOL = 1e-10


#: Mass-orthonormality the formula needs when ``orthogonalize=False``.
ORTHONORMAL_TOL = 1e-6


# ---- Reports ---------------------------------------------------------------------------------------------

#: Model modes compared beyond the measured number, so that swapped modes still find their partner.
EXTRA_MODES = 4
