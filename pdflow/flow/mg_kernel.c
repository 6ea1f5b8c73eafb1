/* The multigrid V-cycle's work on a 9-point stencil level, fused (pdflow/flow/vcycle.py).
 *
 * A level holds its symmetric operator as the stencil of pdflow/flow/operator.py: the
 * diagonal over the owned nodes and four forward weights (east, north, north-east,
 * north-west) over the ghosted patch, the owned nodes and one ring around them.  Vectors
 * live on that patch too (row length s = nxo + 2, the first owned node at s + 1), their ring
 * filled by a halo exchange; beyond a physical side the ring stays zero, and so do the
 * weights toward it.  One damped Jacobi sweep with w = omega / diag before and after the
 * coarse correction, as PETSc's PCMG does with Richardson/Jacobi smoothers:
 *
 *   mg_down         x = w b (ring too, from zero), r = b - A x
 *   mg_restrict     b_c = P^T r, P the bilinear interpolation (pdflow/flow/multigrid.py)
 *   mg_interpolate  x += P x_c
 *   mg_post         out = x + w (b - A x)
 *
 * so that a level costs two passes of its stencil where the matrix-based cycle pays two
 * products, a restriction and an interpolation through AIJ matrices, and eight vector
 * operations.  Interpolation and restriction are tensor products of the 1D rules: every
 * fine node takes its left and right coarse node with weights (1 - w, w), so a coarse node
 * gathers from its fine node and that node's two neighbours (the arrays give, per coarse
 * node, the fine node and the two neighbours' weights).  Plain C, standard headers only.
 */
#include <stddef.h>

typedef ptrdiff_t idx;

#ifndef MG_SOURCE_SHA256
#define MG_SOURCE_SHA256 ""
#endif
const char *mg_source_sha256(void) { return MG_SOURCE_SHA256; }

/* (A x) at owned node a of the row whose centre pointers are given (as q1_stencil_apply) */
#define STENCIL_ROW_POINTERS(row)                                                        \
    const double *xc = x + (row), *xs = xc - s, *xn = xc + s;                           \
    const double *ec = e + (row), *nc = n + (row), *ns = n + (row) - s;                 \
    const double *nec = ne + (row), *nes = ne + (row) - s - 1;                          \
    const double *nwc = nw + (row), *nws = nw + (row) - s + 1;

#define STENCIL_AT(a)                                                                    \
    (d[a] * xc[a] + ec[a] * xc[(a) + 1] + ec[(a) - 1] * xc[(a) - 1]                      \
     + nc[a] * xn[a] + ns[a] * xs[a] + nec[a] * xn[(a) + 1] + nes[a] * xs[(a) - 1]        \
     + nwc[a] * xn[(a) - 1] + nws[a] * xs[(a) + 1])

/* x = w b over the whole patch; r = b - A x over the owned nodes */
void mg_down(idx nxo, idx nyo, const double *diag, const double *e, const double *n,
             const double *ne, const double *nw, const double *w, const double *b,
             double *x, double *r)
{
    const idx s = nxo + 2, total = (nyo + 2) * s;
    for (idx k = 0; k < total; ++k)
        x[k] = w[k] * b[k];
    for (idx j = 0; j < nyo; ++j) {
        const idx row = (j + 1) * s + 1;
        STENCIL_ROW_POINTERS(row)
        const double *d = diag + j * nxo, *bc = b + row;
        double *rc = r + row;
        for (idx a = 0; a < nxo; ++a)
            rc[a] = bc[a] - STENCIL_AT(a);
    }
}

/* out = x + w (b - A x) over the owned nodes; out has row length out_stride */
void mg_post(idx nxo, idx nyo, const double *diag, const double *e, const double *n,
             const double *ne, const double *nw, const double *w, const double *b,
             const double *x, double *out, idx out_stride)
{
    const idx s = nxo + 2;
    for (idx j = 0; j < nyo; ++j) {
        const idx row = (j + 1) * s + 1;
        STENCIL_ROW_POINTERS(row)
        const double *d = diag + j * nxo, *bc = b + row, *wc = w + row;
        double *o = out + j * out_stride;
        for (idx a = 0; a < nxo; ++a)
            o[a] = xc[a] + wc[a] * (bc[a] - STENCIL_AT(a));
    }
}

/* out[jc][ic] = sum over the 3 x 3 fine nodes around fine (fi[ic], fj[jc]) of the rules'
 * weights times r; fi, fj index the fine patch (row length rs), out has row length os */
void mg_restrict(idx nxc, idx nyc, const idx *fi, const double *wmx, const double *wpx,
                 const idx *fj, const double *wmy, const double *wpy, const double *r,
                 idx rs, double *out, idx os)
{
    for (idx jc = 0; jc < nyc; ++jc) {
        const double *r0 = r + fj[jc] * rs, *rm = r0 - rs, *rp = r0 + rs;
        double *o = out + jc * os;
        for (idx ic = 0; ic < nxc; ++ic) {
            const idx f = fi[ic];
            const double below = wmx[ic] * rm[f - 1] + rm[f] + wpx[ic] * rm[f + 1];
            const double centre = wmx[ic] * r0[f - 1] + r0[f] + wpx[ic] * r0[f + 1];
            const double above = wmx[ic] * rp[f - 1] + rp[f] + wpx[ic] * rp[f + 1];
            o[ic] = wmy[jc] * below + centre + wpy[jc] * above;
        }
    }
}

/* x[j][i] += P x_c over the owned fine nodes: left / right coarse columns lx, rx with the
 * right one's weight wx, rows ly, ry, wy, indexing the coarse patch (row length cs); x has
 * row length xs_ */
void mg_interpolate(idx nxo, idx nyo, const idx *lx, const idx *rx, const double *wx,
                    const idx *ly, const idx *ry, const double *wy, const double *xc,
                    idx cs, double *x, idx xs_)
{
    for (idx j = 0; j < nyo; ++j) {
        const double *low = xc + ly[j] * cs, *high = xc + ry[j] * cs;
        const double up = wy[j], down = 1.0 - wy[j];
        double *o = x + j * xs_;
        for (idx i = 0; i < nxo; ++i) {
            const double right = wx[i], left = 1.0 - wx[i];
            o[i] += down * (left * low[lx[i]] + right * low[rx[i]])
                  + up * (left * high[lx[i]] + right * high[rx[i]]);
        }
    }
}
