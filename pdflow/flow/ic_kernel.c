/* Incomplete Cholesky of level 0 or 1, IC(0) / IC(1), of a symmetric matrix held as CSR rows
 * (sorted columns, the diagonal present), and its preconditioning solve: the blocks of
 * pdflow/flow/block_ic.py (one a rank, block Jacobi).
 *
 * A ~ L D L^T, L unit lower triangular in the pattern of ic_pattern (A's strict lower one,
 * and for level 1 the entries its level-0 updates fill), computed row by row
 * (up-looking): for k < i in row i's pattern, ascending,
 *
 *   L_ik D_k = a_ik - sum_j L_ij D_j L_kj      (j < k in both rows' patterns; a_ik = 0 at fill)
 *   D_i      = a_ii (1 + shift) - sum_k L_ik^2 D_k
 *
 * the sum over the pairs (j) that ic_pairs lists once a pattern (a scatter of row i's
 * positions into ``where`` finds them).  A pivot D_i <= PIVOT_TOL a_ii stops the
 * factorisation and returns i + 1 (the caller shifts the diagonal and tries again); 0 on
 * success.  The solve z = (L D L^T)^-1 r reads L^T's rows only (its CSR made once a
 * pattern, its values gathered after each factorisation), both ways.  Plain C,
 * standard headers only.
 */
#include <stddef.h>

typedef ptrdiff_t idx;
/* the entries of the index arrays: a rank's block and its factor stay below 2^31 entries */
typedef int ind;

#ifndef IC_SOURCE_SHA256
#define IC_SOURCE_SHA256 ""
#endif
const char *ic_source_sha256(void) { return IC_SOURCE_SHA256; }

#define PIVOT_TOL 1e-12

/* The pattern of L for IC(levels), levels 0 or 1, into lptr (n + 1) and lcol (``room``
 * entries), with amap the position in A's values of each L entry (-1: a fill entry, zero in
 * A) and dpos the position of each row's diagonal; ``mark`` is n entries of -1 (left so).
 * Level 1 adds to row i the columns j < i that the update by a level-0 entry (i, k) fills:
 * j in row k's upper part (A's pattern symmetric).  Returns the entries of L, -(i + 1) for
 * a row i without its diagonal, or -(n + 1) when ``room`` is too small. */
idx ic_pattern(idx n, const ind *ptr, const ind *col, idx levels, idx room, ind *lptr,
               ind *lcol, ind *amap, ind *dpos, ind *mark)
{
    idx count = 0;
    lptr[0] = 0;
    for (idx i = 0; i < n; i++) {
        idx start = count;
        dpos[i] = -1;
        for (idx e = ptr[i]; e < ptr[i + 1] && col[e] <= i; e++) {
            if (col[e] == i) {
                dpos[i] = e;
                break;
            }
            if (count == room)
                return -(n + 1);
            mark[col[e]] = i;
            amap[count] = e;
            lcol[count++] = col[e];
        }
        if (dpos[i] < 0)
            return -(i + 1);
        idx level0 = count;
        for (idx e = start; levels > 0 && e < level0; e++) {
            idx k = lcol[e];
            for (idx f = ptr[k]; f < ptr[k + 1]; f++) {
                idx j = col[f];
                if (j <= k || j >= i || mark[j] == i)
                    continue;
                if (count == room)
                    return -(n + 1);
                mark[j] = i;
                amap[count] = -1;
                lcol[count++] = j;
            }
        }
        /* ascending columns (insertion sort of a few entries, amap along) */
        for (idx e = start + 1; e < count; e++) {
            idx c = lcol[e], a = amap[e], g = e;
            for (; g > start && lcol[g - 1] > c; g--) {
                lcol[g] = lcol[g - 1];
                amap[g] = amap[g - 1];
            }
            lcol[g] = c;
            amap[g] = a;
        }
        lptr[i + 1] = count;
    }
    for (idx i = 0; i < count; i++)
        mark[lcol[i]] = -1;
    return count;
}

/* The updates of the numeric phase, found once a pattern: for each L entry e = (i, k) the
 * pairs (at, f) of entries (i, j) and (k, j), j < k, in both rows, listed from pstart[e] in
 * pat and pf (``room`` entries); ``where`` is n entries of -1 (left so).  Returns the pairs,
 * or -1 when ``room`` is too small. */
idx ic_pairs(idx n, const ind *lptr, const ind *lcol, idx room, ind *pstart, ind *pat,
             ind *pf, ind *where)
{
    idx count = 0;
    for (idx i = 0; i < n; i++) {
        for (idx e = lptr[i]; e < lptr[i + 1]; e++)
            where[lcol[e]] = e;
        for (idx e = lptr[i]; e < lptr[i + 1]; e++) {
            idx k = lcol[e];
            pstart[e] = count;
            for (idx f = lptr[k]; f < lptr[k + 1]; f++) {
                idx at = where[lcol[f]];
                if (at < 0)
                    continue;
                if (count == room)
                    return -1;
                pat[count] = at;
                pf[count++] = f;
            }
        }
        for (idx e = lptr[i]; e < lptr[i + 1]; e++)
            where[lcol[e]] = -1;
    }
    pstart[lptr[n]] = count;
    return count;
}

/* The numeric factorisation into lval (L's entries in lcol's order), ld (L D: lval times the
 * pivot of its column) and dinv (1 / D), by the pairs of ic_pairs: no branch on the
 * pattern in the loop. */
idx ic_factor(idx n, const double *val, const ind *lptr, const ind *lcol, const ind *amap,
              const ind *dpos, const ind *pstart, const ind *pat, const ind *pf, double shift,
              double *lval, double *ld, double *dinv)
{
    for (idx i = 0; i < n; i++) {
        double diag = val[dpos[i]] * (1.0 + shift);
        for (idx e = lptr[i]; e < lptr[i + 1]; e++) {
            double s = amap[e] >= 0 ? val[amap[e]] : 0.0;
            for (idx q = pstart[e]; q < pstart[e + 1]; q++)
                s -= lval[pat[q]] * ld[pf[q]];
            ld[e] = s;
            lval[e] = s * dinv[lcol[e]];
            diag -= lval[e] * s;
        }
        if (!(diag > PIVOT_TOL * val[dpos[i]]))
            return i + 1;
        dinv[i] = 1.0 / diag;
    }
    return 0;
}

/* uval[t] = lval[perm[t]]: L's entries in the order of its transpose's rows (L^T in CSR,
 * for the backward solve's gathers) */
void ic_transpose(idx count, const ind *perm, const double *lval, double *uval)
{
    for (idx t = 0; t < count; t++)
        uval[t] = lval[perm[t]];
}

/* s - sum of row i's entries times z, in two partial sums, so that a row waits on half the
 * chain of the rows it reads (the backward solve's z_i waits on z_i+1, z_i+2) */
static inline double less_row(double s, idx i, const ind *ptr, const ind *col,
                              const double *val, const double *z)
{
    double t = 0.0;
    idx e = ptr[i], hi = ptr[i + 1];
    for (; e + 1 < hi; e += 2) {
        s -= val[e] * z[col[e]];
        t -= val[e + 1] * z[col[e + 1]];
    }
    if (e < hi)
        s -= val[e] * z[col[e]];
    return s + t;
}

/* z = (L D L^T)^-1 r by L^T's rows (uptr, ucol, uval) alone: forward as scatters of each
 * finished z_i along its row, backward as gathers, D^-1 in the backward pass */
void ic_solve(idx n, const ind *uptr, const ind *ucol, const double *uval, const double *dinv,
              const double *r, double *z)
{
    for (idx i = 0; i < n; i++)
        z[i] = r[i];
    for (idx i = 0; i < n; i++) {
        double x = z[i];
        for (idx e = uptr[i]; e < uptr[i + 1]; e++)
            z[ucol[e]] -= uval[e] * x;
    }
    for (idx i = n - 1; i >= 0; i--)
        z[i] = less_row(z[i] * dinv[i], i, uptr, ucol, uval, z);
}
