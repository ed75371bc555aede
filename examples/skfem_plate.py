"""A scikit-fem plate whose three regions are the groups: find a stiffness loss from a few measured DOFs.

A plane-stress steel cantilever plate (2 m x 0.4 m, linear triangles) is split
into three regions along its length: root, middle and tip, each a group whose
value is Young's modulus. The "test" is the same plate with the root region
10 % softer; its lowest modes are "measured" as the in-plane motion (x and y)
of the nodes along both long edges, every 0.1 m (80 DOFs of the model's 720).
The update reduces the model to those DOFs (Guyan) and finds the soft root.
The error left is the TAM's: Guyan's reduced model is stiffer than the full
one, more so for higher modes, so every modulus comes out slightly low.

Run: python examples/skfem_plate.py   (needs pip install "cvxupdate[fem]")
"""

import numpy as np
import skfem
from skfem.helpers import ddot, dot, eye, sym_grad, trace

import cvxupdate as cu
from cvxupdate.elements import free_dofs
from cvxupdate.fem import from_skfem

NU, RHO, THICKNESS = 0.3, 7850.0, 0.01
E_NOMINAL = 210e9
TRUTH = {"root": 0.9 * E_NOMINAL, "middle": E_NOMINAL, "tip": E_NOMINAL}


@skfem.BilinearForm
def unit_stiffness(u, v, w):
    """Plane stress with E = 1: sigma = (eps + nu/(1-nu) tr(eps) I) / (1 + nu)."""
    strain_u, strain_v = sym_grad(u), sym_grad(v)
    stress = (strain_u + NU / (1.0 - NU) * eye(trace(strain_u), 2)) / (1.0 + NU)
    return THICKNESS * ddot(stress, strain_v)


@skfem.BilinearForm
def mass(u, v, w):
    return RHO * THICKNESS * dot(u, v)


def build():
    mesh = skfem.MeshTri.init_tensor(np.linspace(0.0, 2.0, 41), np.linspace(0.0, 0.4, 9))
    basis = skfem.Basis(mesh, skfem.ElementVector(skfem.ElementTriP1()))
    centre_x = mesh.p[0, mesh.t].mean(axis=0)
    regions = {"root": centre_x < 0.5, "middle": (centre_x >= 0.5) & (centre_x < 1.5), "tip": centre_x >= 1.5}
    clamped = basis.get_dofs(lambda x: np.isclose(x[0], 0.0)).all()
    model = from_skfem(basis, unit_stiffness, mass, regions, dict.fromkeys(regions, E_NOMINAL), constrained=clamped)
    # Measured: x and y at the nodes of both long edges, x = 0.1, 0.2, ..., 2.0 m.
    position = {int(d): i for i, d in enumerate(free_dofs(basis.N, clamped))}
    x, y = mesh.p
    edges = np.flatnonzero((np.isclose(y, 0.0) | np.isclose(y, 0.4)) & (x > 0) & np.isclose(10 * x, np.round(10 * x)))
    test_dofs = [position[int(basis.nodal_dofs[c, n])] for n in edges for c in (0, 1)]
    return model, test_dofs


def main(n_modes=(2, 4)):
    model, test_dofs = build()
    truth = np.array([TRUTH[name] for name in model.names])
    full = cu.normal_modes(model.with_nominal(truth), n_modes=max(n_modes))
    print(f"model: {model.n_dof} DOFs, groups {list(model.names)}; measured at {len(test_dofs)} DOFs")
    results = {}
    for m in n_modes:
        measured = full.select(range(m)).at_dofs(test_dofs)
        result = cu.update(model, measured, method="cvxpy", bounds=(0.0, None))
        results[m] = result
        print(f"\n{m} modes ({', '.join(f'{f:.1f}' for f in measured.frequencies_hz)} Hz)")
        print(f"{'group':8} {'nominal GPa':>12} {'true GPa':>10} {'updated GPa':>12} {'error %':>8}")
        for name, t0, t, u in zip(model.names, model.nominal, truth, result.theta, strict=True):
            print(f"{name:8} {t0 / 1e9:12.2f} {t / 1e9:10.2f} {u / 1e9:12.2f} {100 * (u - t) / t:8.2f}")
    return model, truth, results


if __name__ == "__main__":
    main()
