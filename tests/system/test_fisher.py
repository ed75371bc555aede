"""The noise model, the Fisher information and the Cramer-Rao bound (cvxupdate.system._fisher, _noise)."""

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.elements import Spring, assemble
from cvxupdate.reduction import resolve_reduction
from cvxupdate.system import equation_error_covariance


def random_structure(seed):
    """A spring chain of 5-7 masses with ground springs, its springs in 3 or 4 random groups."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 8))
    p = int(rng.integers(3, 5))
    names = [f"g{j}" for j in range(p)]
    springs = [Spring(names[j % p], i, i + 1) for j, i in enumerate(range(n - 1))]
    springs += [Spring(names[int(rng.integers(0, p))], 0), Spring(names[int(rng.integers(0, p))], n - 1)]
    masses = rng.uniform(0.5, 2.0, n)
    model = assemble(springs, masses, {name: float(rng.uniform(5.0, 20.0)) for name in names})
    theta = np.array(model.nominal) * rng.uniform(0.7, 1.3, p)
    return model, theta, rng


def mean_vector(model, theta, scales, dofs, m):
    modes = cu.normal_modes(model, theta, n_modes=m)
    return np.concatenate([modes.eigenvalues, (np.array(modes.shapes)[dofs] * scales).ravel(order="F")])


def finite_difference_fisher(model, theta, scales, dofs, m, information_weight):
    """F of theta with the scales c eliminated (Schur complement), from central differences of the mean."""
    p = theta.size
    columns = []
    for j in range(p):
        step = 1e-5 * theta[j]
        up, down = theta.copy(), theta.copy()
        up[j] += step
        down[j] -= step
        difference = mean_vector(model, up, scales, dofs, m) - mean_vector(model, down, scales, dofs, m)
        columns.append(difference / (2 * step))
    shapes = np.array(cu.normal_modes(model, theta, n_modes=m).shapes)[dofs]
    for i in range(m):  # d mean / d c_i
        column = np.zeros(m + dofs.size * m)
        column[m + i * dofs.size : m + (i + 1) * dofs.size] = shapes[:, i]
        columns.append(column)
    jacobian = np.column_stack(columns)
    full = jacobian.T @ information_weight @ jacobian
    a, b, d = full[:p, :p], full[:p, p:], full[p:, p:]
    return a - b @ np.linalg.solve(d, b.T)


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("full_covariance", [False, True])
def test_fisher_information_equals_finite_differences(seed, full_covariance):
    model, theta, rng = random_structure(seed)
    n = model.n_dof
    m = 3
    dofs = np.sort(rng.choice(n, size=n - 1, replace=False))  # test DOFs only: one DOF unmeasured
    scales = rng.uniform(0.5, 3.0, m) * rng.choice([-1.0, 1.0], m)
    modes = cu.normal_modes(model, theta, n_modes=m)
    data = cu.ModalData(np.array(modes.shapes)[dofs] * scales, modes.eigenvalues, dofs=dofs)
    r = dofs.size
    if full_covariance:
        factors = rng.standard_normal((m, r, r)) * 0.01
        shape_cov = np.einsum("mij,mkj->mik", factors, factors) + 1e-4 * np.eye(r)
        eig_cov = np.diag((0.01 * modes.eigenvalues) ** 2)
        noise = cu.NoiseModel(eigenvalue_covariance=eig_cov, shape_covariance=shape_cov)
    else:
        noise = cu.NoiseModel(frequency=0.004, shapes=0.02)
        peaks = np.abs(data.shapes).max(axis=0)
        eig_cov = np.diag((2 * 0.004 * modes.eigenvalues) ** 2)
        shape_cov = np.stack([np.eye(r) * (0.02 * peak) ** 2 for peak in peaks])
    covariance = np.zeros((m + r * m, m + r * m))
    covariance[:m, :m] = eig_cov
    for i in range(m):
        covariance[m + i * r : m + (i + 1) * r, m + i * r : m + (i + 1) * r] = shape_cov[i]
    expected = finite_difference_fisher(model, theta, scales, dofs, m, np.linalg.inv(covariance))
    computed = cu.fisher_information(model, data, noise, theta=theta)
    np.testing.assert_allclose(computed, expected, rtol=1e-5, atol=1e-7 * abs(expected).max())
    bound = cu.crlb(model, data, noise, theta=theta)
    np.testing.assert_allclose(bound.covariance, np.linalg.inv(expected), rtol=1e-4)
    np.testing.assert_allclose(bound.bound, np.sqrt(np.diag(np.linalg.inv(expected))), rtol=1e-4)
    assert bound.undetermined == () and bound.explain() == ""


def test_problem_1_bound_matches_the_issue(kabe):
    """Issue 16: CRLB sd / true value with m = 3 at 3 % peak shape noise, 0.5 % frequency noise."""
    noise = cu.NoiseModel(frequency=0.005, shapes=0.03)
    bound = cu.crlb(kabe.model, kabe.exact_modes(3), noise, theta=kabe.exact_theta)
    # the issue prints 0.6 %, 10 %, 1.4 %, 17 %, 2.5 %, 3.6 % (rounded as printed)
    np.testing.assert_allclose(100 * bound.relative, [0.6, 10.0, 1.4, 17.0, 2.5, 3.6], rtol=0.06, atol=0.05)
    assert "k1" in repr(bound)


def test_undetermined_groups_are_named_as_identifiability_names_them():
    # a and b act through the same spring (equal matrices): no data separate them
    model = assemble(
        [Spring("a", 0, 1), Spring("b", 0, 1), Spring("c", 0), Spring("d", 1, 2), Spring("e", 2)],
        [1.0, 1.5, 0.8],
        {"a": 5.0, "b": 3.0, "c": 10.0, "d": 7.0, "e": 4.0},
    )
    bound = cu.crlb(model, cu.normal_modes(model, n_modes=3), cu.NoiseModel(frequency=0.01, shapes=0.02))
    assert bound.undetermined == (("a", "b"),)
    assert np.isinf(bound.bound[:2]).all() and np.isfinite(bound.bound[2:]).all()
    assert "cannot separate groups ['a', 'b']" in bound.explain()
    assert bound.identifiability.subject == "F"


def test_frequencies_alone_cannot_determine_six_springs(kabe):
    bound = cu.crlb(kabe.model, kabe.exact_modes(2), cu.NoiseModel(frequency=0.005))
    assert bound.identifiability.rank == 2
    assert np.isinf(bound.bound).all()


def test_noise_model_units():
    data = cu.ModalData(np.array([[1.0, 0.5], [-2.0, 0.25]]), [4.0, 9.0])
    peak = cu.NoiseModel(shapes=0.1)
    np.testing.assert_allclose(np.diag(peak.shape_covariance_of(data, 0)), [0.04, 0.04])
    np.testing.assert_allclose(np.diag(peak.shape_covariance_of(data, 1)), [0.0025, 0.0025])
    absolute = cu.NoiseModel(shapes=[0.1, 0.2], shape_units="absolute")
    np.testing.assert_allclose(np.diag(absolute.shape_covariance_of(data, 1)), [0.01, 0.04])
    per_entry = cu.NoiseModel(shapes=[[0.1, 0.3], [0.2, 0.4]], shape_units="absolute")
    np.testing.assert_allclose(np.diag(per_entry.shape_covariance_of(data, 1)), [0.09, 0.16])
    frequency = cu.NoiseModel(frequency=0.01)
    np.testing.assert_allclose(np.diag(frequency.eigenvalue_covariance_of(data)), (0.02 * np.array([4.0, 9.0])) ** 2)
    assert not frequency.uses_shapes and frequency.uses_eigenvalues
    with pytest.raises(cu.DataError, match="3 entries"):
        cu.NoiseModel(shapes=[0.1, 0.1, 0.1]).shape_covariance_of(data, 0)
    with pytest.raises(cu.DataError, match="needs frequency"):
        cu.NoiseModel()
    assert cu.system.as_noise_model((0.03, 0.005)).frequency == 0.005
    assert cu.system.as_noise_model({"shapes": 0.01}).shapes == 0.01


def test_zero_noise_has_no_bound(kabe):
    with pytest.raises(cu.DataError, match="zero variance"):
        cu.crlb(kabe.model, kabe.exact_modes(3), cu.NoiseModel(frequency=0.0, shapes=0.01))


@pytest.mark.parametrize("m", [3, 8])
def test_sandwich_covariance_is_the_linearized_least_squares_map(kabe, m):
    """The equation-error covariance equals G Sigma G^T with G from differences of the submatrix fit."""
    data = kabe.exact_modes(m)
    noise = cu.NoiseModel(frequency=0.005, shapes=0.03)
    reduction = resolve_reduction(None, kabe.model, data.model_dofs(8))
    theta = cu.update(kabe.model, data).theta
    computed = equation_error_covariance(kabe.model, data, noise, reduction, theta)
    shapes, values = np.array(data.shapes), np.array(data.eigenvalues)
    columns, variances = [], []
    peaks = np.abs(shapes).max(axis=0)
    for i in range(m):
        step = 1e-6 * values[i]
        up, down = values.copy(), values.copy()
        up[i] += step
        down[i] -= step
        fits = [cu.update(kabe.model, cu.ModalData(shapes, v)).theta for v in (up, down)]
        columns.append((fits[0] - fits[1]) / (2 * step))
        variances.append((2 * 0.005 * values[i]) ** 2)
    for i in range(m):
        for a in range(8):
            step = 1e-6 * peaks[i]
            up, down = shapes.copy(), shapes.copy()
            up[a, i] += step
            down[a, i] -= step
            fits = [cu.update(kabe.model, cu.ModalData(s, values)).theta for s in (up, down)]
            columns.append((fits[0] - fits[1]) / (2 * step))
            variances.append((0.03 * peaks[i]) ** 2)
    gain = np.column_stack(columns)
    expected = gain @ np.diag(variances) @ gain.T
    np.testing.assert_allclose(computed, expected, rtol=1e-4, atol=1e-6 * abs(expected).max())


@pytest.mark.parametrize("shuffle", [False, True])
def test_sandwich_from_the_fits_own_l_equals_the_one_it_forms(tam, shuffle):
    """Passing LinearSystem.matrix (rows in the data's DOF order) gives the covariance that reducing every K_j gives."""
    data = tam.exact_modes(3)
    if shuffle:
        order = np.array([3, 0, 4, 1, 2])
        data = cu.ModalData(np.asarray(data.shapes)[order], data.eigenvalues, dofs=np.asarray(data.dofs)[order])
    noise = cu.NoiseModel(frequency=0.005, shapes=0.03)
    fit = cu.update(tam.model, data)
    theta = np.asarray(fit.theta)
    formed = equation_error_covariance(tam.model, data, noise, fit.system.reduction, theta)
    reused = equation_error_covariance(tam.model, data, noise, fit.system.reduction, theta, matrix=fit.system.matrix)
    np.testing.assert_allclose(reused, formed, rtol=1e-10, atol=1e-12 * np.abs(formed).max())
