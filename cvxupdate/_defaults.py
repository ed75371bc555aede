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


#: Up to this many rows a CHOLMOD factorization reports its factor's nnz
#: (``factor.L()`` copies the factor out of CHOLMOD to count them).
FACTOR_NNZ_LIMIT = 20000


#: The DOFs named in a singularity message, by a dense search (up to DENSE_DIAGNOSIS_LIMIT):
#: an eigenvalue within this fraction of the largest ``|eigenvalue|`` is zero, and its
#: eigenvectors span the null space.
NULL_EIGENVALUE_RTOL = 1e-10


#: In that dense search, a DOF can move when its largest entry in those orthonormal eigenvectors exceeds this
#: (the DOF-level test; NULL_PARTICIPATION is the group-level one, on row lengths, of the identifiability check).
NULL_DOF_PARTICIPATION = 1e-6


#: Above DENSE_DIAGNOSIS_LIMIT, by one probe solve: the matrix is shifted by this fraction of
#: its largest diagonal entry and solved for a fixed random right-hand side ``b``.
PROBE_SHIFT_RTOL = 1e-13


#: A probe solution with ``shift ||x|| < PROBE_NULL_RTOL ||b||`` shows no near-null vector:
#: the matrix is indefinite rather than singular, and no DOFs are named.
PROBE_NULL_RTOL = 1e-7


#: A DOF whose entry of the probe solution exceeds this fraction of its largest entry can move.
PROBE_MOVING_RTOL = 1e-3


# ---- The model -------------------------------------------------------------------------------------------

#: The most DOFs of a model that cvxupdate builds from a size (the generators of cvxupdate.problems,
#: elements.free_dofs): a larger size is refused before any allocation, not attempted (the sparse
#: path is tested to 10^6 DOFs).
BUILD_DOF_LIMIT = 20_000_000

#: Groups are stored as COO (no length-n row pointers) when ``p * (n + 1)`` exceeds this.
COMPACT_GROUPS_LIMIT = 10_000_000


#: Relative tolerance of the check ``B_j^T diag(k_j) B_j == K_j``.
DEFORMATION_RTOL = 1e-10


#: Above this many DOFs, a non-diagonal mass matrix is not checked for
#: positive semidefiniteness (the check would need a dense eigensolution).
DENSE_MASS_CHECK_LIMIT = 2000


#: A non-diagonal mass matrix whose smallest eigenvalue is below ``-MASS_PSD_RTOL max|M_ii|``
#: is not positive semidefinite.
MASS_PSD_RTOL = 1e-10


#: A Frame3D without ``up`` takes the global y axis as its up vector when its unit axis has a
#: z component above this in magnitude (it lies nearly along z); otherwise the global z axis.
VERTICAL_AXIS_COSINE = 0.999


#: A Frame3D's ``up`` is parallel to the element when ``||up x axis||`` (unit axis) is at most
#: this fraction of ``||up||``.
PARALLEL_UP_RTOL = 1e-8


# ---- Modal data ------------------------------------------------------------------------------------------

#: Models up to this many DOFs get a dense eigensolution in :func:`normal_modes`.
DENSE_EIGEN_LIMIT = 2000


#: When K has no Cholesky factor (it is singular), the sparse eigensolution shift-inverts
#: about minus this fraction of ``max K_ii``.
SINGULAR_STIFFNESS_SHIFT = 1e-6


#: A computed eigenvalue at most this fraction of the largest computed one is zero:
#: a rigid-body mode or a mechanism.
RIGID_EIGENVALUE_RTOL = 1e-10


#: When K is singular, an eigenvalue at most this fraction of ``max K_ii / max M_ii`` (a lower
#: bound of lambda_max) is zero too; a slender boom's lambda_1 (1.5e-14 of it at 3,000 bays) stays above it.
RIGID_EIGENVALUE_FLOOR = 1e-15


#: :func:`normal_modes` signs each mode by its largest-magnitude entry; entries within this fraction of
#: that magnitude count as tied with it, and the first of them (in DOF order) decides. A symmetric truss's
#: modes have equal and opposite peaks that round-off alone told apart, differently on two CPUs.
MODE_SIGN_TIE_RTOL = 1e-6


# ---- Correlation -----------------------------------------------------------------------------------------

#: Default MAC below which a measured and an analytical mode are not paired.
PAIRING_THRESHOLD = 0.7


#: A relative defect below this counts as consistent (round-off).
CONSISTENCY_RTOL = 1e-9


#: Kabe's acceptance check on measured modes: the largest off-diagonal term of
#: the normalized generalized mass matrix should stay below this (the paper's
#: simulated modes are built to it).
ORTHOGONALITY_LIMIT = 0.1


#: Shapes whose normalized generalized mass matrix has a smallest eigenvalue at most this
#: fraction of its largest are linearly dependent in the mass inner product: not orthogonalized.
DEPENDENT_SHAPES_RTOL = 1e-12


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


#: Above this many bytes for Guyan's dense ``(n, r)`` T, the element assembly of a Guyan fit solves T a
#: block of columns at a time and never stores it (2.2 GiB at 10^6 DOFs and r = 300; issue 15).
TRANSFORM_BYTES_LIMIT = 2**30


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


#: When Clarabel fails or ends inaccurate at the tolerances above (and the user gave none),
#: the convex path solves again with Clarabel's own (1e-8), then with these, and says so in
#: the message: noisy L1 fits on a 120-DOF braced frame failed at 1e-11 and all solved at
#: 1e-6 (issue 18, class 16).
CLARABEL_RETRY_TOLERANCES = {"tol_gap_abs": 1e-6, "tol_gap_rel": 1e-6, "tol_feas": 1e-6}


#: Clarabel's own iteration limit (its ``max_iter`` default): a failed solve is advised to raise
#: ``max_iter`` only when it used them all.
CLARABEL_MAX_ITER = 200


#: ``psd=eps`` above this multiple of the largest nominal stiffness coefficient ``max|K(theta0)_ij|``
#: is refused: the LMI ``K_R(theta) >= eps I`` would ask the update to stiffen the model that much,
#: and at 1e200 times it Clarabel panicked instead of answering (issue 18, class 1).
PSD_EPS_LIMIT = 1e6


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


#: The L1 lam curve spans these powers of ten times the lam above which the solution is ``z = 0``.
L1_CURVE_DECADES = (-6, 0)


#: Points of the closed-form Tikhonov lam curve.
TIKHONOV_CURVE_POINTS = 121


#: The Tikhonov lam curve spans these powers of ten times ``||A||_2^2``.
TIKHONOV_CURVE_DECADES = (-12, 1)


#: GCV divides by ``(q - df)^2``: a lam of the Tikhonov curve whose ``q - df`` (a sum of filter factors,
#: so judged to round-off) is at most this has GCV = inf. The L1 curve's df is a count: it tests ``> 0``.
GCV_SPARE_MIN = 1e-12


#: Brent's search for the discrepancy-principle lam stops when ``log(lam)`` is known to this.
DISCREPANCY_LOG_LAM_XTOL = 1e-10


#: The first-order covariance of the estimate is not reported when ``cond(H)`` exceeds this.
COVARIANCE_CONDITION_LIMIT = 1e14


#: ``sigma^2 = ||A z - b||^2 / (q - df)`` is estimated only when ``q - df`` exceeds this
#: (the same meaning as GCV_SPARE_MIN, for the covariance of the estimate; each keeps its value).
SIGMA_SPARE_MIN = 1e-9


#: The symmetry test of SYMMETRY_RTOL, for a covariance given to :func:`weights.covariance`: the same
#: test at its own, tighter value, kept (a looser one would accept covariances refused now); the
#: whitening's Cholesky factor reads only the lower triangle, so an asymmetry would go unreported.
COVARIANCE_SYMMETRY_RTOL = 1e-10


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


#: Sensitivity updating puts a value within this fraction of ``max(|theta|, |theta0|)`` of a bound
#: on that bound and reports it active (``snap_to_bounds`` with ``value_tolerance``).
SENSITIVITY_ACTIVE_RTOL = 1e-9

#: The dynamic residual puts a value within this fraction of ``max(|theta|, 1)`` of a bound on
#: that bound and reports it active (``snap_to_bounds`` with ``value_tolerance``).
DYNAMIC_RESIDUAL_ACTIVE_RTOL = 1e-10


#: A residual norm at most this fraction of ``||K(theta) psi||`` is an exact fit: no other start is tried.
EXACT_FIT_RTOL = 1e-9


#: Two runs whose ends differ by more than this relative change ended at different stationary points.
STARTS_APART_RTOL = 1e-6


#: A Gauss-Newton run whose parameter grows past this multiple of its nominal (or start) magnitude has
#: diverged (the residual falls toward a limit as the parameter runs away): never reported optimal.
DIVERGED_FACTOR = 1e8


#: The exact path (``reduction="dynamic"``): the expansions of the unmeasured DOFs have converged
#: when every relative preconditioned residual ``||K_dd^{-1} rho_i|| / ||u_i||`` is at most this, and,
#: times the condition number of the scaled Jacobian (the factor by which it enters theta), at most
#: CONDENSATION_THETA_RTOL.
CONDENSATION_EXPANSION_RTOL = 1e-11
CONDENSATION_THETA_RTOL = 1e-9


#: ... or when that error did not halve in this many subspaces and is below CONDENSATION_ROUNDOFF
#: (round-off of the residual's evaluation: the expansions cannot improve).
CONDENSATION_STAGNATION = 2


#: The largest expansion error a stagnating exact path may still report as converged.
CONDENSATION_ROUNDOFF = 1e-9


#: An exact-path result that did not converge says why where the lowest eigenvalue of the model with the
#: test DOFs fixed (its Ritz value in the subspace) lies below this many times the highest measured one: in
#: the band the condensations have poles between the start and the solution (30 test DOFs on the
#: 96,000-DOF truss: 0.44 times, the run ended 5 off); just above it the expansions converge slowly (the
#: 998,400-DOF truss with 300 test DOFs: 1.55-1.57 times, not converged; 60 test DOFs on the 96,000-DOF
#: truss: 2.06 and 2.15 times at p = 6 and 20, stopped at the expansions' round-off 2.2e-8 and 8.5e-9 off;
#: the benchmark's 300 on it: 41-67 times, exact; benchmarks/bench_few_test_dofs.py).
CONDENSATION_NEAR_BAND = 3.0


#: The direct elimination reports this many of the lowest eigenvalues of the model with the test DOFs fixed
#: at its result (a shift-invert eigensolution about zero: one factorization of ``K_dd(theta)``), for the
#: report and the warning the subspace path takes from its Ritz values.
CONDENSATION_FIXED_INTERFACE_MODES = 6


#: ... to this relative accuracy (ARPACK's ``tol``): a diagnosis, read to three digits. On the 96,000-DOF
#: benchmark truss (lowest ratios 41.4, 54.2, 69.1) ARPACK took 21 single-vector solves at 1e-6 where full
#: accuracy took 44 (22 ms each, beside the factorization's 0.3-0.6 s), the ratios the same to 1e-8.
CONDENSATION_FIXED_INTERFACE_RTOL = 1e-6


#: A trial theta of the exact path whose reduced fixed-interface eigenvalue lies within this fraction of
#: the largest of a measured eigenvalue is a pole of that mode's condensation: refused, the step shortened.
CONDENSATION_POLE_RTOL = 1e-12


#: The exact path's workspace for products with its new vectors: the orthonormalization's in place, a
#: block of rows at a time, and the sparse ones with a column-major block, a few columns at a time (SciPy
#: copies a block that is not row-major whole first), each block copied at most this many bytes (the
#: loop's growths, about 30 vectors, fit whole at 10^6 DOFs: one pass over each sparse matrix).
CONDENSATION_BLOCK_BYTES = 256 * 2**20


#: The exact path takes a Gauss-Newton step only where its subspace holds the expansions to this
#: fraction of the last step (a relative change of theta) over the Jacobian's condition number (the
#: factor by which the subspace's error enters theta); elsewhere the subspace grows first. The first
#: step counts the last as CONDENSATION_TRUST.
CONDENSATION_FORCING = 0.1


#: Preconditioned Krylov vectors per mode added to the exact path's subspace in each of its iterations.
CONDENSATION_KRYLOV_STEPS = 1


#: Before each Gauss-Newton step the exact path grows its subspace by the expansions' preconditioned
#: derivatives along the step and along this many of the equilibrated Jacobian's weakest directions (its
#: right singular vectors of the smallest singular values), one vector per mode each: the Galerkin
#: Jacobian is exact along a direction only where the subspace holds the expansions' derivative along it,
#: and an error along a weak direction enters the step divided by its singular value.
CONDENSATION_WEAK_DIRECTIONS = 2

#: ... only where the lowest fixed-interface Ritz value lies between the band's top and this many times
#: it, where the expansions converge slowest (by about that ratio's inverse per growth). Measured (issue
#: 15, RESULTS.md "Near the band"): at 1.57 (the 998,400-DOF truss) the run ended 1.6e-6 off instead of
#: 0.35; at 2.06, 2.15 and 2.56 (60 test DOFs on the 96,000-DOF truss, the 100,800-DOF plate) it took fewer
#: steps but as much or more time (up to twice); in the band (0.44: 30 test DOFs) 6 times the time and 250
#: off instead of 5 (neither near the answer).
CONDENSATION_WEAK_BAND = 2.0


#: Before its first step the exact path grows its subspace at the start until the expansions there are
#: this accurate (relative), in at most CONDENSATION_START_STEPS block solves. Loose: theta moves on
#: anyway, and on the benchmark truss (9,600 DOFs, p = 6 and 100) 1e-8 cost 2-4 more growths for the
#: same number of subspaces and the same final error.
CONDENSATION_START_RTOL = 1e-2
CONDENSATION_START_STEPS = 8


#: ``elimination="auto"`` takes the direct elimination on models with at most this many unmeasured DOFs
#: (``benchmarks/bench_elimination_size.py``: there its factorizations are cheap; with noisy modes that the
#: model reproduces it was 2.3-74 times faster than the subspace and stationary where the subspace did not
#: converge; with exact modes at 10^4 DOFs at most 2.5 times slower, seconds; where the noise swamps the
#: data neither converged, the direct elimination in 24-113 s, the subspace in 0.2-2.4 s).
CONDENSATION_DIRECT_MAX_DOFS = 10_000

#: ``elimination="auto"`` takes the iterative elimination (where ``p m > r``) on models of at most this many
#: unmeasured DOFs: measured on the benchmark's 10^5-DOF models (the lowest eigenvalue with the test DOFs fixed
#: 3.5-100 times the highest measured one); on the 998,400-DOF truss at p = 100 (that ratio 1.57, where each
#: mode's operator and the shift's Jacobian are off by up to half) it had not finished after 46 minutes and
#: was stopped, where the subspace path ends in 35.
CONDENSATION_ITERATIVE_MAX_DOFS = 200_000
#: ... and with at least as many groups as test DOFs only where there are this many times as many: on the 96,000-DOF
#: truss with r = 300 (RESULTS.md, "The iterative elimination refreshed") its refreshed steps converged at p = 1000
#: in 13.6 floors (the direct elimination 81), but crept at p = 300 (29 steps to 2.8e-3, 122 floors, where the direct
#: elimination took 7 steps to 4.1e-8 in 100) and had not finished after 11 minutes at p = 600.
CONDENSATION_ITERATIVE_GROUPS_RATIO = 3
#: ... and gives it up for the subspace where a mode's conjugate gradients take more than this many iterations
#: in one evaluation: on the 10^5-DOF benchmarks with exact modes they took 1-11; with noisy modes that the data
#: do not determine (the truss at p = 100) theta wandered far from the nominal values, 56 iterations on
#: average, 8 steps in 49 s, where the subspace gives its warned result in 13.5 s (with this limit at 30 the
#: default took 31.8 s there, the subspace's result).
CONDENSATION_CG_AUTO_ITER = 20

#: The direct elimination stops (stalled, saying why) where its last this many Gauss-Newton steps were no
#: smaller than the smallest before them and the residual norm moved by at most CONDENSATION_ROUNDOFF_FLAT of
#: itself over them: the steps are at the round-off of the residual's evaluation.
CONDENSATION_ROUNDOFF_STEPS = 3
CONDENSATION_ROUNDOFF_FLAT = 1e-10

#: The iterative elimination (``elimination="iterative"``): each mode's expansion has converged where its
#: preconditioned residual ``||K_dd^{-1} rho_i||`` is at most CONDENSATION_CG_RTOL of ``||u_i||``; the duals of
#: the exact gradient to CONDENSATION_DUAL_CG_RTOL; an evaluation whose conjugate gradients take more than
#: CONDENSATION_CG_MAX_ITER iterations is undefined (as at a pole). On the benchmark's 10^5-DOF models they took
#: 1-11 iterations per evaluation, each from the last expansions. Each column stops at its own tolerance (a
#: converged column is not iterated on): at 1e-12 the residual's evaluation error then stayed above its
#: round-off stop and the 96,000-DOF truss at p = 100 took 12 steps and ended 7.1e-8 off, where 1e-13 took 9
#: and 1.2e-9 (2.5 % more solves).
CONDENSATION_CG_RTOL = 1e-13
CONDENSATION_DUAL_CG_RTOL = 1e-12
#: ... and the duals (the exact gradient's correction) are solved only where the residual norm fell by less than
#: CONDENSATION_DUAL_FALL since the last Jacobian, and is above CONDENSATION_DUAL_ROUNDOFF times its round-off.
CONDENSATION_DUAL_FALL = 0.1
CONDENSATION_DUAL_ROUNDOFF = 1e3
#: ... and its report of the model with the test DOFs fixed (``details["fixed_interface"]``): the lowest
#: CONDENSATION_FIXED_INTERFACE_LOBPCG_VECTORS Ritz values by LOBPCG, preconditioned by its factorization, in at most
#: this many iterations, to a residual ``||K_dd x - mu M_dd x||`` (``x`` M-normalized) of this fraction of
#: ``lambda_max sqrt(max M_dd)`` (the full eigensolution where they lie below CONDENSATION_NEAR_BAND times the
#: highest measured eigenvalue, or LOBPCG fails). Each Ritz value is then within about this fraction squared of
#: ``lambda_max^2`` over its gap to the next eigenvalue of the true one, above it; measured 2e-5 (relative) on the
#: 100,800-DOF plate. (The tolerance was 1e-4 absolute until December 2026: 0.3 of that scale on that plate and
#: 600 times it on the 96,000-DOF truss, where the report was 2.4e-3 off; a model in other units got another.)
#: At most 10 iterations: the block's higher vectors converge slowly where their eigenvalues cluster (on the
#: 96,000-DOF truss at 88.4 and 88.9 times the highest measured one, 40 iterations and 1.4 s, half a floor, did not
#: reach the tolerance), and the values stay upper bounds, the lowest the first to settle.
CONDENSATION_FIXED_INTERFACE_LOBPCG_VECTORS = 3
CONDENSATION_FIXED_INTERFACE_LOBPCG_RTOL = 0.1
CONDENSATION_FIXED_INTERFACE_LOBPCG_ITER = 10
#: ... and where a run misses that tolerance its lowest value is trusted only above this many times the threshold
#: below which the full eigensolution runs (an upper bound, and far from the factored values ten iterations left
#: it 8-12 % high in one experiment); the series' bound is formed only from a run that met it.
CONDENSATION_FIXED_INTERFACE_UNCONVERGED = 2.0
CONDENSATION_CG_MAX_ITER = 200
#: ... its one factorization is of ``K_dd - sigma M_dd`` at the nominal values and its Jacobian that shift's
#: adjoint, with sigma this fraction of the highest measured eigenvalue (a shift in the band: each mode's
#: preconditioned operator and Jacobian are off by about ``|lambda_i - sigma| / (mu_1 - sigma)``, where ``sigma = 0``
#: leaves ``lambda_i / mu_1``).
CONDENSATION_CG_SHIFT = 0.5
#: ... and where a Jacobian is asked for at a theta more than this (relative, in any group) from the values its
#: factorization was formed at, it factors ``K_dd(theta) - sigma M_dd`` there and forms the adjoint again (one
#: factorization and ``r`` solves). On the 96,000-DOF benchmark truss at p = 1000 (RESULTS.md, "The iterative
#: elimination refreshed") the adjoint kept at the nominal values stalled 1.4e-3 off after 24 steps (the
#: chord's Jacobian off by theta's distance, 10-25 %, amplified in the weakly determined directions); refreshed at
#: 1 % it took the direct elimination's 6 steps, 4 of them refreshed, at 3 %: 7 steps, 3 refreshed.
CONDENSATION_ADJOINT_REFRESH = 0.01
#: ... and its adjoint's Neumann series in ``lambda_i - sigma`` is carried to this order (``r`` solves per term, once).
#: On the 100,800-DOF plate at p = 1000 the second order took 11 steps for the first's 13 (2.9e-9 and 7.6e-9 off),
#: in the same time (17.0 and 16.7 floors, one run each): its steps' tail still converged about tenfold per step.
CONDENSATION_ADJOINT_ORDER = 1
#: ... where that term is worth its solves: where the zeroth-order term's error bound,
#: ``max_i |lambda_i - sigma| / (mu_1 - sigma)`` with ``mu_1`` the lowest eigenvalue with the test DOFs fixed at the
#: nominal values (LOBPCG's Ritz value, as ``details["fixed_interface"]``'s), is above this. Measured at p = 1000
#: (RESULTS.md, "The adjoint's series by the fixed-interface gap"): on the 96,000-DOF truss (a bound of 0.0099)
#: without the term the same 7 steps in 8.3-9.9 floors for 11.8; on the 100,800-DOF plate (0.19) 15 steps for 13.
CONDENSATION_ADJOINT_SERIES_RTOL = 0.05
#: ... but only where the residual fell by less than 1 / CONDENSATION_REFRESH_FALL since the last evaluation with a
#: Jacobian (trial points included): where it falls faster the adjoint it has contracts it well enough. Measured
#: with the refinement forced at p = 100 on the 96,000-DOF truss (the chord contracted 7.8-14 times per step, 9
#: steps; refreshing at every Jacobian took 6 steps and 3 refreshes, 1.3-1.4 times as long; with this rule 9 steps
#: and 1 refresh); at p = 1000 it fell 3.3 and 4.8 times in the first steps.
CONDENSATION_REFRESH_FALL = 0.2
#: An iterative result that says it converged with a residual above CONDENSATION_ROUNDOFF_SPREAD times its round-off
#: is checked once against the exact gradient: where the Gauss-Newton step with it moves a group by more than this
#: (relative), it is not converged. On the 96,000-DOF truss at p = r = 300 the refreshed chord settled 2.8e-3 off
#: with a relative residual of 1.4e-11 (below the duals' CONDENSATION_DUAL_ROUNDOFF) and said it converged.
CONDENSATION_CHORD_STATIONARY = 1e-5

#: Where the subspace elimination chosen by ``elimination="auto"`` did not converge, the direct elimination
#: goes on from its result, for at most CONDENSATION_FALLBACK_STEPS steps, on models with at most this many
#: unmeasured DOFs. From near the answer its steps converge fast where the subspace's had stalled; each
#: costs a factorization per mode (about 3.5 minutes for ten modes at 998,400 DOFs, where the subspace's
#: result was 1.7e-6 off and three direct steps from 2e-6 off came to 2.7e-7).
CONDENSATION_FALLBACK_MAX_DOFS = 2_000_000
CONDENSATION_FALLBACK_STEPS = 5
#: ... and only where the data are reproduced to this relative condensation residual (``residual_norm`` over
#: ``||K_aa(theta) phi||``), as exact or nearly exact modes are: Gauss-Newton's steps converge fast where the
#: residual is small and slowly where it is not, whatever the elimination. The runs the fallback was made for
#: stopped at 5e-8 and 2e-13 (truss booms of 30,000 DOFs, exact modes); noise of 0.3 % on every shape entry
#: left 7e-4 (a 540-DOF truss), 1 % of each mode's peak 0.85-1.5 % (the plate, 3 x 10^4 to 10^5 DOFs). There
#: the direct elimination's steps crept to their limit (50 steps in 113-649 s, RESULTS.md, "Which
#: elimination by model size"), and its five cost most of the 11 minutes the default took on the noisy
#: 10^5-DOF plate at p = 100. The same limit decides whether an iterative run that did not converge is
#: handed to the subspace.
CONDENSATION_FALLBACK_RESIDUAL = 1e-4


#: One Gauss-Newton step of the exact path may move each group value by at most this fraction of its size.
CONDENSATION_TRUST = 0.25

#: ... shrunk by 4 each time a step, judged again once the subspace holds the expansions where it led,
#: raised the residual; below this radius no step is left (stalled).
CONDENSATION_MIN_TRUST = 1e-8


#: The exact path's Gauss-Newton runs stop when the condensation residual is at most this fraction of
#: ``||K_aa(theta) phi||``, the size of the terms that cancel in it: near its round-off (about 1e-14 of it
#: on the benchmark truss), where no step can lower it reliably and backtracking only spends evaluations.
#: 1e-13 stopped the 96,000-DOF truss at p = 100 with theta 2e-8 off; 2e-14, 1.5e-9.
CONDENSATION_RESIDUAL_ROUNDOFF = 2e-14
#: ... an estimate good to about this factor in the cost (the residual's round-off grows with the model: 4e-14
#: to 6e-14 of its terms on the 998,400-DOF truss): where the cost is at most this times the squared stop,
#: a Gauss-Newton step whose own linear model gains at most the squared stop is not tried (converged at
#: round-off). There the direct steps after the subspace took about 130 s per evaluation, nine of them halvings
#: that the cost and the gradient, both round-off, refused while theta stayed 4.9e-7 to 6.1e-7 off.
CONDENSATION_ROUNDOFF_SPREAD = 10.0


#: The exact path projects each group on runs of the rows it reaches: a gap of more rows than this
#: starts a new run (a wider gap costs more zero rows in the product than a new run costs).
CONDENSATION_RUN_GAP = 64


#: The exact path's subspace (its basis, the element strains where they are kept, and its ``p + 1``
#: reduced group matrices: ``8 (n_d q + 2 (p + 1) q (q + r))`` bytes and more while it grows) stops growing,
#: with a warning, where the next growth would take more than this fraction of the memory the process may
#: use (the machine's, or its control group's limit): with p = 1000 groups on the 96,000-DOF benchmark
#: truss the run passed 20 GiB of this 24 GiB machine after 22 minutes, still growing.
CONDENSATION_MEMORY_FRACTION = 0.5
#: ... and, before it stops, the subspace is compressed to this fraction of its vectors, keeping the
#: expansions and the lowest Ritz vectors of the model with the test DOFs fixed (a thick restart).
CONDENSATION_RESTART_KEEP = 0.5
#: The limit in bytes where the system does not report its physical memory.
CONDENSATION_MEMORY_FALLBACK = 8 * 2**30


#: The exact path forms its reduced group matrices from the element strains only where the elements give
#: each group's ``K_dd`` to this fraction, relative, on a random probe: a model's element data need match its
#: group matrices only to ``DEFORMATION_RTOL``, and a mismatch of 4e-11 left the run 1e-6 off, not converged.
CONDENSATION_STRAIN_RTOL = 1e-13


#: ... and orthogonalized against the basis once more when a kept singular value is below this (the
#: division by it amplifies the round-off left along the basis by its inverse).
CONDENSATION_REORTHOGONALIZE = 1e-3


#: A new direction of the exact path's subspace is dropped below this singular value (of unit columns).
CONDENSATION_BASIS_DROP_RTOL = 1e-10


#: The exact path warns where its condensation residual at the estimate exceeds this fraction of the
#: size of its terms (``||K_aa(theta) phi||``): the data are not reproduced there (exact modes leave
#: round-off; 1 % shape and 0.1 % eigenvalue noise left 2e-4 to 6e-4 on Problem 2, five draws), a local
#: minimum or a model that cannot reproduce them.
CONDENSATION_RESIDUAL_WARN = 0.05


#: One-shot TAM fits warn (naming ``reduction="dynamic"``) when the relative dynamic residual of their
#: expanded modes in the updated full model exceeds this.
REDUCTION_ERROR_WARN = 1e-3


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


#: LSMR's stopping tolerances (``atol`` and ``btol``) for that minimum-norm solution.
LSMR_TOL = 1e-14


#: LSMR's iteration limit for that solution, per unknown.
LSMR_ITERATIONS_PER_UNKNOWN = 10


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


#: White and Maytum leave out groups below this share of strain energy (%) in every mode
#: used, in the paper comparison (the paper leaves out s2 of Problem 1 by this reading of Table 5).
WHITE_MAYTUM_ENERGY_CUTOFF = 1.0


# ---- FE exports (cvxupdate.io.groups_from_*) ----------------------------------------------------------------

#: A difference of two exports (or a set's matrix) whose entries are all below this fraction of
#: max|K_nominal| is noise: the printed digits of the exports (CalculiX writes 14, matching to
#: about 1e-13), so the element set has no effect. Smaller entries of a difference are dropped.
FE_DIFFERENCE_RTOL = 1e-9


#: A group matrix built from exports is positive semidefinite when its smallest eigenvalue is at
#: least ``-FE_PSD_RTOL`` times its largest.
FE_PSD_RTOL = 1e-8


#: Group matrices up to this size are checked for definiteness densely (eigvalsh); larger ones
#: by a Lanczos estimate of the smallest eigenvalue.
FE_PSD_DENSE_LIMIT = 2000

# ---- file readers (issue 18) ----

#: TOML integers are 64-bit signed (the TOML 1.0 specification); Python's parser returns
#: longer ones, which the problem file refuses, naming the key.
TOML_INT_MIN, TOML_INT_MAX = -(2**63), 2**63 - 1

#: The largest number of rows or columns a matrix file may declare. The CSR row pointer of a
#: matrix this size alone takes 800 MB; cvxupdate is tested to 10^6 DOFs. Checked from the
#: file's header, before anything is allocated.
MATRIX_DIMENSION_LIMIT = 10**8

#: An ``.npz`` member may declare at most this many bytes per byte of the archive (deflate
#: expands at most about 1032 times), so a forged header cannot make numpy allocate more.
NPZ_EXPANSION_LIMIT = 1100


# ---- Noise, the Cramer-Rao bound and the maximum-likelihood refinement (issue 16) ------------------------

#: The maximum-likelihood refinement's trust region: no step changes a group by more than this
#: fraction of ``max(|start|, |theta0|)`` (the parameter scaling), whatever the damping.
ML_TRUST_RADIUS = 0.5

#: The refinement stops when the relative step (in those units) is at most this ...
ML_STEP_TOL = 1e-7

#: ... or when an accepted step lowers the objective by at most this fraction of it ...
ML_COST_RTOL = 1e-10

#: ... or when the Gauss-Newton step from the accepted point would lower the objective (a chi-square:
#: twice the negative log-likelihood) by at most ML_DECREASE_ATOL and by at most ML_DECREASE_RTOL of
#: it: the step would move each value by at most sqrt(ML_DECREASE_ATOL) = 1e-3 of its standard deviation
#: (its length in the Fisher metric), far below the data's resolution, and the objective's own round-off (about
#: 1e-8 of it on the 10^5-DOF benchmark, from the eigensolutions) would hide its decrease. The relative
#: test keeps an exact fit of exact data (objective near zero) converging to round-off.
ML_DECREASE_ATOL = 1e-6
ML_DECREASE_RTOL = 1e-6

#: A covariance from the noise model (the bound at the solution, or the sandwich) whose standard
#: deviation of a group exceeds this fraction of ``max(|theta|, |theta0|)`` is warned: so wide, the
#: first-order (linearized) covariance need not describe the estimate's spread (the modes are
#: nonlinear in theta, and a group may be driven through zero). Measured on one structure
#: (``benchmarks/bench_weak_groups.py``: a 270-DOF truss, 40 refinements per noise level): every group
#: whose bound was at most 26 % of its value had an RMSE of 0.83-1.17 bounds; at 38 % and above, 1.4-15.
WEAK_GROUP_SD_RTOL = 0.3

#: At most this many accepted Gauss-Newton steps of the refinement.
ML_MAX_ITER = 50

#: The refinement's starting Levenberg-Marquardt damping ``mu``.
ML_DAMPING = 1e-3

#: A refinement that stalls at an objective of at most this per residual fits the data exactly
#: (the stall is round-off): it counts as converged.
ML_EXACT_COST = 1e-16

#: A refined fit whose objective exceeds its degrees of freedom by more than this many standard
#: deviations of that chi-square is taken for a local minimum: the refinement's other starts are run.
ML_CHI2_SIGMAS = 5.0

#: cu.monte_carlo hands its trials to the executor in chunks of this many (one task each).
MC_CHUNK_TRIALS = 25

#: Up to this many DOFs the output-error evaluations (the bound, the refinement) keep the model's
#: matrices dense and solve the eigenproblem densely, with no sparse assembly per evaluation.
ML_DENSE_LIMIT = 400

#: The refinement's Levenberg-Marquardt damping past which no step is left (Marquardt-scaled: a step
#: of about 1/mu of the Gauss-Newton step); lower than MAX_DAMPING so that a stall is found in few trials.
ML_MAX_DAMPING = 1e8

#: A refinement that stalls right after a step that lowered its objective by at most this fraction
#: has converged (round-off is all that is left to reduce).
ML_STALL_RTOL = 1e-6

#: A refinement descent still above ML_STUCK_FACTOR x the implausible objective after
#: ML_STUCK_STEPS steps, and slow, is in a wrong basin: it is given up for the next start.
ML_STUCK_STEPS = 20
ML_STUCK_FACTOR = 10.0

#: Above ML_DENSE_LIMIT DOFs the output-error evaluations take the eigenvector derivatives from the
#: computed modes plus the iterated static correction of the truncated ones (the eigensolver's factorization
#: of K(theta)) instead of one bordered sparse LU per mode: on a 9,600-DOF truss 0.4-0.8 s against 29-50 s
#: an evaluation. The series is summed until a term changes no derivative by more than MODAL_DERIVATIVE_RTOL:
#: a bound or a Gauss-Newton step needs no more digits, and each one costs a block solve of m p columns
#: (to 1e-8, the Cramer-Rao bound of the 10^5-DOF benchmark cases took 2-6 times as long, and came out the same).
MODAL_DERIVATIVE_RTOL = 1e-4
MODAL_DERIVATIVE_MAX_TERMS = 40
#: Two computed eigenvalues closer than this (relative to the largest) are one repeated eigenvalue: the
#: eigenvector of either has no unique derivative.
REPEATED_EIGENVALUE_RTOL = 1e-12

#: ... and an executor gets at most this many chunks (larger ones when there are more trials).
MC_MAX_TASKS = 16
ML_STUCK_RTOL = 0.02

#: The bounded Gauss-Newton and Levenberg-Marquardt steps use BVLS up to this many parameters and SciPy's
#: trust-region reflective method above it (BVLS's active-set loop grows with the square of their number).
BVLS_MAX_PARAMETERS = 200
#: A least-squares triangle of order p is solved by back substitution where LAPACK's estimate of its reciprocal
#: (1-norm) condition number is above LSTSQ_TRIANGLE_MARGIN * p**2 * eps, else by numpy.linalg.lstsq. The 2-norm
#: condition number is at most p times the 1-norm one, which the estimate undershoots by rarely more than ten:
#: above that threshold every singular value is above 10 p eps (relative to the largest), ten times the p eps
#: below which lstsq on the triangle drops one, so both give the same solution to round-off.
LSTSQ_TRIANGLE_MARGIN = 100.0


#: Where the first Gauss-Newton step of the exact path's direct elimination would move a group by more than
#: CONDENSATION_TRUST of its nominal value, its steps are iteratively regularized toward the nominal values
#: (``min ||e + J d||^2 + alpha ||(theta + d - theta0) / theta0||^2``), starting from the smallest ``alpha`` that
#: keeps that step within the trust region, and ``alpha`` falls by this factor after each step (on the
#: 9,600-DOF truss at p = 1000 the plain steps crept 0.15 off; regularized, with the release, 6 steps to
#: 5.7e-9, and from nominal values 15 % and 30 % farther off 8 and 10 steps (to 4.5e-9 and 4.9e-9), where a
#: tenfold decay took 8, 12 and 17 (to 5.8e-9, 3.5e-9 and 3.5e-9); at 96,000 DOFs, in one run, 6 steps and 153.9 s
#: for 8 and 199.7 s; benchmarks/RESULTS.md, "Many groups") ...
CONDENSATION_PRIOR_DECAY = 0.01

#: ... until it is below this fraction of ``||J diag(theta0)||_2^2`` at the first step, where it is dropped.
CONDENSATION_PRIOR_FLOOR = 1e-18

#: ... or until the plain Gauss-Newton step moves no group by more than this fraction of its nominal value,
#: where the prior is dropped: from there plain Gauss-Newton converges quadratically, where the falling
#: weight would take one digit per step.
CONDENSATION_PRIOR_RELEASE = 1e-2
