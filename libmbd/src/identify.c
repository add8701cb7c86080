/* identify.c - base parameters of a stacked regressor and identification of the inertial
 * parameters from measurements (docs/theory.md, "Identification").
 *
 * Base parameters: a Householder QR with column pivoting of the stacked regressor
 * W P = Q [R1 R2; 0 0] picks r independent columns; the others are W_D = W_B R1^-1 R2, so
 * W pi = W_B beta with beta = pi_B + R1^-1 R2 pi_D = K pi.
 * Identification: beta by weighted least squares (Householder QR of sqrt(w) W_B), then full
 * parameters by Dykstra's alternating projections between the parameters that reproduce
 * beta and the physical ones (each body's pseudo-inertia J = [Sigma h; h^T m] positive
 * semi-definite, with Sigma = tr(I)/2 1 - I: positive mass, PSD inertia and the triangle
 * inequality together), in coordinates where J's Frobenius norm is the Euclidean norm, so
 * that both steps are exact projections. Not a hot path: these functions allocate.
 * Tall stacks: both factorisations see their matrix only through orthogonal-invariant
 * steps (column norms, Householder reflections, least squares), which give the same result
 * on A and on R of A = Q R. So a large stack is first reduced to its R factor by
 * SuiteSparseQR (no column ordering, no rank detection: an n x n R), and the dense code
 * runs on R: the same rank, columns and mapping, at a cost of the multifrontal QR. */
#include <math.h>
#include <string.h>

#include <SuiteSparseQR_C.h>

#include "identify_internal.h"
#include "internal.h"
#include "mbd_derivatives.h"

long mbd__spqr_min_entries = MBD__SPQR_MIN_ENTRIES_DEFAULT;

/* whether an m x n stack takes the SuiteSparseQR reduction */
static int use_spqr(int m, int n)
{
    return m >= 2 * n && (double)m * (double)n >= (double)mbd__spqr_min_entries;
}

#define DEFAULT_RANK_TOL 1e-9
#define DYKSTRA_MAX_ITER 20000
#define DYKSTRA_TOL 1e-13
#define SQRT2 1.41421356237309504880
#define PIVOT_TIE 1e-9

/* ---- dense linear algebra (column-major m x n: A[i + m j]) ---- */

/* Householder vector for x[0..n): x := v with v[0] = 1 implied by the return beta, alpha the
 * new leading entry; returns beta (0: nothing to do) */
static double householder(double *x, int n, double *alpha)
{
    double s = 0.0;
    for (int i = 1; i < n; i++)
        s += x[i] * x[i];
    double x0 = x[0], nrm = sqrt(x0 * x0 + s);
    if (nrm == 0.0) {
        *alpha = 0.0;
        return 0.0;
    }
    double a = x0 >= 0.0 ? -nrm : nrm;
    double v0 = x0 - a;
    for (int i = 1; i < n; i++)
        x[i] /= v0;
    x[0] = 1.0;
    *alpha = a;
    return (a - x0) / a;   /* 2 / (v^T v) with v = (1, x[1..]/v0) */
}

/* y[0..n) -= beta v (v^T y) */
static void reflect(const double *v, double beta, double *y, int n)
{
    double s = 0.0;
    for (int i = 0; i < n; i++)
        s += v[i] * y[i];
    s *= beta;
    for (int i = 0; i < n; i++)
        y[i] -= s * v[i];
}

/* QR with column pivoting of A (m x n, column-major, overwritten: R in the upper triangle);
 * perm[k] = the original column in position k. Returns min(m, n). */
static int qr_pivoted(double *A, int m, int n, int *perm)
{
    int kmax = m < n ? m : n;
    for (int j = 0; j < n; j++)
        perm[j] = j;
    for (int k = 0; k < kmax; k++) {
        /* the column of largest remaining norm, recomputed (exact, O(m n) per step); one
           that is larger by less than PIVOT_TIE does not displace an earlier one, so that
           the choice among columns of equal norm (a regressor has many) does not depend on
           their rounding: the same on the stack as on its R factor */
        int p = k;
        double best = -1.0;
        for (int j = k; j < n; j++) {
            double s = 0.0;
            const double *c = A + (size_t)m * j;
            for (int i = k; i < m; i++)
                s += c[i] * c[i];
            if (s > best * (1.0 + PIVOT_TIE)) {
                best = s;
                p = j;
            }
        }
        if (p != k) {
            double *a = A + (size_t)m * k, *b = A + (size_t)m * p;
            for (int i = 0; i < m; i++) {
                double t = a[i]; a[i] = b[i]; b[i] = t;
            }
            int t = perm[k]; perm[k] = perm[p]; perm[p] = t;
        }
        double *col = A + (size_t)m * k + k, alpha;
        double beta = householder(col, m - k, &alpha);
        if (beta != 0.0)
            for (int j = k + 1; j < n; j++)
                reflect(col, beta, A + (size_t)m * j + k, m - k);
        col[0] = alpha;
        for (int i = 1; i < m - k; i++)
            col[i] = 0.0;
    }
    return kmax;
}

/* The R factor of the column-major m x n A (m >= n) by SuiteSparseQR, into R (n x n,
 * column-major; upper triangular but for SPQR's column order, which R E^T undoes), so that
 * A^T A = R^T R. 0, or a failure's status (with its message). */
static int spqr_reduce(const double *A, int m, int n, double *R, const char *fn)
{
    cholmod_common cc;
    if (!cholmod_l_start(&cc))
        return mbd__fail(MBD_ERR_NOMEM, "%s: cholmod_l_start failed", fn);
    size_t nnz = 0;
    for (size_t k = 0; k < (size_t)m * (size_t)n; k++)
        nnz += A[k] != 0.0;
    cholmod_sparse *As = cholmod_l_allocate_sparse((size_t)m, (size_t)n, nnz ? nnz : 1, 1, 1, 0,
                                                   CHOLMOD_REAL, &cc);
    cholmod_sparse *Rs = NULL;
    SuiteSparse_long *E = NULL;
    int rc = MBD_OK;
    if (!As) {
        rc = mbd__fail(MBD_ERR_NOMEM, "%s: out of memory for SuiteSparseQR", fn);
    } else {
        SuiteSparse_long *Ap = As->p, *Ai = As->i, at = 0;
        double *Ax = As->x;
        for (int j = 0; j < n; j++) {
            Ap[j] = at;
            const double *c = A + (size_t)m * j;
            for (int i = 0; i < m; i++)
                if (c[i] != 0.0) {
                    Ai[at] = i;
                    Ax[at++] = c[i];
                }
        }
        Ap[n] = at;
        SuiteSparse_long e = SuiteSparseQR_C(SPQR_ORDERING_FIXED, SPQR_NO_TOL, n, 0, As, NULL,
                                             NULL, NULL, NULL, &Rs, &E, NULL, NULL, NULL, &cc);
        if (e < 0 || !Rs || Rs->nrow > (size_t)n || Rs->ncol != (size_t)n)
            rc = mbd__fail(MBD_ERR_NOMEM, "%s: SuiteSparseQR failed (status %d)", fn, cc.status);
    }
    if (!rc) {
        const SuiteSparse_long *Rp = Rs->p, *Ri = Rs->i;
        const double *Rx = Rs->x;
        memset(R, 0, (size_t)n * (size_t)n * sizeof *R);
        for (int k = 0; k < n; k++) {
            double *c = R + (size_t)n * (E ? (int)E[k] : k);   /* R E^T */
            for (SuiteSparse_long t = Rp[k]; t < Rp[k + 1]; t++)
                c[Ri[t]] = Rx[t];
        }
    }
    cholmod_l_free_sparse(&As, &cc);
    cholmod_l_free_sparse(&Rs, &cc);
    if (E)
        cholmod_l_free((size_t)n, sizeof *E, E, &cc);
    cholmod_l_finish(&cc);
    return rc;
}

/* singular values of the upper-triangular r x r R (column-major, leading dimension ld) by
 * one-sided Jacobi on a copy: the condition number's extremes */
static double condition_number(const double *R, int r, int ld, double *work)
{
    double *U = work;
    for (int j = 0; j < r; j++)
        for (int i = 0; i < r; i++)
            U[i + (size_t)r * j] = i <= j ? R[i + (size_t)ld * j] : 0.0;
    for (int sweep = 0; sweep < 60; sweep++) {
        double off = 0.0;
        for (int p = 0; p < r; p++)
            for (int q = p + 1; q < r; q++) {
                double *a = U + (size_t)r * p, *b = U + (size_t)r * q, al = 0, be = 0, ga = 0;
                for (int i = 0; i < r; i++) {
                    al += a[i] * a[i];
                    be += b[i] * b[i];
                    ga += a[i] * b[i];
                }
                if (ga == 0.0 || fabs(ga) <= 1e-15 * sqrt(al * be))
                    continue;
                off = fmax(off, fabs(ga) / sqrt(al * be));
                double zeta = (be - al) / (2.0 * ga);
                double t = (zeta >= 0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
                double c = 1.0 / sqrt(1.0 + t * t), s = c * t;
                for (int i = 0; i < r; i++) {
                    double x = a[i], y = b[i];
                    a[i] = c * x - s * y;
                    b[i] = s * x + c * y;
                }
            }
        if (off < 1e-15)
            break;
    }
    double smax = 0.0, smin = INFINITY;
    for (int j = 0; j < r; j++) {
        double s = 0.0;
        for (int i = 0; i < r; i++)
            s += U[i + (size_t)r * j] * U[i + (size_t)r * j];
        s = sqrt(s);
        smax = fmax(smax, s);
        smin = fmin(smin, s);
    }
    return smin > 0.0 ? smax / smin : INFINITY;
}

/* symmetric 4x4 eigen-decomposition by cyclic Jacobi: A = V diag(w) V^T (V column vectors) */
static void sym4_eigen(const double A[16], double w[4], double V[16])
{
    double a[16];
    memcpy(a, A, sizeof a);
    for (int i = 0; i < 16; i++)
        V[i] = (i % 5 == 0);
    for (int sweep = 0; sweep < 50; sweep++) {
        double off = 0.0, tot = 0.0;
        for (int i = 0; i < 16; i++) {
            tot += a[i] * a[i];
            if (i % 5)
                off += a[i] * a[i];
        }
        if (off <= 1e-30 * tot || off == 0.0)
            break;
        for (int p = 0; p < 4; p++)
            for (int q = p + 1; q < 4; q++) {
                double apq = a[4 * p + q];
                if (apq == 0.0)
                    continue;
                double theta = (a[4 * q + q] - a[4 * p + p]) / (2.0 * apq);
                double t = (theta >= 0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
                double c = 1.0 / sqrt(t * t + 1.0), s = t * c;
                for (int k = 0; k < 4; k++) {   /* columns p, q */
                    double x = a[4 * k + p], y = a[4 * k + q];
                    a[4 * k + p] = c * x - s * y;
                    a[4 * k + q] = s * x + c * y;
                }
                for (int k = 0; k < 4; k++) {   /* rows p, q */
                    double x = a[4 * p + k], y = a[4 * q + k];
                    a[4 * p + k] = c * x - s * y;
                    a[4 * q + k] = s * x + c * y;
                }
                for (int k = 0; k < 4; k++) {
                    double x = V[4 * k + p], y = V[4 * k + q];
                    V[4 * k + p] = c * x - s * y;
                    V[4 * k + q] = s * x + c * y;
                }
            }
    }
    for (int i = 0; i < 4; i++)
        w[i] = a[5 * i];
}

/* ---- the pseudo-inertia ---- */

/* J (4x4 row-major) of one body's ten parameters */
static void pseudo_inertia(const double p[10], double J[16])
{
    double Ixx = p[4], Ixy = p[5], Ixz = p[6], Iyy = p[7], Iyz = p[8], Izz = p[9];
    double half = 0.5 * (Ixx + Iyy + Izz);
    double S[9] = { half - Ixx, -Ixy, -Ixz, -Ixy, half - Iyy, -Iyz, -Ixz, -Iyz, half - Izz };
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++)
            J[4 * r + c] = S[3 * r + c];
        J[4 * r + 3] = J[12 + r] = p[1 + r];
    }
    J[15] = p[0];
}

static void parameters_of(const double J[16], double p[10])
{
    p[0] = J[15];
    p[1] = J[3]; p[2] = J[7]; p[3] = J[11];
    /* I = tr(Sigma) 1 - Sigma */
    double tr = J[0] + J[5] + J[10];
    p[4] = tr - J[0]; p[5] = -J[1]; p[6] = -J[2];
    p[7] = tr - J[5]; p[8] = -J[6]; p[9] = tr - J[10];
}

/* orthonormal coordinates of a symmetric 4x4: the diagonal, then sqrt 2 times the upper
 * triangle */
static const int Z_IDX[10][2] = { { 0, 0 }, { 1, 1 }, { 2, 2 }, { 3, 3 }, { 0, 1 },
                                  { 0, 2 }, { 0, 3 }, { 1, 2 }, { 1, 3 }, { 2, 3 } };

static void z_of(const double J[16], double z[10])
{
    for (int k = 0; k < 10; k++)
        z[k] = J[4 * Z_IDX[k][0] + Z_IDX[k][1]] * (k < 4 ? 1.0 : SQRT2);
}

static void J_of(const double z[10], double J[16])
{
    for (int k = 0; k < 10; k++) {
        double x = z[k] / (k < 4 ? 1.0 : SQRT2);
        J[4 * Z_IDX[k][0] + Z_IDX[k][1]] = J[4 * Z_IDX[k][1] + Z_IDX[k][0]] = x;
    }
}

/* projection of one body's z onto the PSD cone; returns the smallest eigenvalue before */
static double project_psd(double z[10])
{
    double J[16], w[4], V[16], lo = INFINITY;
    J_of(z, J);
    sym4_eigen(J, w, V);
    for (int k = 0; k < 4; k++)
        lo = fmin(lo, w[k]);
    if (lo >= 0.0)
        return lo;
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++) {
            double s = 0.0;
            for (int k = 0; k < 4; k++)
                s += V[4 * r + k] * fmax(w[k], 0.0) * V[4 * c + k];
            J[4 * r + c] = s;
        }
    z_of(J, z);
    return lo;
}

int mbd_pseudo_inertia_min_eigenvalue(const double *pi, int nbody, double *min_eig, int *body)
{
    if (!pi || !min_eig)
        return mbd__fail(MBD_ERR_NULL, "mbd_pseudo_inertia_min_eigenvalue: %s is NULL",
                         pi ? "min_eig" : "pi");
    double lo = INFINITY;
    int at = -1;
    for (int i = 0; i < nbody; i++) {
        double J[16], w[4], V[16];
        pseudo_inertia(pi + 10 * i, J);
        sym4_eigen(J, w, V);
        for (int k = 0; k < 4; k++)
            if (w[k] < lo) {
                lo = w[k];
                at = i;
            }
    }
    *min_eig = lo;
    if (body)
        *body = at;
    return MBD_OK;
}

/* ---- base parameters ---- */

int mbd_base_parameters(const double *W, int rows, int cols, double tol, int *rank,
                        int *independent, double *K)
{
    static const char *fn = "mbd_base_parameters";
    if (!W || !rank || !independent || !K)
        return mbd__fail(MBD_ERR_NULL, "%s: %s is NULL", fn,
                         !W ? "W" : !rank ? "rank" : !independent ? "independent" : "K");
    if (rows < 1 || cols < 1)
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: %d x %d regressor", fn, rows, cols);
    size_t n = (size_t)rows * (size_t)cols;
    int k = mbd__find_nonfinite(W, rows * cols);
    if (k >= 0)
        return mbd__fail(MBD_ERR_NONFINITE, "%s: W[%d] is not finite", fn, k);
    double *A = mbd__alloc(n * sizeof *A);
    int *perm = mbd__alloc((size_t)cols * sizeof *perm);
    if (!A || !perm) {
        mbd__free(A);
        mbd__free(perm);
        return mbd__fail(MBD_ERR_NOMEM, "%s: out of memory", fn);
    }
    for (int i = 0; i < rows; i++)
        for (int j = 0; j < cols; j++)
            A[i + (size_t)rows * j] = W[(size_t)i * cols + j];
    int m = rows;   /* the rows of the matrix factorised: the stack's, or R's */
    if (use_spqr(rows, cols)) {
        double *R = mbd__alloc((size_t)cols * (size_t)cols * sizeof *R);
        int rc = R ? spqr_reduce(A, rows, cols, R, fn)
                   : mbd__fail(MBD_ERR_NOMEM, "%s: out of memory", fn);
        mbd__free(A);
        A = R;
        if (rc) {
            mbd__free(A);
            mbd__free(perm);
            return rc;
        }
        m = cols;
    }
    int kmax = qr_pivoted(A, m, cols, perm);
    if (tol <= 0.0)
        tol = DEFAULT_RANK_TOL;
    double r00 = fabs(A[0]);
    int r = 0;
    while (r < kmax && fabs(A[r + (size_t)m * r]) > tol * r00)
        r++;
    /* K = [1, R1^-1 R2] in the pivoted order: columns of R2 solved by back substitution */
    memset(K, 0, (size_t)r * (size_t)cols * sizeof *K);
    for (int i = 0; i < r; i++) {
        independent[i] = perm[i];
        K[(size_t)i * cols + perm[i]] = 1.0;
    }
    for (int j = r; j < cols; j++) {
        double *x = A + (size_t)m * j;   /* its first r entries are R2's column */
        for (int i = r - 1; i >= 0; i--) {
            double s = x[i];
            for (int l = i + 1; l < r; l++)
                s -= A[i + (size_t)m * l] * x[l];
            x[i] = s / A[i + (size_t)m * i];
        }
        for (int i = 0; i < r; i++) {
            double v = x[i];
            K[(size_t)i * cols + perm[j]] = fabs(v) < 1e-14 ? 0.0 : v;
        }
    }
    *rank = r;
    mbd__free(A);
    mbd__free(perm);
    return r > 0 ? MBD_OK : mbd__fail(MBD_ERR_SINGULAR, "%s: the regressor is zero", fn);
}

/* ---- identification ---- */

/* Dykstra's projections of z0 onto {Kz z = beta} and the PSD cones; *it its iterations.
 * Kz is r x p row-major, Lc the Cholesky factor of Kz Kz^T (lower, row-major). */
static void affine_project(const double *Kz, const double *Lc, int r, int p,
                           const double *beta, const double *x, double *out, double *t)
{
    /* out = x - Kz^T G^-1 (Kz x - beta) */
    for (int i = 0; i < r; i++) {
        double s = -beta[i];
        for (int j = 0; j < p; j++)
            s += Kz[(size_t)i * p + j] * x[j];
        t[i] = s;
    }
    for (int i = 0; i < r; i++) {   /* L y = t */
        for (int l = 0; l < i; l++)
            t[i] -= Lc[(size_t)i * r + l] * t[l];
        t[i] /= Lc[(size_t)i * r + i];
    }
    for (int i = r - 1; i >= 0; i--) {   /* L^T u = y */
        for (int l = i + 1; l < r; l++)
            t[i] -= Lc[(size_t)l * r + i] * t[l];
        t[i] /= Lc[(size_t)i * r + i];
    }
    for (int j = 0; j < p; j++) {
        double s = 0.0;
        for (int i = 0; i < r; i++)
            s += Kz[(size_t)i * p + j] * t[i];
        out[j] = x[j] - s;
    }
}

int mbd_identify(const double *W, const double *y, const double *weights, int rows,
                 int cols, const double *K, const int *independent, int rank,
                 const double *pi_prior, double *beta, double *pi, mbd_identification *rep)
{
    static const char *fn = "mbd_identify";
    if (!W || !y || !K || !independent || !beta)
        return mbd__fail(MBD_ERR_NULL, "%s: %s is NULL", fn,
                         !W ? "W" : !y ? "y" : !K ? "K" : !independent ? "independent" : "beta");
    if (rows < rank || rank < 1 || cols < rank)
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: %d rows, %d columns, rank %d", fn, rows, cols,
                         rank);
    if (pi && cols % 10)
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: physical parameters need 10 columns per body "
                         "(got %d)", fn, cols);
    int k = mbd__find_nonfinite(y, rows);
    if (k >= 0)
        return mbd__fail(MBD_ERR_NONFINITE, "%s: y[%d] is not finite", fn, k);
    for (int i = 0; weights && i < rows; i++)
        if (!(weights[i] >= 0.0) || !isfinite(weights[i]))
            return mbd__fail(MBD_ERR_ARGUMENT, "%s: weight %d is %g", fn, i, weights[i]);
    const int r = rank, p = cols;
    mbd_identification local;
    if (!rep)
        rep = &local;
    double *std_dev = rep == &local ? NULL : rep->std_dev;
    double prior_std = rep == &local ? 0.0 : rep->prior_std;
    memset(rep, 0, sizeof *rep);
    rep->std_dev = std_dev;
    rep->prior_std = prior_std;
    if (!(prior_std >= 0.0) || !isfinite(prior_std))
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: prior_std is %g", fn, prior_std);
    rep->rank = r;
    rep->worst_body = -1;
    /* weighted least squares: QR of [sqrt(w) W_B | sqrt(w) y], with a Gaussian prior on
       beta as r more rows (beta_i - (K pi_prior)_i) / (prior_std |(K pi_prior)_i|) */
    const int use_prior = pi_prior && prior_std > 0.0;
    const int nr = rows + (use_prior ? r : 0);
    double *A = mbd__alloc((size_t)nr * (size_t)(r + 1) * sizeof *A);
    double *work = mbd__alloc((size_t)r * (size_t)r * sizeof *work + sizeof(double));
    if (!A || !work) {
        mbd__free(A);
        mbd__free(work);
        return mbd__fail(MBD_ERR_NOMEM, "%s: out of memory", fn);
    }
    double wsum = 0.0;
    for (int i = 0; i < rows; i++) {
        double s = weights ? sqrt(weights[i]) : 1.0;
        wsum += s * s;
        for (int j = 0; j < r; j++)
            A[i + (size_t)nr * j] = s * W[(size_t)i * cols + independent[j]];
        A[i + (size_t)nr * r] = s * y[i];
    }
    for (int i = 0; use_prior && i < r; i++) {
        double b0 = 0.0;
        for (int j = 0; j < cols; j++)
            b0 += K[(size_t)i * cols + j] * pi_prior[j];
        double s = fabs(b0) > 0.0 ? 1.0 / (prior_std * fabs(b0)) : 0.0;
        for (int j = 0; j < r; j++)
            A[rows + i + (size_t)nr * j] = j == i ? s : 0.0;
        A[rows + i + (size_t)nr * r] = s * b0;
    }
    /* the condition number is that of the columns scaled to unit norm (parameters of
       different units): scale, factorise, and undo the scale on beta */
    double *cscale = mbd__alloc((size_t)r * sizeof *cscale);
    if (!cscale) {
        mbd__free(A);
        mbd__free(work);
        return mbd__fail(MBD_ERR_NOMEM, "%s: out of memory", fn);
    }
    for (int j = 0; j < r; j++) {
        double s = 0.0, *c = A + (size_t)nr * j;
        for (int i = 0; i < nr; i++)
            s += c[i] * c[i];
        cscale[j] = s > 0.0 ? 1.0 / sqrt(s) : 1.0;
        for (int i = 0; i < nr; i++)
            c[i] *= cscale[j];
    }
    /* a tall stack: its R factor from SuiteSparseQR, factorised the same way below */
    int nf = nr;   /* the rows of the matrix factorised */
    if (use_spqr(nr, r + 1)) {
        double *Rr = mbd__alloc((size_t)(r + 1) * (size_t)(r + 1) * sizeof *Rr);
        int rc = Rr ? spqr_reduce(A, nr, r + 1, Rr, fn)
                    : mbd__fail(MBD_ERR_NOMEM, "%s: out of memory", fn);
        mbd__free(A);
        A = Rr;
        if (rc) {
            mbd__free(A);
            mbd__free(work);
            mbd__free(cscale);
            return rc;
        }
        nf = r + 1;
    }
    for (int j = 0; j < r; j++) {
        double *col = A + (size_t)nf * j + j, alpha;
        double b = householder(col, nf - j, &alpha);
        if (b != 0.0)
            for (int l = j + 1; l <= r; l++)
                reflect(col, b, A + (size_t)nf * l + j, nf - j);
        col[0] = alpha;
    }
    for (int i = r - 1; i >= 0; i--) {
        double s = A[i + (size_t)nf * r];
        for (int l = i + 1; l < r; l++)
            s -= A[i + (size_t)nf * l] * beta[l];
        double d = A[i + (size_t)nf * i];
        if (d == 0.0) {
            mbd__free(A);
            mbd__free(work);
            mbd__free(cscale);
            return mbd__fail(MBD_ERR_SINGULAR, "%s: the base regressor is rank deficient", fn);
        }
        beta[i] = s / d;
    }
    double res = 0.0;
    for (int i = r; i < nf; i++)
        res += A[i + (size_t)nf * r] * A[i + (size_t)nf * r];
    rep->residual_rms = wsum > 0.0 ? sqrt(res / wsum) : 0.0;
    rep->condition = condition_number(A, r, nf, work);
    if (std_dev) {
        /* covariance s^2 (R^T R)^-1 with the a posteriori variance factor s^2 = weighted
           residual / (rows - r), the prior's rows counted as data: std_i = s |row i of R^-1| (scaled back) */
        double s2 = nr > r ? res / (nr - r) : 0.0;
        double *Ri = work;   /* R^-1, upper triangular, column-major r x r */
        for (int j = 0; j < r; j++)
            for (int i = j; i >= 0; i--) {
                double x = i == j ? 1.0 : 0.0;
                for (int l = i + 1; l <= j; l++)
                    x -= A[i + (size_t)nf * l] * Ri[l + (size_t)r * j];
                Ri[i + (size_t)r * j] = x / A[i + (size_t)nf * i];
            }
        for (int i = 0; i < r; i++) {
            double n2 = 0.0;
            for (int j = i; j < r; j++)
                n2 += Ri[i + (size_t)r * j] * Ri[i + (size_t)r * j];
            std_dev[i] = sqrt(s2 * n2) * cscale[i];
        }
    }
    for (int i = 0; i < r; i++)
        beta[i] *= cscale[i];
    mbd__free(A);
    mbd__free(work);
    mbd__free(cscale);
    if (!mbd__all_finite(beta, r))
        return mbd__fail(MBD_ERR_NONFINITE, "%s: the fit overflowed", fn);
    if (!pi)
        return MBD_OK;

    /* physical parameters: Dykstra between {K pi = beta} and the PSD pseudo-inertias, in
       z coordinates (pi = T^-1 z per body) */
    const int nb = p / 10;
    double *Kz = mbd__alloc((size_t)r * p * sizeof *Kz);
    double *Lc = mbd__alloc((size_t)r * r * sizeof *Lc);
    double *buf = mbd__alloc((size_t)(6 * p + r) * sizeof *buf);
    if (!Kz || !Lc || !buf) {
        mbd__free(Kz);
        mbd__free(Lc);
        mbd__free(buf);
        return mbd__fail(MBD_ERR_NOMEM, "%s: out of memory", fn);
    }
    double *x = buf, *yk = x + p, *pa = yk + p, *qa = pa + p, *z0 = qa + p, *tmp = z0 + p;
    double *t = tmp + p;
    for (int c = 0; c < 10; c++) {   /* column c of T^-1 */
        double e[10] = { 0 }, J[16], col[10];
        e[c] = 1.0;
        J_of(e, J);
        parameters_of(J, col);
        for (int i = 0; i < r; i++)
            for (int b = 0; b < nb; b++) {
                double s = 0.0;
                for (int l = 0; l < 10; l++)
                    s += K[(size_t)i * p + 10 * b + l] * col[l];
                Kz[(size_t)i * p + 10 * b + c] = s;
            }
    }
    /* Cholesky of Kz Kz^T (positive definite: K has full row rank) */
    int ok = 1;
    for (int i = 0; i < r && ok; i++)
        for (int j = 0; j <= i; j++) {
            double s = 0.0;
            for (int l = 0; l < p; l++)
                s += Kz[(size_t)i * p + l] * Kz[(size_t)j * p + l];
            for (int l = 0; l < j; l++)
                s -= Lc[(size_t)i * r + l] * Lc[(size_t)j * r + l];
            if (i == j) {
                ok = s > 0.0;
                Lc[(size_t)i * r + i] = ok ? sqrt(s) : 1.0;
            } else {
                Lc[(size_t)i * r + j] = s / Lc[(size_t)j * r + j];
            }
        }
    if (!ok) {
        mbd__free(Kz); mbd__free(Lc); mbd__free(buf);
        return mbd__fail(MBD_ERR_SINGULAR, "%s: K is rank deficient", fn);
    }
    for (int b = 0; b < nb; b++) {
        double J[16];
        if (pi_prior) {
            pseudo_inertia(pi_prior + 10 * b, J);
            z_of(J, z0 + 10 * b);
        } else {
            memset(z0 + 10 * b, 0, 10 * sizeof *z0);
        }
    }
    /* the unconstrained answer: the parameters nearest the prior that give beta */
    affine_project(Kz, Lc, r, p, beta, z0, x, t);
    rep->min_eigenvalue = INFINITY;
    for (int b = 0; b < nb; b++) {
        double J[16], w[4], V[16];
        J_of(x + 10 * b, J);
        sym4_eigen(J, w, V);
        for (int l = 0; l < 4; l++)
            if (w[l] < rep->min_eigenvalue) {
                rep->min_eigenvalue = w[l];
                rep->worst_body = b;
            }
    }
    rep->physical = rep->min_eigenvalue >= 0.0;
    double bn = 0.0;
    for (int i = 0; i < r; i++)
        bn += beta[i] * beta[i];
    bn = sqrt(bn);
    if (!rep->physical) {
        memcpy(x, z0, (size_t)p * sizeof *x);
        memset(pa, 0, (size_t)p * sizeof *pa);
        memset(qa, 0, (size_t)p * sizeof *qa);
        int it;
        for (it = 1; it <= DYKSTRA_MAX_ITER; it++) {
            for (int j = 0; j < p; j++)
                tmp[j] = x[j] + pa[j];
            affine_project(Kz, Lc, r, p, beta, tmp, yk, t);
            for (int j = 0; j < p; j++) {
                pa[j] = tmp[j] - yk[j];
                tmp[j] = yk[j] + qa[j];
            }
            double change = 0.0, scale = 0.0;
            for (int b = 0; b < nb; b++)
                project_psd(tmp + 10 * b);   /* in place: tmp is now the new x */
            for (int j = 0; j < p; j++) {
                qa[j] = yk[j] + qa[j] - tmp[j];
                change += (tmp[j] - x[j]) * (tmp[j] - x[j]);
                scale += tmp[j] * tmp[j];
                x[j] = tmp[j];
            }
            double gap = 0.0;
            for (int j = 0; j < p; j++)
                gap += (x[j] - yk[j]) * (x[j] - yk[j]);
            if (change <= DYKSTRA_TOL * DYKSTRA_TOL * scale &&
                gap <= DYKSTRA_TOL * DYKSTRA_TOL * scale)
                break;
        }
        rep->iterations = it > DYKSTRA_MAX_ITER ? DYKSTRA_MAX_ITER : it;
    }
    for (int b = 0; b < nb; b++) {
        double J[16];
        J_of(x + 10 * b, J);
        parameters_of(J, pi + 10 * b);
    }
    /* how far the physical parameters are from reproducing beta */
    double mis = 0.0;
    for (int i = 0; i < r; i++) {
        double s = -beta[i];
        for (int j = 0; j < p; j++)
            s += K[(size_t)i * p + j] * pi[j];
        mis += s * s;
    }
    rep->base_mismatch = bn > 0.0 ? sqrt(mis) / bn : sqrt(mis);
    mbd__free(Kz);
    mbd__free(Lc);
    mbd__free(buf);
    if (rep->physical)
        return MBD_OK;
    return mbd__fail(MBD_WARNING, "%s: the least-squares fit is not physical (body %d's "
                     "pseudo-inertia has eigenvalue %g); projected onto the physical set in %d "
                     "iterations, which moves the base parameters by %g relative", fn,
                     rep->worst_body, rep->min_eigenvalue, rep->iterations, rep->base_mismatch);
}
