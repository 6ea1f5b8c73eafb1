/* The optimised C stencil that scripts/bench_kernel.py measures pdflow's kernel against: the
 * benchmark's OSB step (dilatation pass, then force pass; intact bonds, no pore pressure) with
 * the numpy reference's formulas (pdflow/peridynamics/osb.py), in plain loops: owned rows
 * outside, offsets in the middle, a contiguous row inside (the order that vectorises), A and
 * B formed at both ends of a bond (faster here than a pass that forms them once per point,
 * as the reference does), |xi| / 3 hoisted out of the row. The benchmark builds it with -O3
 * -march=native -fno-math-errno: the compiler's best for this CPU, FMA included, without the
 * portability and bit-for-bit rules of osb_kernel.c.
 *
 * Arrays are ghosted, `cols` points wide, x fastest, vectors interleaved (u_x, u_y); the
 * owned block starts at (j0, i0) and is ny x nx; theta and force out are owned-shaped. */

#include <math.h>
#include <stddef.h>
#include <stdint.h>

/* e = |Y| - |xi| as (2 xi.eta + eta.eta) / (|Y| + |xi|), the reference's form. */
static inline double extension(double xi_x, double xi_y, double r, double eta_x, double eta_y,
                               double *y_x, double *y_y, double *y)
{
    *y_x = xi_x + eta_x;
    *y_y = xi_y + eta_y;
    *y = sqrt(*y_x * *y_x + *y_y * *y_y);
    return (2.0 * (xi_x * eta_x + xi_y * eta_y) + eta_x * eta_x + eta_y * eta_y) / (*y + r);
}

/* theta = (2/m) sum_k beta_k V_j |xi_k| e (Eq. 2.6). */
void stencil_dilatation(ptrdiff_t cols, ptrdiff_t j0, ptrdiff_t i0, ptrdiff_t ny, ptrdiff_t nx,
                        ptrdiff_t size, const int64_t *restrict offsets,
                        const double *restrict lengths, const double *restrict factors,
                        double dx, const double *restrict u, const double *restrict vol,
                        const double *restrict m, double *restrict theta)
{
    for (ptrdiff_t jj = 0; jj < ny; ++jj) {
        double *restrict t = theta + jj * nx;
        for (ptrdiff_t i = 0; i < nx; ++i)
            t[i] = 0.0;
        for (ptrdiff_t k = 0; k < size; ++k) {
            const ptrdiff_t di = offsets[2 * k], dj = offsets[2 * k + 1];
            const double xi_x = di * dx, xi_y = dj * dx, r = lengths[k], beta = factors[k];
            const ptrdiff_t here = (j0 + jj) * cols + i0, there = here + dj * cols + di;
            const double *u_i = u + 2 * here, *u_j = u + 2 * there, *v_j = vol + there;
            for (ptrdiff_t i = 0; i < nx; ++i) {
                double y_x, y_y, y;
                const double e = extension(xi_x, xi_y, r, u_j[2 * i] - u_i[2 * i],
                                           u_j[2 * i + 1] - u_i[2 * i + 1], &y_x, &y_y, &y);
                t[i] += beta * v_j[i] * r * e;
            }
        }
        for (ptrdiff_t i = 0; i < nx; ++i)
            t[i] = 2.0 * t[i] / m[jj * nx + i];
    }
}

/* f_i = sum_k beta_k V_j (t_ij + t_ji) Y / |Y| with t = A |xi| + B (e - theta |xi| / 3),
 * A = 2 (kappa - mu/3) theta / m and B = 8 mu / m (osb.internal_force). */
void stencil_internal_force(ptrdiff_t cols, ptrdiff_t j0, ptrdiff_t i0, ptrdiff_t ny,
                            ptrdiff_t nx, ptrdiff_t size, const int64_t *restrict offsets,
                            const double *restrict lengths, const double *restrict factors,
                            double dx, const double *restrict u, const double *restrict vol,
                            const double *restrict theta, const double *restrict inv_m,
                            double bulk, double shear, double *restrict force)
{
    const double volumetric = 2.0 * (bulk - shear / 3.0), deviatoric = 8.0 * shear;
    for (ptrdiff_t jj = 0; jj < ny; ++jj) {
        double *restrict f = force + 2 * jj * nx;
        for (ptrdiff_t i = 0; i < 2 * nx; ++i)
            f[i] = 0.0;
        for (ptrdiff_t k = 0; k < size; ++k) {
            const ptrdiff_t di = offsets[2 * k], dj = offsets[2 * k + 1];
            const double xi_x = di * dx, xi_y = dj * dx, r = lengths[k], beta = factors[k];
            const double r_third = r / 3.0;
            const ptrdiff_t here = (j0 + jj) * cols + i0, there = here + dj * cols + di;
            const double *u_i = u + 2 * here, *u_j = u + 2 * there, *v_j = vol + there;
            const double *th_i = theta + here, *th_j = theta + there;
            const double *im_i = inv_m + here, *im_j = inv_m + there;
            for (ptrdiff_t i = 0; i < nx; ++i) {
                double y_x, y_y, y;
                const double e = extension(xi_x, xi_y, r, u_j[2 * i] - u_i[2 * i],
                                           u_j[2 * i + 1] - u_i[2 * i + 1], &y_x, &y_y, &y);
                const double t_ij = volumetric * th_i[i] * im_i[i] * r
                                    + deviatoric * im_i[i] * (e - th_i[i] * r_third);
                const double t_ji = volumetric * th_j[i] * im_j[i] * r
                                    + deviatoric * im_j[i] * (e - th_j[i] * r_third);
                const double magnitude = beta * v_j[i] * (t_ij + t_ji) / y;
                f[2 * i] += magnitude * y_x;
                f[2 * i + 1] += magnitude * y_y;
            }
        }
    }
}
