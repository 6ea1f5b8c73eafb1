/* Compiled OSB-PD kernel: the same sums as pdflow/peridynamics/osb.py, in the same order.
 *
 * Plain C with no Python or numpy headers; the Python side (osb_fast.py) loads it with ctypes.
 * Layout (see osb.py): ghosted arrays indexed [j, i], x fastest, rows x cols points, vectors
 * interleaved (u_x, u_y); the owned block starts at (j0, i0) and is ny x nx; bond flags are
 * uint8 (K, ny, nx) over the owned points; owned outputs are (ny, nx) or (ny, nx, 2).
 *
 * Loop order, for speed (shared/notes/performance.md): owned rows outside, offsets k in the
 * middle, a contiguous row of points inside. The inner loops are branch-free so that they
 * vectorise (this needs -fno-math-errno for sqrt); the output row stays in cache across the K
 * offsets and the neighbour rows are reused by the next owned row. Per point the offsets are
 * summed in the order k = 0 .. K-1 and each term is rounded as in the reference, but for
 * sqrt(x^2 + y^2) where numpy has hypot and the two noted below (force_row, break_row):
 * agreement to about 1e-16 of each field's largest value.
 */

#include <math.h>
#include <stddef.h>
#include <stdint.h>

/* Finite-math assumptions would let the compiler drop NaN propagation and comparisons. Some
 * compilers assume it by default (Intel icx: add -fp-model=precise). */
#if defined(__FAST_MATH__) || (defined(__FINITE_MATH_ONLY__) && __FINITE_MATH_ONLY__)
#error "osb_kernel.c must be built without fast-math (see setup.py)"
#endif

/* Set by setup.py: the SHA-256 of this file, so that Python refuses a library built from
 * another version of it (an editable install whose C changed since the build), and the
 * compile flags, which benchmarks print. */
#ifndef PD_SOURCE_SHA256
#define PD_SOURCE_SHA256 ""
#endif
#ifndef PD_BUILD_FLAGS
#define PD_BUILD_FLAGS ""
#endif
const char *pd_source_sha256(void) { return PD_SOURCE_SHA256; }
const char *pd_build_flags(void) { return PD_BUILD_FLAGS; }

/* Runtime dispatch, so that a portable build (SSE2 on x86-64) uses the instruction sets of the
 * CPU that runs it: each entry point is also compiled for AVX2 and AVX-512F, and the loader
 * (an ifunc) picks the best clone the CPU has; setup.py chooses their vector width. Neither
 * target enables FMA and -ffp-contract=off holds in every clone, so all clones round alike,
 * bit for bit (tests/test_kernel.py). flatten inlines the row loops into each clone, which
 * would otherwise run baseline code.
 * target_clones needs GCC 6 or clang 14 and an ifunc (ELF, glibc); -DPD_DISPATCH=0 builds the
 * baseline alone, which the tests compare the clones with. */
#ifndef PD_DISPATCH
#if defined(__x86_64__) && defined(__ELF__) && defined(__GLIBC__) && !defined(__INTEL_COMPILER) \
    && ((defined(__clang__) && __clang_major__ >= 14)                                         \
        || (!defined(__clang__) && defined(__GNUC__) && __GNUC__ >= 6))
#define PD_DISPATCH 1
#else
#define PD_DISPATCH 0
#endif
#endif
#if PD_DISPATCH
#define PD_ENTRY __attribute__((target_clones("avx512f", "avx2", "default"), flatten))
#else
#define PD_ENTRY
#endif

/* The clone the loader picks: the same tests, in the same order, as target_clones' resolver. */
const char *pd_instruction_set(void)
{
#if PD_DISPATCH
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f"))
        return "avx512f";
    if (__builtin_cpu_supports("avx2"))
        return "avx2";
#endif
    return "baseline";
}

typedef struct {
    ptrdiff_t rows, cols;  /* extent of the ghosted arrays */
    ptrdiff_t j0, i0;      /* first owned row and column in the ghosted arrays */
    ptrdiff_t ny, nx;      /* owned rows and columns */
} pd_block;

typedef struct {
    ptrdiff_t size;          /* K */
    const int64_t *offsets;  /* (K, 2): di, dj */
    const double *lengths;   /* |xi_k| */
    const double *factors;   /* beta_k */
    double dx;
} pd_family;

/* One offset k seen from one owned row jj: reference geometry and the rows it touches. */
typedef struct {
    double xi_x, xi_y, r, r_third, beta;
    ptrdiff_t here, there;   /* ghosted point index of the row's first point and its neighbour */
} pd_bond_row;

static pd_bond_row bond_row(const pd_block *b, const pd_family *f, ptrdiff_t k, ptrdiff_t jj)
{
    const ptrdiff_t di = (ptrdiff_t)f->offsets[2 * k], dj = (ptrdiff_t)f->offsets[2 * k + 1];
    pd_bond_row s;
    s.xi_x = (double)di * f->dx;
    s.xi_y = (double)dj * f->dx;
    s.r = f->lengths[k];
    s.r_third = f->lengths[k] / 3.0;
    s.beta = f->factors[k];
    s.here = (b->j0 + jj) * b->cols + b->i0;
    s.there = s.here + dj * b->cols + di;
    return s;
}

/* e = |Y| - |xi| as (2 xi.eta + eta.eta) / (|Y| + |xi|): no cancellation at small strain. */
static inline double extension(double xi_x, double xi_y, double r, double eta_x, double eta_y,
                               double *y_x, double *y_y, double *y)
{
    *y_x = xi_x + eta_x;
    *y_y = xi_y + eta_y;
    *y = sqrt(*y_x * *y_x + *y_y * *y_y);
    return (2.0 * (xi_x * eta_x + xi_y * eta_y) + eta_x * eta_x + eta_y * eta_y) / (*y + r);
}

static inline double extension_at(const double *restrict u, const double *restrict u_nb,
                                  ptrdiff_t i, const pd_bond_row *s,
                                  double *y_x, double *y_y, double *y)
{
    return extension(s->xi_x, s->xi_y, s->r, u_nb[2 * i] - u[2 * i],
                     u_nb[2 * i + 1] - u[2 * i + 1], y_x, y_y, y);
}

/* ---- dilatation, optionally fused with bond breaking ------------------------------------ */

/* theta_row += beta V_j [rho] |xi| e over one row. `bond` may be NULL (all intact). */
static inline void dilatation_row(const double *restrict u, const double *restrict vol,
                                  const uint8_t *restrict bond, const pd_bond_row *s,
                                  ptrdiff_t n, double *restrict theta)
{
    const double *u_here = u + 2 * s->here, *u_nb = u + 2 * s->there, *v_nb = vol + s->there;
    for (ptrdiff_t i = 0; i < n; ++i) {
        double y_x, y_y, y;
        const double e = extension_at(u_here, u_nb, i, s, &y_x, &y_y, &y);
        const double w = bond ? s->beta * v_nb[i] * bond[i] : s->beta * v_nb[i];
        theta[i] += w * s->r * e;
    }
}

/* Break the intact, breakable bonds to material whose stretch e/|xi| reaches s_c, then add
 * the intact ones to theta_row (NULL: break only). `breakable` may be NULL (all may break).
 * Returns the bonds broken in this row.
 *
 * The test is e >= s_c |xi| rather than e / |xi| >= s_c: a division per bond less (the pass
 * runs 1.2-1.3 times faster), the same answer but within an ulp of the threshold. A bond and
 * its reverse still decide alike bit for bit: e and |xi| are the same from both ends. The
 * counter is 32-bit, as wide as a row needs, because a 64-bit one slows the vectorised loop. */
static inline int32_t break_row(const double *restrict u, const double *restrict vol,
                                uint8_t *restrict bond, const uint8_t *restrict breakable,
                                double critical_stretch, const pd_bond_row *s, ptrdiff_t n,
                                double *restrict theta)
{
    const double *u_here = u + 2 * s->here, *u_nb = u + 2 * s->there, *v_nb = vol + s->there;
    const double critical_extension = critical_stretch * s->r;
    int32_t broken = 0;
    for (ptrdiff_t i = 0; i < n; ++i) {
        double y_x, y_y, y;
        const double e = extension_at(u_here, u_nb, i, s, &y_x, &y_y, &y);
        /* uint8 arithmetic rather than a conditional, so that the loop vectorises */
        const uint8_t may_break = breakable ? breakable[i] != 0 : 1;
        const uint8_t over = (uint8_t)((e >= critical_extension) & (v_nb[i] > 0.0)
                                       & (bond[i] != 0) & may_break);
        const uint8_t intact = bond[i] * (uint8_t)(1 - over);
        bond[i] = intact;
        broken += over;
        if (theta)
            theta[i] += s->beta * v_nb[i] * intact * s->r * e;
    }
    return broken;
}

/* The four specialisations of break_row, so that no inner loop tests a NULL pointer. */
static int32_t break_row_any(const double *u, const double *vol, uint8_t *bond,
                             const uint8_t *breakable, double critical_stretch,
                             const pd_bond_row *s, ptrdiff_t n, double *theta)
{
    if (breakable && theta)
        return break_row(u, vol, bond, breakable, critical_stretch, s, n, theta);
    if (breakable)
        return break_row(u, vol, bond, breakable, critical_stretch, s, n, NULL);
    if (theta)
        return break_row(u, vol, bond, NULL, critical_stretch, s, n, theta);
    return break_row(u, vol, bond, NULL, critical_stretch, s, n, NULL);
}

static void zero(double *restrict a, ptrdiff_t n)
{
    for (ptrdiff_t i = 0; i < n; ++i)
        a[i] = 0.0;
}

/* theta = (2/m) sum beta V [rho] |xi| e (Eq. 2.6) at the owned points. */
PD_ENTRY
void pd_dilatation(const pd_block *b, const pd_family *f, const double *u, const double *vol,
                   const double *m, const uint8_t *bonds, double *theta)
{
    const ptrdiff_t per_offset = b->ny * b->nx;
    for (ptrdiff_t jj = 0; jj < b->ny; ++jj) {
        double *t = theta + jj * b->nx;
        const double *m_row = m + jj * b->nx;
        zero(t, b->nx);
        for (ptrdiff_t k = 0; k < f->size; ++k) {
            const pd_bond_row s = bond_row(b, f, k, jj);
            const uint8_t *bond = bonds ? bonds + k * per_offset + jj * b->nx : NULL;
            if (bond)
                dilatation_row(u, vol, bond, &s, b->nx, t);
            else
                dilatation_row(u, vol, NULL, &s, b->nx, t);
        }
        for (ptrdiff_t i = 0; i < b->nx; ++i)
            t[i] = 2.0 * t[i] / m_row[i];
    }
}

/* Break bonds (osb.break_bonds) and, if theta is not NULL, compute the dilatation over the
 * bonds left intact in the same pass. Returns the number of bonds broken now. */
PD_ENTRY
int64_t pd_break_bonds(const pd_block *b, const pd_family *f, const double *u,
                       const double *vol, uint8_t *bonds, const uint8_t *breakable,
                       double critical_stretch, const double *m, double *theta)
{
    const ptrdiff_t per_offset = b->ny * b->nx;
    int64_t broken = 0;
    for (ptrdiff_t jj = 0; jj < b->ny; ++jj) {
        double *t = theta ? theta + jj * b->nx : NULL;
        if (t)
            zero(t, b->nx);
        for (ptrdiff_t k = 0; k < f->size; ++k) {
            const pd_bond_row s = bond_row(b, f, k, jj);
            uint8_t *bond = bonds + k * per_offset + jj * b->nx;
            const uint8_t *may = breakable ? breakable + k * per_offset + jj * b->nx : NULL;
            broken += break_row_any(u, vol, bond, may, critical_stretch, &s, b->nx, t);
        }
        if (t)
            for (ptrdiff_t i = 0; i < b->nx; ++i)
                t[i] = 2.0 * t[i] / m[jj * b->nx + i];
    }
    return broken;
}

/* ---- internal force --------------------------------------------------------------------- */

/* Constants of the force state t = beta (A |xi| + B (e - theta |xi| / 3)) with
 * A = (volumetric theta - pressure p) / m and B = deviatoric / m (osb.scalar_force_coefficients,
 * whose operations and their order the row loop repeats). */
typedef struct {
    double volumetric;  /* 2 (kappa - mu/3) */
    double pressure;    /* 2 alpha */
    double deviatoric;  /* 8 mu */
} pd_force_constants;

/* f_row += sum over one offset of beta V [rho] (t_ij + t_ji) Y / |Y|. `p` and `bond` may be
 * NULL (no pore pressure, all intact). A and B are formed here at both ends of every bond:
 * precomputing them per point into a work array measured 5 % faster with SSE2 and 10 %
 * slower with AVX-512, not worth the extra array. theta |xi| / 3 is theta (|xi| / 3), a
 * division less per end, within an ulp of the reference. */
static inline void force_row(const double *restrict u, const double *restrict vol,
                             const double *restrict theta, const double *restrict inv_m,
                             const double *restrict p, const uint8_t *restrict bond,
                             const pd_force_constants *c, const pd_bond_row *s, ptrdiff_t n,
                             double *restrict force)
{
    const double *u_here = u + 2 * s->here, *u_nb = u + 2 * s->there;
    const double *th_i = theta + s->here, *th_j = theta + s->there;
    const double *im_i = inv_m + s->here, *im_j = inv_m + s->there;
    const double *p_i = p ? p + s->here : NULL, *p_j = p ? p + s->there : NULL;
    const double *v_nb = vol + s->there;
    for (ptrdiff_t i = 0; i < n; ++i) {
        double y_x, y_y, y;
        const double e = extension_at(u_here, u_nb, i, s, &y_x, &y_y, &y);
        const double vol_i = p ? c->volumetric * th_i[i] - c->pressure * p_i[i]
                               : c->volumetric * th_i[i];
        const double vol_j = p ? c->volumetric * th_j[i] - c->pressure * p_j[i]
                               : c->volumetric * th_j[i];
        const double t_ij = vol_i * im_i[i] * s->r
                            + c->deviatoric * im_i[i] * (e - th_i[i] * s->r_third);
        const double t_ji = vol_j * im_j[i] * s->r
                            + c->deviatoric * im_j[i] * (e - th_j[i] * s->r_third);
        const double w = bond ? s->beta * v_nb[i] * bond[i] : s->beta * v_nb[i];
        const double magnitude = w * (t_ij + t_ji) / y;
        force[2 * i] += magnitude * y_x;
        force[2 * i + 1] += magnitude * y_y;
    }
}

/* The four specialisations of force_row, so that no inner loop tests a NULL pointer. */
static void force_row_any(const double *u, const double *vol, const double *theta,
                          const double *inv_m, const double *p, const uint8_t *bond,
                          const pd_force_constants *c, const pd_bond_row *s, ptrdiff_t n,
                          double *force)
{
    if (p && bond)
        force_row(u, vol, theta, inv_m, p, bond, c, s, n, force);
    else if (p)
        force_row(u, vol, theta, inv_m, p, NULL, c, s, n, force);
    else if (bond)
        force_row(u, vol, theta, inv_m, NULL, bond, c, s, n, force);
    else
        force_row(u, vol, theta, inv_m, NULL, NULL, c, s, n, force);
}

/* Force density f_i = sum_j (t_ij + t_ji) M_ij V_j (Eqs. 2.1, 2.12-2.14). theta, inv_m and
 * pressure (NULL: none) are ghosted; force is (ny, nx, 2). */
PD_ENTRY
void pd_internal_force(const pd_block *b, const pd_family *f, const double *u,
                       const double *vol, const double *theta, const double *inv_m,
                       const double *pressure, double bulk, double shear, double alpha,
                       const uint8_t *bonds, double *force)
{
    const pd_force_constants c = {2.0 * (bulk - shear / 3.0), 2.0 * alpha, 8.0 * shear};
    const ptrdiff_t per_offset = b->ny * b->nx;
    for (ptrdiff_t jj = 0; jj < b->ny; ++jj) {
        double *f_row = force + 2 * jj * b->nx;
        zero(f_row, 2 * b->nx);
        for (ptrdiff_t k = 0; k < f->size; ++k) {
            const pd_bond_row s = bond_row(b, f, k, jj);
            const uint8_t *bond = bonds ? bonds + k * per_offset + jj * b->nx : NULL;
            force_row_any(u, vol, theta, inv_m, pressure, bond, &c, &s, b->nx, f_row);
        }
    }
}

/* ---- strain energy density and damage (output only) ------------------------------------ */

static inline void deviatoric_row(const double *restrict u, const double *restrict vol,
                                  const uint8_t *restrict bond, const double *restrict theta,
                                  const pd_bond_row *s, ptrdiff_t n, double *restrict dev)
{
    const double *u_here = u + 2 * s->here, *u_nb = u + 2 * s->there, *v_nb = vol + s->there;
    for (ptrdiff_t i = 0; i < n; ++i) {
        double y_x, y_y, y;
        const double e = extension_at(u_here, u_nb, i, s, &y_x, &y_y, &y);
        const double e_d = e - theta[i] * s->r_third;
        const double w = bond ? s->beta * v_nb[i] * bond[i] : s->beta * v_nb[i];
        dev[i] += w * e_d * e_d;
    }
}

/* W = k' theta^2 / 2 + (gamma / 2) sum beta V e_d^2 (Eq. 2.5); theta and m are owned. */
PD_ENTRY
void pd_strain_energy_density(const pd_block *b, const pd_family *f, const double *u,
                              const double *vol, const double *theta, const double *m,
                              double bulk, double shear, const uint8_t *bonds, double *energy)
{
    const double k_prime = bulk + shear / 9.0;
    const ptrdiff_t per_offset = b->ny * b->nx;
    for (ptrdiff_t jj = 0; jj < b->ny; ++jj) {
        double *w_row = energy + jj * b->nx;
        const double *th = theta + jj * b->nx, *m_row = m + jj * b->nx;
        zero(w_row, b->nx);
        for (ptrdiff_t k = 0; k < f->size; ++k) {
            const pd_bond_row s = bond_row(b, f, k, jj);
            const uint8_t *bond = bonds ? bonds + k * per_offset + jj * b->nx : NULL;
            if (bond)
                deviatoric_row(u, vol, bond, th, &s, b->nx, w_row);
            else
                deviatoric_row(u, vol, NULL, th, &s, b->nx, w_row);
        }
        for (ptrdiff_t i = 0; i < b->nx; ++i) {
            const double gamma = 8.0 * shear / m_row[i];
            w_row[i] = 0.5 * k_prime * th[i] * th[i] + 0.5 * gamma * w_row[i];
        }
    }
}

/* phi = 1 - sum beta V rho / sum beta V (Eq. 2.26); `total` is scratch, one row (nx). */
PD_ENTRY
void pd_damage(const pd_block *b, const pd_family *f, const double *vol, const uint8_t *bonds,
               double *phi, double *total)
{
    const ptrdiff_t per_offset = b->ny * b->nx;
    for (ptrdiff_t jj = 0; jj < b->ny; ++jj) {
        double *intact = phi + jj * b->nx;
        zero(intact, b->nx);
        zero(total, b->nx);
        for (ptrdiff_t k = 0; k < f->size; ++k) {
            const pd_bond_row s = bond_row(b, f, k, jj);
            const double *v_nb = vol + s.there;
            const uint8_t *bond = bonds + k * per_offset + jj * b->nx;
            for (ptrdiff_t i = 0; i < b->nx; ++i) {
                const double w = s.beta * v_nb[i];
                total[i] += w;
                intact[i] += w * bond[i];
            }
        }
        for (ptrdiff_t i = 0; i < b->nx; ++i)
            intact[i] = 1.0 - intact[i] / total[i];
    }
}
