"""Euler-Bernoulli frame elements: textbook matrices, cantilever formulas, rigid-body modes, an update."""

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.elements import Bar, assemble
from cvxupdate.errors import ModelError
from cvxupdate.model import Frame2D, Frame3D

E, A, I = 210e9, 3e-3, 2e-5  # noqa: E741 - I is the second moment of area


def standard_plane_frame(x, y, area, inertia, e=1.0):
    """The textbook 6 x 6 plane frame matrix T^T k_local T (Przemieniecki Ch. 5)."""
    length = np.hypot(x, y)
    c, s = x / length, y / length
    ea, ei = e * area / length, e * inertia
    L = length
    local = np.array(
        [
            [ea, 0, 0, -ea, 0, 0],
            [0, 12 * ei / L**3, 6 * ei / L**2, 0, -12 * ei / L**3, 6 * ei / L**2],
            [0, 6 * ei / L**2, 4 * ei / L, 0, -6 * ei / L**2, 2 * ei / L],
            [-ea, 0, 0, ea, 0, 0],
            [0, -12 * ei / L**3, -6 * ei / L**2, 0, 12 * ei / L**3, -6 * ei / L**2],
            [0, 6 * ei / L**2, 2 * ei / L, 0, -6 * ei / L**2, 4 * ei / L],
        ]
    )
    rot = np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])
    T = np.kron(np.eye(2), rot)
    return T.T @ local @ T


def test_plane_frame_matrix_equals_the_textbook_one():
    model = assemble(
        [Frame2D("E", 0, 1, area=A, inertia=I)],
        masses=np.ones(6),
        nominal={"E": 1.0},
        coordinates=[[0.5, -0.2], [2.0, 1.8]],
        dofs_per_node=3,
    )
    expected = standard_plane_frame(1.5, 2.0, A, I)
    assert np.allclose(model.groups[0].toarray(), expected, rtol=1e-12, atol=1e-12 * abs(expected).max())


def cantilever_3d(n_elements, length=2.0, **section):
    points = np.column_stack(
        [np.linspace(0, length, n_elements + 1), np.zeros(n_elements + 1), np.zeros(n_elements + 1)]
    )
    elements = [Frame3D("E", k, k + 1, **section) for k in range(n_elements)]
    return assemble(
        elements,
        masses=np.ones(6 * (n_elements + 1)),
        nominal={"E": E},
        coordinates=points,
        dofs_per_node=6,
        constrained=range(6),
    )


def test_space_cantilever_tip_deflections_and_twist():
    section = dict(area=A, iy=2e-5, iz=5e-5, torsion=3e-5, poisson=0.3)
    model = cantilever_3d(3, **section)
    K = model.stiffness().toarray()
    tip = slice(K.shape[0] - 6, K.shape[0])
    L, G = 2.0, E / 2.6
    flexibility = np.linalg.inv(K)[tip, tip]
    assert flexibility[0, 0] == pytest.approx(L / (E * A), rel=1e-10)  # axial
    assert flexibility[1, 1] == pytest.approx(L**3 / (3 * E * 5e-5), rel=1e-10)  # y: bending about z
    assert flexibility[2, 2] == pytest.approx(L**3 / (3 * E * 2e-5), rel=1e-10)  # z: bending about y
    assert flexibility[3, 3] == pytest.approx(L / (G * 3e-5), rel=1e-10)  # twist
    assert flexibility[5, 1] == pytest.approx(L**2 / (2 * E * 5e-5), rel=1e-10)  # tip rotation rz under y load
    assert flexibility[4, 2] == pytest.approx(-(L**2) / (2 * E * 2e-5), rel=1e-10)  # ry under z load: negative


@pytest.mark.parametrize("end", [[1.0, 2.0, -0.5], [0.0, 0.0, 3.0]])
def test_free_space_frame_element_has_six_rigid_body_modes(end):
    model = assemble(
        [Frame3D("E", 0, 1, area=A, iy=1e-5, iz=2e-5, torsion=1e-5)],
        masses=np.ones(12),
        nominal={"E": 1.0},
        coordinates=[[0.0, 0.0, 0.0], end],
        dofs_per_node=6,
    )
    values = np.linalg.eigvalsh(model.groups[0].toarray())
    assert np.sum(np.abs(values) < 1e-9 * values.max()) == 6
    assert np.all(values > -1e-9 * values.max())


def test_frames_and_bars_share_the_translations():
    # A bar between the two nodes of a plane frame model adds EA/L along the chord only.
    frame = Frame2D("E", 0, 1, area=A, inertia=I)
    points = [[0.0, 0.0], [3.0, 4.0]]
    both = assemble([frame, Bar("bar", 0, 1)], masses=np.ones(6), nominal={"E": 1.0, "bar": 1.0},
                    coordinates=points, dofs_per_node=3)  # fmt: skip
    bar = both.groups[1].toarray()
    c = np.array([0.6, 0.8])
    expected = np.zeros((6, 6))
    block = np.outer(c, c) / 5.0
    for i, j, sign in ((0, 0, 1), (3, 3, 1), (0, 3, -1), (3, 0, -1)):
        expected[i : i + 2, j : j + 2] = sign * block
    assert np.allclose(bar, expected)


def test_portal_frame_update_recovers_the_moduli():
    """Columns and beam as two groups; the modes of the 'true' frame at every DOF recover both moduli."""
    points = [[0.0, 0.0], [0.0, 3.0], [2.0, 3.0], [4.0, 3.0], [4.0, 0.0], [0.0, 1.5], [4.0, 1.5]]
    elements = [
        Frame2D("columns", 0, 5, area=A, inertia=I),
        Frame2D("columns", 5, 1, area=A, inertia=I),
        Frame2D("beam", 1, 2, area=A, inertia=2 * I),
        Frame2D("beam", 2, 3, area=A, inertia=2 * I),
        Frame2D("columns", 3, 6, area=A, inertia=I),
        Frame2D("columns", 6, 4, area=A, inertia=I),
    ]
    masses = np.tile([50.0, 50.0, 0.5], len(points))  # translations and a small rotary inertia
    model = assemble(elements, masses=masses, nominal={"columns": 200e9, "beam": 200e9},
                     coordinates=points, dofs_per_node=3, constrained=[0, 1, 2, 12, 13, 14])  # fmt: skip
    truth = [190e9, 230e9]
    measured = cu.normal_modes(model.with_nominal(truth), n_modes=2)
    result = cu.update(model, measured)
    assert np.allclose(result.theta, truth, rtol=1e-8)


def test_frame_errors_name_the_element():
    with pytest.raises(ModelError, match="dofs_per_node=3"):
        assemble([Frame2D("E", 0, 1, area=A, inertia=I)], masses=np.ones(4), nominal={"E": 1.0},
                 coordinates=[[0.0, 0.0], [1.0, 0.0]])  # fmt: skip
    with pytest.raises(ModelError, match="inertia must be a positive number"):
        assemble([Frame2D("E", 0, 1, area=A, inertia=0.0)], masses=np.ones(6), nominal={"E": 1.0},
                 coordinates=[[0.0, 0.0], [1.0, 0.0]], dofs_per_node=3)  # fmt: skip
    with pytest.raises(ModelError, match="parallel"):
        assemble([Frame3D("E", 0, 1, area=A, iy=I, iz=I, torsion=I, up=(1.0, 0.0, 0.0))], masses=np.ones(12),
                 nominal={"E": 1.0}, coordinates=[[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]], dofs_per_node=6)  # fmt: skip
    with pytest.raises(ModelError, match="dofs_per_node must be an integer"):
        assemble([Bar("b", 0, 1)], masses=np.ones(2), nominal={"b": 1.0}, coordinates=[[0.0], [1.0]], dofs_per_node=0)
