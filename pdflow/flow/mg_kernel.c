/* The loops of the flow system's 9-point stencil: its product (pdflow/flow/operator.py) and
 * the multigrid V-cycle's work on a stencil level, fused (pdflow/flow/vcycle.py).
 *
 * A level holds its symmetric operator as the stencil of pdflow/flow/operator.py: the
 * diagonal over the owned nodes and four forward weights (east, north, north-east,
 * north-west) over the ghosted patch, the owned nodes and one ring around them.  Vectors
 * live on that patch too (row length s = nxo + 2, the first owned node at s + 1), their ring
 * filled by a halo exchange; beyond a physical side the ring stays zero, and so do the
 * weights toward it.  One damped Jacobi sweep with w = omega / diag before and after the
 * coarse correction, as PETSc's PCMG does with Richardson/Jacobi smoothers:
 *
 *   mg_apply        y = A x
 *   mg_down         x = w b (ring too, from zero), r = b - A x
 *   mg_restrict     b_c = P^T r, P the bilinear interpolation (pdflow/flow/multigrid.py)
 *   mg_interpolate  x += P x_c
 *   mg_post         out = x + w (b - A x)
 *
 * (each also as NAME_single in float, weights and vectors alike, and mg_post_single_out
 * writing into a double vector: -flow_mg_fused_single), so that a level costs two passes
 * of its stencil where the matrix-based cycle pays two
 * products, a restriction and an interpolation through AIJ matrices, and eight vector
 * operations.  Interpolation and restriction are tensor products of the 1D rules: every
 * fine node takes its left and right coarse node with weights (1 - w, w), so a coarse node
 * gathers from its fine node and that node's two neighbours (the arrays give, per coarse
 * node, the fine node and the two neighbours' weights).
 *
 * Regular runs: in a homogeneous region every node's nine weights are the same numbers, c =
 * (diag, e, n, ne, nw), and w = w0.  ``runs`` lists, per owned row, up to K intervals
 * [lo, hi) of such nodes (row j: runs[j (2K + 1)] intervals, then lo, hi pairs); there the
 * loops read c instead of the weight planes, 16 bytes a node instead of 56, with the same
 * products summed in the same order, so the result is the same to the bit.  A node in no
 * run takes the general loop, which is right for any node.  Plain C, standard headers only.
 */
#include <stddef.h>

typedef ptrdiff_t idx;

#ifndef MG_SOURCE_SHA256
#define MG_SOURCE_SHA256 ""
#endif
const char *mg_source_sha256(void) { return MG_SOURCE_SHA256; }

/* (A x) at owned node a of the row whose centre pointers are given, for weights and x of
 * type REAL */
#define ROW_POINTERS(REAL, row)                                                          \
    const REAL *xc = x + (row), *xs = xc - s, *xn = xc + s;                             \
    const REAL *ec = e + (row), *nc = n + (row), *ns = n + (row) - s;                   \
    const REAL *nec = ne + (row), *nes = ne + (row) - s - 1;                            \
    const REAL *nwc = nw + (row), *nws = nw + (row) - s + 1;

#define STENCIL_AT(a)                                                                    \
    (d[a] * xc[a] + ec[a] * xc[(a) + 1] + ec[(a) - 1] * xc[(a) - 1]                      \
     + nc[a] * xn[a] + ns[a] * xs[a] + nec[a] * xn[(a) + 1] + nes[a] * xs[(a) - 1]        \
     + nwc[a] * xn[(a) - 1] + nws[a] * xs[(a) + 1])

/* the same with the weights of a regular run (c as in the header) */
#define REGULAR_AT(a)                                                                    \
    (c0 * xc[a] + c1 * xc[(a) + 1] + c1 * xc[(a) - 1]                                    \
     + c2 * xn[a] + c2 * xs[a] + c3 * xn[(a) + 1] + c3 * xs[(a) - 1]                      \
     + c4 * xn[(a) - 1] + c4 * xs[(a) + 1])

/* BODY(a, AT, w) for every owned node a of row j, with AT = REGULAR_AT and w = w0 over its
 * runs, STENCIL_AT and wc[a] elsewhere (a BODY that does not use w needs neither) */
#define FOR_ROW(j, BODY)                                                                 \
    {                                                                                    \
        const idx *run = runs + (j) * (2 * K + 1);                                       \
        idx a = 0;                                                                       \
        for (idx q = 0; q < run[0]; ++q) {                                               \
            const idx lo = run[1 + 2 * q], hi = run[2 + 2 * q];                          \
            for (; a < lo; ++a) BODY(a, STENCIL_AT, wc[a]);                              \
            for (; a < hi; ++a) BODY(a, REGULAR_AT, w0);                                 \
        }                                                                                \
        for (; a < nxo; ++a) BODY(a, STENCIL_AT, wc[a]);                                 \
    }

#define RUN_ARGS(REAL) const REAL *c, const idx *runs, idx K
/* the runs' weights as locals: a store through y cannot change them */
#define RUN_CONSTANTS(REAL) const REAL c0 = c[0], c1 = c[1], c2 = c[2], c3 = c[3], c4 = c[4];
#define WEIGHT_ARGS(REAL) idx nxo, idx nyo, const REAL *diag, const REAL *e, const REAL *n, \
    const REAL *ne, const REAL *nw, RUN_ARGS(REAL)

#define APPLY_BODY(a, AT, weight) (yb[a] = AT(a))
/* y = A x over the owned nodes (y without ring, row length nxo): e = A[(i,j),(i+1,j)],
 * n = A[(i,j),(i,j+1)], ne = A[(i,j),(i+1,j+1)], nw = A[(i,j),(i-1,j+1)], zero where the
 * neighbour does not exist; a row's other four entries are its neighbours' forward weights */
void mg_apply(WEIGHT_ARGS(double), const double *x, double *y)
{
    RUN_CONSTANTS(double)
    const idx s = nxo + 2;
    for (idx j = 0; j < nyo; ++j) {
        const idx row = (j + 1) * s + 1;
        ROW_POINTERS(double, row)
        const double *d = diag + j * nxo;
        double *yb = y + j * nxo;
        FOR_ROW(j, APPLY_BODY)
    }
}

/* The cycle's four loops, defined for REAL = double (PCMG's cycle to rounding) and REAL =
 * float (-flow_mg_fused_single: half the bytes; CG around it stays double). w0 comes as a
 * double and is rounded to REAL once. */

#define DOWN_BODY(a, AT, weight) (rc[a] = bc[a] - AT(a))
/* x = w b over the whole patch; r = b - A x over the owned nodes; w0 the w of the runs */
#define DEFINE_DOWN(NAME, REAL)                                                          \
void NAME(WEIGHT_ARGS(REAL), double w0_, const REAL *w, const REAL *b, REAL *x, REAL *r) \
{                                                                                        \
    RUN_CONSTANTS(REAL)                                                                  \
    const REAL w0 = (REAL)w0_;                                                           \
    const idx s = nxo + 2, total = (nyo + 2) * s;                                        \
    for (idx k = 0; k < s; ++k) {                              /* the ring's two rows */ \
        x[k] = w[k] * b[k];                                                              \
        x[total - s + k] = w[total - s + k] * b[total - s + k];                          \
    }                                                                                    \
    for (idx j = 0; j < nyo; ++j) {                                                      \
        const idx row = (j + 1) * s + 1;                                                 \
        const REAL *wc = w + row, *bc = b + row;                                         \
        REAL *xr = x + row;                                                              \
        xr[-1] = wc[-1] * bc[-1];                              /* the ring's two columns */ \
        xr[nxo] = wc[nxo] * bc[nxo];                                                     \
        const idx *run = runs + j * (2 * K + 1);                                         \
        idx a = 0;                                                                       \
        for (idx q = 0; q < run[0]; ++q) {                                               \
            const idx lo = run[1 + 2 * q], hi = run[2 + 2 * q];                          \
            for (; a < lo; ++a) xr[a] = wc[a] * bc[a];                                   \
            for (; a < hi; ++a) xr[a] = w0 * bc[a];                                      \
        }                                                                                \
        for (; a < nxo; ++a) xr[a] = wc[a] * bc[a];                                      \
    }                                                                                    \
    for (idx j = 0; j < nyo; ++j) {                                                      \
        const idx row = (j + 1) * s + 1;                                                 \
        ROW_POINTERS(REAL, row)                                                          \
        const REAL *d = diag + j * nxo, *bc = b + row;                                   \
        REAL *rc = r + row;                                                              \
        FOR_ROW(j, DOWN_BODY)                                                            \
    }                                                                                    \
}

#define POST_BODY(a, AT, weight) (o[a] = xc[a] + (weight) * (bc[a] - AT(a)))
/* out = x + w (b - A x) over the owned nodes; out (of type OUT) has row length out_stride */
#define DEFINE_POST(NAME, REAL, OUT)                                                     \
void NAME(WEIGHT_ARGS(REAL), double w0_, const REAL *w, const REAL *b, const REAL *x,    \
          OUT *out, idx out_stride)                                                      \
{                                                                                        \
    RUN_CONSTANTS(REAL)                                                                  \
    const REAL w0 = (REAL)w0_;                                                           \
    const idx s = nxo + 2;                                                               \
    for (idx j = 0; j < nyo; ++j) {                                                      \
        const idx row = (j + 1) * s + 1;                                                 \
        ROW_POINTERS(REAL, row)                                                          \
        const REAL *d = diag + j * nxo, *bc = b + row, *wc = w + row;                    \
        OUT *o = out + j * out_stride;                                                   \
        FOR_ROW(j, POST_BODY)                                                            \
    }                                                                                    \
}

/* out[jc][ic] = sum over the 3 x 3 fine nodes around fine (fi[ic], fj[jc]) of the rules'
 * weights times r; fi, fj index the fine patch (row length rs), out has row length os */
#define DEFINE_RESTRICT(NAME, REAL)                                                      \
void NAME(idx nxc, idx nyc, const idx *fi, const REAL *wmx, const REAL *wpx,             \
          const idx *fj, const REAL *wmy, const REAL *wpy, const REAL *r, idx rs,        \
          REAL *out, idx os)                                                             \
{                                                                                        \
    for (idx jc = 0; jc < nyc; ++jc) {                                                   \
        const REAL *r0 = r + fj[jc] * rs, *rm = r0 - rs, *rp = r0 + rs;                  \
        REAL *o = out + jc * os;                                                         \
        for (idx ic = 0; ic < nxc; ++ic) {                                               \
            const idx f = fi[ic];                                                        \
            const REAL below = wmx[ic] * rm[f - 1] + rm[f] + wpx[ic] * rm[f + 1];        \
            const REAL centre = wmx[ic] * r0[f - 1] + r0[f] + wpx[ic] * r0[f + 1];       \
            const REAL above = wmx[ic] * rp[f - 1] + rp[f] + wpx[ic] * rp[f + 1];        \
            o[ic] = wmy[jc] * below + centre + wpy[jc] * above;                          \
        }                                                                                \
    }                                                                                    \
}

/* x[j][i] += P x_c over the owned fine nodes: left / right coarse columns lx, rx with the
 * right one's weight wx, rows ly, ry, wy, indexing the coarse patch (row length cs); x has
 * row length xs_ */
#define DEFINE_INTERPOLATE(NAME, REAL)                                                   \
void NAME(idx nxo, idx nyo, const idx *lx, const idx *rx, const REAL *wx,                \
          const idx *ly, const idx *ry, const REAL *wy, const REAL *xc, idx cs,          \
          REAL *x, idx xs_)                                                              \
{                                                                                        \
    for (idx j = 0; j < nyo; ++j) {                                                      \
        const REAL *low = xc + ly[j] * cs, *high = xc + ry[j] * cs;                      \
        const REAL up = wy[j], down = (REAL)1.0 - wy[j];                                 \
        REAL *o = x + j * xs_;                                                           \
        for (idx i = 0; i < nxo; ++i) {                                                  \
            const REAL right = wx[i], left = (REAL)1.0 - wx[i];                          \
            o[i] += down * (left * low[lx[i]] + right * low[rx[i]])                      \
                  + up * (left * high[lx[i]] + right * high[rx[i]]);                     \
        }                                                                                \
    }                                                                                    \
}

DEFINE_DOWN(mg_down, double)
DEFINE_POST(mg_post, double, double)
DEFINE_RESTRICT(mg_restrict, double)
DEFINE_INTERPOLATE(mg_interpolate, double)

DEFINE_DOWN(mg_down_single, float)
DEFINE_POST(mg_post_single, float, float)
DEFINE_POST(mg_post_single_out, float, double)      /* the finest level: into CG's vector */
DEFINE_RESTRICT(mg_restrict_single, float)
DEFINE_INTERPOLATE(mg_interpolate_single, float)
