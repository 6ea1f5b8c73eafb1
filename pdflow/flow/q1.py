"""Q1 element matrices of the Darcy-flow equation, Eqs. (3.1.1)-(3.1.9).

A flow element is a square of side ``h`` joining four material points counter-clockwise,
(i, j), (i+1, j), (i+1, j+1), (i, j+1); on the reference square [-1, 1]^2 they sit at
``NODES``.  Pressure and both displacement components use the same bilinear shape
functions, N_a = (1 + xi_a xi)(1 + eta_a eta)/4.  Every integrand here is at most cubic in
each reference coordinate, so the 2 x 2 Gauss rule is exact.

The matrices are returned for unit coefficients: multiply by the element's storage s,
mobility k/mu_w and Biot coefficient alpha when assembling.
"""

import numpy as np

NODES = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])

_GAUSS = np.array([-1.0, 1.0]) / np.sqrt(3.0)
GAUSS_POINTS = np.array([[xi, eta] for eta in _GAUSS for xi in _GAUSS])


def shape_functions(xi, eta):
    """N_a(xi, eta), a = 0..3, for reference coordinates (scalars or arrays)."""
    xi = np.asarray(xi, dtype=float)[..., None]
    eta = np.asarray(eta, dtype=float)[..., None]
    return 0.25 * (1.0 + NODES[:, 0] * xi) * (1.0 + NODES[:, 1] * eta)


def shape_gradients(xi, eta, h):
    """Physical gradients dN_a/dx, dN_a/dy at one point, shape (2, 4).

    The map from the reference square is x = x_c + h xi / 2, so d/dx = (2/h) d/dxi.
    """
    dxi = 0.25 * NODES[:, 0] * (1.0 + NODES[:, 1] * eta)
    deta = 0.25 * NODES[:, 1] * (1.0 + NODES[:, 0] * xi)
    return (2.0 / h) * np.array([dxi, deta])


def strain_displacement(xi, eta, h):
    """B = L N_u of Eq. (3.1.5), shape (3, 8): strains (e_xx, e_yy, gamma_xy) from the
    nodal displacements ordered (ux0, uy0, ux1, uy1, ...)."""
    grad = shape_gradients(xi, eta, h)
    b = np.zeros((3, 8))
    b[0, 0::2] = grad[0]
    b[1, 1::2] = grad[1]
    b[2, 0::2] = grad[1]
    b[2, 1::2] = grad[0]
    return b


def _jacobian(h):
    """det of the reference-to-physical map; every Gauss weight is 1."""
    return 0.25 * h * h


def storage_matrix(h):
    """Integral of N_p^T N_p over the element, Eq. (3.1.4) without s; 4 x 4.

    Equals h^2/36 [[4 2 1 2], [2 4 2 1], [1 2 4 2], [2 1 2 4]].
    """
    m = np.zeros((4, 4))
    for xi, eta in GAUSS_POINTS:
        n = shape_functions(xi, eta)
        m += np.outer(n, n)
    return _jacobian(h) * m


def lumped_storage_matrix(h):
    """``storage_matrix`` lumped: each node's row sum h^2/4 on the diagonal. The nodal
    content it gives, s_a p_a, is local: a node whose elements carry no flow keeps the
    pressure its own content sets, where the consistent matrix's off-diagonal quarter of
    the row drives its neighbours with alternating sign (an impermeable rock next to a
    pressurised crack)."""
    return np.diag(storage_matrix(h).sum(axis=1))


def permeability_matrix(h):
    """Integral of (grad N_p)^T grad N_p over the element, Eq. (3.1.3) without k/mu_w
    (isotropic permeability); 4 x 4.

    Equals [[4 -1 -2 -1], [-1 4 -1 -2], [-2 -1 4 -1], [-1 -2 -1 4]] / 6 for every h: in 2D
    the h^-2 of the gradients cancels the h^2 of the area.
    """
    m = np.zeros((4, 4))
    for xi, eta in GAUSS_POINTS:
        grad = shape_gradients(xi, eta, h)
        m += grad.T @ grad
    return _jacobian(h) * m


def coupling_matrix(h):
    """Q_e = integral of (L N_u)^T m N_p over the element, Eqs. (3.1.2), (3.1.5), (3.1.9)
    without alpha; 8 x 4, rows (ux0, uy0, ux1, uy1, ...), columns p0..p3.

    m = (1, 1, 0) picks the volumetric strain, so Q_e^T u_e is the integral of N_p div u.
    """
    m_vec = np.array([1.0, 1.0, 0.0])
    q = np.zeros((8, 4))
    for xi, eta in GAUSS_POINTS:
        b = strain_displacement(xi, eta, h)
        q += np.outer(b.T @ m_vec, shape_functions(xi, eta))
    return _jacobian(h) * q


def edge_load_vector(h):
    """Integral of N q ds along one element edge of length h for a uniform normal flux
    q = 1: the consistent nodal loads (h/2, h/2) of the edge's two end nodes."""
    return np.array([0.5 * h, 0.5 * h])
