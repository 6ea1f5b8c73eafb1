"""Q1 element matrices (Eqs. 3.1.2-3.1.5, 3.1.9) against hand values."""

import numpy as np
import pytest

from pdflow.flow import q1

H_SIDE = 2.5e-3


def node_coordinates(h):
    """Physical corner coordinates of an element with its lower-left node at the origin."""
    return 0.5 * h * (q1.NODES + 1.0)


def test_storage_matrix_is_the_q1_mass_matrix():
    expected = H_SIDE ** 2 / 36.0 * np.array(
        [[4, 2, 1, 2], [2, 4, 2, 1], [1, 2, 4, 2], [2, 1, 2, 4]])
    m = q1.storage_matrix(H_SIDE)
    print("storage_matrix * 36/h^2:\n", m * 36 / H_SIDE ** 2)
    np.testing.assert_allclose(m, expected, rtol=1e-14)
    assert m.sum() == pytest.approx(H_SIDE ** 2, rel=1e-14)


def test_permeability_matrix_is_the_q1_laplacian():
    expected = np.array([[4, -1, -2, -1], [-1, 4, -1, -2], [-2, -1, 4, -1], [-1, -2, -1, 4]]) / 6
    for h in (H_SIDE, 1.0, 7.0):
        np.testing.assert_allclose(q1.permeability_matrix(h), expected, rtol=1e-13, atol=1e-15)


def test_permeability_matrix_of_a_linear_pressure_is_its_boundary_flux():
    # H p for p = x is the integral of grad N . e_x = the integral of N n_x over the edges:
    # -h/2 at the two left nodes, +h/2 at the two right ones.
    x = node_coordinates(H_SIDE)[:, 0]
    flux = q1.permeability_matrix(H_SIDE) @ x
    print("H x / h:", flux / H_SIDE)
    np.testing.assert_allclose(flux, 0.5 * H_SIDE * np.array([-1, 1, 1, -1]), rtol=1e-13)


def test_coupling_matrix_entries():
    # Integrating the bilinear functions by hand: int dN_a/dx N_b = h/8 xi_a (1 + eta_a eta_b / 3),
    # int dN_a/dy N_b = h/8 eta_a (1 + xi_a xi_b / 3).
    xi, eta = q1.NODES[:, 0], q1.NODES[:, 1]
    expected = np.zeros((8, 4))
    expected[0::2] = H_SIDE / 8 * xi[:, None] * (1 + np.outer(eta, eta) / 3)
    expected[1::2] = H_SIDE / 8 * eta[:, None] * (1 + np.outer(xi, xi) / 3)
    q = q1.coupling_matrix(H_SIDE)
    assert q.shape == (8, 4)
    assert q[0, 0] == pytest.approx(-H_SIDE / 6, rel=1e-14)
    np.testing.assert_allclose(q, expected, rtol=1e-13, atol=1e-18)


@pytest.mark.parametrize("name, field, divergence", [
    ("translation x", lambda x, y: (np.ones_like(x), np.zeros_like(x)), 0.0),
    ("translation y", lambda x, y: (np.zeros_like(x), np.ones_like(x)), 0.0),
    ("rotation", lambda x, y: (-y, x), 0.0),
    ("shear", lambda x, y: (y, np.zeros_like(x)), 0.0),
    ("stretch x", lambda x, y: (x, np.zeros_like(x)), 1.0),
    ("stretch xy", lambda x, y: (2.0 * x, -0.5 * y), 1.5),
])
def test_coupling_matrix_gives_integral_of_n_p_times_divergence(name, field, divergence):
    # Q_e^T u_e = integral N_p div u; for a linear u, div u is constant and each of the
    # four integrals of N_p is h^2/4.
    x, y = node_coordinates(H_SIDE).T
    ux, uy = field(x, y)
    u = np.column_stack([ux, uy]).ravel()
    result = q1.coupling_matrix(H_SIDE).T @ u
    print(name, "Q^T u / (h^2/4):", result / (H_SIDE ** 2 / 4))
    np.testing.assert_allclose(result, divergence * H_SIDE ** 2 / 4 * np.ones(4),
                               atol=1e-15 * H_SIDE ** 2)


def test_edge_load_vector_integrates_the_flux():
    np.testing.assert_allclose(q1.edge_load_vector(H_SIDE), [H_SIDE / 2, H_SIDE / 2], rtol=1e-15)


def test_shape_functions_interpolate_linear_fields():
    point = (0.3, -0.6)
    n = q1.shape_functions(*point)
    assert n.sum() == pytest.approx(1.0, rel=1e-15)
    np.testing.assert_allclose(n @ q1.NODES, point, rtol=1e-14)
    np.testing.assert_allclose(q1.shape_functions(*q1.NODES.T), np.eye(4), atol=1e-15)
