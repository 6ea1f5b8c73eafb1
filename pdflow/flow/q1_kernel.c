/* Matrix-free Q1 coupling of pdflow's flow and solid (pdflow/flow/stencil.py).
 *
 * On the uniform grid every Q1 element has the same 4 x 8 coupling block Qt_e (the integral
 * of N_p div N_u, q1.coupling_matrix(h).T) times its Biot coefficient alpha_e, so the two
 * products the staggered step needs,
 *
 *     flow row:      (Qt du)_a  = sum_e alpha_e  sum_m  Qt_e[a][m] du_e[m]
 *     momentum row:  (Q p)_m    = sum_e alpha_e  sum_a  Qt_e[a][m] p_e[a],
 *
 * are element loops over the rank's elements, reading and writing the ghosted local arrays
 * of the PETSc DMDAs in place: 8 + 8 bytes a point of coefficients and vectors instead of
 * the 216 bytes an assembled Qt holds (18 nonzeros a row), and one pass over memory.
 *
 * A box is the rank's element range (owned elements and the mirror elements that straddle a
 * symmetry or clamped side) and the layout of the two local arrays.  Corners outside the
 * node grid (beyond a mirror side) are skipped in the flow row, as the assembled matrix
 * skips their rows, and read as p = 0 in the momentum row; there they still receive force,
 * which the caller folds onto the images.  Plain C, no headers beyond the standard ones.
 */
#include <stddef.h>

typedef ptrdiff_t idx;

typedef struct {
    idx ei0, ej0, nei, nej;      /* first element (lower-left node), elements along x, y */
    idx nx, ny;                  /* node grid */
    idx p_gx, p_gy, p_stride;    /* origin and row length of the ghosted p array */
    idx u_gx, u_gy, u_stride;    /* origin and row length (nodes) of the ghosted u array */
} q1_box;

static const int CI[4] = {0, 1, 1, 0}, CJ[4] = {0, 0, 1, 1};

#ifndef Q1_SOURCE_SHA256
#define Q1_SOURCE_SHA256 ""
#endif
const char *q1_source_sha256(void) { return Q1_SOURCE_SHA256; }

static int inside(const q1_box *b, idx i, idx j)
{
    return i >= 0 && i < b->nx && j >= 0 && j < b->ny;
}

/* offsets of node (i, j) in the ghosted p array, and of its u_x in the ghosted u array */
static idx p_at(const q1_box *b, idx i, idx j)
{
    return (j - b->p_gy) * b->p_stride + (i - b->p_gx);
}

static idx u_at(const q1_box *b, idx i, idx j)
{
    return 2 * ((j - b->u_gy) * b->u_stride + (i - b->u_gx));
}

/* p_out[a] += (Qt du)_a over the box's elements; alpha has nej x nei entries. */
void q1_divergence(const q1_box *b, const double *qt, const double *alpha,
                   const double *u, double *p_out)
{
    for (idx ej = 0; ej < b->nej; ++ej) {
        for (idx ei = 0; ei < b->nei; ++ei) {
            const idx i = b->ei0 + ei, j = b->ej0 + ej;
            const double a = alpha[ej * b->nei + ei];
            double ue[8];
            for (int k = 0; k < 4; ++k) {
                const double *uk = u + u_at(b, i + CI[k], j + CJ[k]);
                ue[2 * k] = uk[0];
                ue[2 * k + 1] = uk[1];
            }
            for (int k = 0; k < 4; ++k) {
                const idx ci = i + CI[k], cj = j + CJ[k];
                if (!inside(b, ci, cj))
                    continue;
                double s = 0.0;
                for (int m = 0; m < 8; ++m)
                    s += qt[8 * k + m] * ue[m];
                p_out[p_at(b, ci, cj)] += a * s;
            }
        }
    }
}

/* f_out[m] += (Q p)_m over the box's elements, corners beyond the node grid included. */
void q1_pressure_force(const q1_box *b, const double *qt, const double *alpha,
                       const double *p, double *f_out)
{
    for (idx ej = 0; ej < b->nej; ++ej) {
        for (idx ei = 0; ei < b->nei; ++ei) {
            const idx i = b->ei0 + ei, j = b->ej0 + ej;
            const double a = alpha[ej * b->nei + ei];
            double pe[4];
            for (int k = 0; k < 4; ++k) {
                const idx ci = i + CI[k], cj = j + CJ[k];
                pe[k] = inside(b, ci, cj) ? p[p_at(b, ci, cj)] : 0.0;
            }
            for (int m = 0; m < 8; ++m) {
                double s = 0.0;
                for (int k = 0; k < 4; ++k)
                    s += qt[8 * k + m] * pe[k];
                const int corner = m / 2;
                f_out[u_at(b, i + CI[corner], j + CJ[corner]) + m % 2] += a * s;
            }
        }
    }
}

