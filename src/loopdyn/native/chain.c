/* The numeric chain of the runtime in the precision `real`: LU, eq. (12), eq. (20), Newton, and
 * one evaluation of the partitioned right-hand side.  The generated source holds it twice:
 * real = double with R(name) = name, and real = long double with R(name) = name_x, the second
 * used near singular positions (see rhs() in runtime.c).  <tgmath.h> makes fabs, sqrt and the
 * groups' sin, cos, pow follow the type of their arguments.
 */
/* LU with partial pivoting in place (LAPACK's row swaps over whole rows). */
LD_KERNEL static LD_INLINE int R(lu)(int n, real *a, int *piv)
{
    for (int k = 0; k < n; k++) {
        int p = k;
        real big = fabs(a[k * n + k]);
        for (int i = k + 1; i < n; i++)
            if (fabs(a[i * n + k]) > big) { big = fabs(a[i * n + k]); p = i; }
        piv[k] = p;
        if (!(big > 0.0) || !isfinite(big)) return LD_SINGULAR;
        if (p != k)
            for (int j = 0; j < n; j++) { real s = a[k * n + j]; a[k * n + j] = a[p * n + j]; a[p * n + j] = s; }
        const real inv = 1.0 / a[k * n + k];
        for (int i = k + 1; i < n; i++) {
            const real l = a[i * n + k] * inv;
            a[i * n + k] = l;
            if (l != 0.0)
                for (int j = k + 1; j < n; j++) a[i * n + j] -= l * a[k * n + j];
        }
    }
    return LD_OK;
}

/* Solve with the factors of lu() for nrhs right-hand sides stored row-major in b (n x nrhs). */
LD_KERNEL static LD_INLINE void R(lu_solve)(int n, const real *a, const int *piv, real *b, int nrhs)
{
    for (int k = 0; k < n; k++)
        if (piv[k] != k)
            for (int j = 0; j < nrhs; j++) { real s = b[k * nrhs + j]; b[k * nrhs + j] = b[piv[k] * nrhs + j]; b[piv[k] * nrhs + j] = s; }
    for (int i = 1; i < n; i++)
        for (int k = 0; k < i; k++)
            if (a[i * n + k] != 0.0)
                for (int j = 0; j < nrhs; j++) b[i * nrhs + j] -= a[i * n + k] * b[k * nrhs + j];
    for (int i = n - 1; i >= 0; i--) {
        for (int k = i + 1; k < n; k++)
            if (a[i * n + k] != 0.0)
                for (int j = 0; j < nrhs; j++) b[i * nrhs + j] -= a[i * n + k] * b[k * nrhs + j];
        for (int j = 0; j < nrhs; j++) b[i * nrhs + j] /= a[i * n + i];
    }
}

/* lu() and lu_solve() not inlined, for the whole stacked system of eq. (20): at its size (LD_N)
 * an inlined copy only makes the build slower (the N = 10 four-bar 1.5 -> 2.1 s) */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static int R(lu_stacked)(real *a, int *piv) { return R(lu)(LD_N, a, piv); }
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static void R(lu_solve_stacked)(const real *a, const int *piv, real *b) { R(lu_solve)(LD_N, a, piv, b, 1); }

static real R(max_abs)(int n, const real *x)
{
    real big = 0.0;
    for (int i = 0; i < n; i++) big = fabs(x[i]) > big ? fabs(x[i]) : big;
    return big;
}

/* 1 / the largest entry of a row of LD_N: each row of a Jacobian is scaled to unit size before it
 * is factored, since near a singular position whole rows shrink together (the flat N four-bar),
 * and scaled they stay well conditioned. */
static real R(row_scale)(const real *row)
{
    const real big = R(max_abs)(LD_N, row);
    return big > 0.0 ? 1.0 / big : 1.0;
}

/* The row-scaled LU of a dependent block Ĵ, kept to solve further right-hand sides. */
typedef struct {
    int n, piv[SZ(LD_M)];
    real lu[SZ(LD_M * LD_M)], sc[SZ(LD_M)];
} R(ld_factor_t);

/* The chain's work arrays in this precision, one set for each function below that needs them
 * (they nest: evaluate calls newton, eliminate and accelerations).  They live on the heap, one
 * allocation per call of a driver (runtime.c): on the stack the n x n ones overflowed it near
 * n = 270 (8 MiB). */
typedef struct {
    struct {
        real M[LD_N * LD_N], h[LD_N], Q[SZ(LD_N * LD_K)], J[SZ(LD_M * LD_N)], bias[SZ(LD_M)], V[LD_N * LD_N];
        real wk[LD_N], X[SZ(LD_M * (LD_P + 1))], B[SZ(LD_N * LD_P)], A[LD_N * LD_N], f[LD_N];
        int piv[LD_N];
        R(ld_factor_t) F;
    } acc;                                   /* accelerations() */
    struct {
        real f[SZ(LD_MH)], Phi[SZ(LD_MH * LD_N)], A[SZ(LD_MH * LD_MH)];
        int piv[SZ(LD_MH)];
    } newton;                                /* newton() */
    struct {
        real J[SZ(LD_M * LD_N)], w[SZ(LD_M)], V[LD_N * LD_N], wk[LD_N], X[SZ(LD_M * (LD_P + 1))];
        real B[SZ(LD_N * LD_P)], d[LD_N], ud[LD_N], tau[SZ(LD_K)];
        R(ld_factor_t) F;
    } eval;                                  /* evaluate() */
    const double *p;                         /* the parameters the groups take */
    struct ld_law_work *law;                 /* the input law's (evaluate() only; runtime.c) */
} R(ld_work_t);

/* Ĵ⁻¹ b in place for a right-hand side b (F->n) in the unscaled rows. */
LD_MAYBE_UNUSED static void R(factor_solve)(const R(ld_factor_t) *F, real *b)
{
    for (int i = 0; i < F->n; i++) b[i] *= F->sc[i];
    R(lu_solve)(F->n, F->lu, F->piv, b, 1);
}

/* The sign of det Ĵ (rows scaled, which keeps it) from its factors: along a continuous motion it
 * changes only through a singular configuration, however far apart the samples. */
static double R(lu_sign)(int n, const real *lu, const int *piv)
{
    double sign = 1.0;
    for (int k = 0; k < n; k++) {
        if (piv[k] != k) sign = -sign;
        if (lu[k * n + k] < 0.0) sign = -sign;
    }
    return sign;
}

LD_MAYBE_UNUSED static double R(factor_sign)(const R(ld_factor_t) *F)
{
    return R(lu_sign)(F->n, F->lu, F->piv);
}

/* X = Ĵ⁻¹ [-A_ind | -w] for a rows x LD_N matrix A (J or ∂f/∂q) split by ind/dep: the
 * dependent rows of B and d in eq. (12).  X is rows x (nind + 1); w may be NULL.
 * *growth = max |X[:, :nind]|, which grows like 1/σ_min(Ĵ): the cheap conditioning proxy.
 * The factors of Ĵ are left in *f. */
LD_KERNEL static int R(eliminate)(int rows, const real *A, const real *w, const int *ind, const int *dep,
                     real *X, real *growth, R(ld_factor_t) *f)
{
    const int nind = LD_N - rows, cols = nind + 1;
    f->n = rows;
    for (int i = 0; i < rows; i++) {
        const real sc = f->sc[i] = R(row_scale)(A + i * LD_N);
        for (int j = 0; j < rows; j++) f->lu[i * rows + j] = sc * A[i * LD_N + dep[j]];
        for (int j = 0; j < nind; j++) X[i * cols + j] = -sc * A[i * LD_N + ind[j]];
        X[i * cols + nind] = w ? -sc * w[i] : 0.0;
    }
    if (R(lu)(rows, f->lu, f->piv)) return LD_SINGULAR;
    R(lu_solve)(rows, f->lu, f->piv, X, cols);
    if (growth) {
        real big = 0.0;
        for (int i = 0; i < rows; i++) for (int j = 0; j < nind; j++) big = fabs(X[i * cols + j]) > big ? fabs(X[i * cols + j]) : big;
        *growth = big;
    }
    return isfinite(R(max_abs)(rows * cols, X)) ? LD_OK : LD_SINGULAR;
}

/* B (LD_N x LD_P) and d (LD_N) of eq. (12) from X of eliminate(). */
LD_KERNEL static void R(spread)(const real *X, const int *ind, const int *dep, real *B, real *d)
{
    memset(B, 0, sizeof(real) * SZ(LD_N * LD_P));
    for (int j = 0; j < LD_P; j++) B[ind[j] * LD_P + j] = 1.0;
    for (int i = 0; i < LD_M; i++) {
        for (int j = 0; j < LD_P; j++) B[dep[i] * LD_P + j] = X[i * (LD_P + 1) + j];
        if (d) d[dep[i]] = X[i * (LD_P + 1) + LD_P];
    }
}

/* Bᵀ Y (LD_P x cols, into out_m) and Bᵀ v (LD_P, into out_v) for Y (LD_N x cols, row stride ldy):
 * the projections onto the independent motions in eq. (19) and (20); B's zeros are skipped. */
LD_KERNEL static void R(project)(const real *B, const real *Y, int cols, int ldy, const real *v, real *out_m,
                    real *out_v)
{
    for (int r = 0; r < LD_P; r++) {
        real s = 0.0;
        for (int c = 0; c < cols; c++) out_m[r * cols + c] = 0.0;
        for (int i = 0; i < LD_N; i++) {
            const real b = B[i * LD_P + r];
            if (b == 0.0) continue;
            s += b * v[i];
            for (int c = 0; c < cols; c++) out_m[r * cols + c] += b * Y[i * ldy + c];
        }
        out_v[r] = s;
    }
}

/* u̇ from the stacked system [BᵀM; J] u̇ = [Bᵀ(Qτ - h); -(J̇u + ẇ)] (eq. 20), and q̇ = V u + wk.
 * B (LD_N x LD_P) of the partition ind_u/dep_u at the state, or NULL to form it here. */
static int R(accelerations)(R(ld_work_t) *work, const real *q, const real *u, real t, const real *tau,
                            const int *ind_u, const int *dep_u, const real *B, real *qd, real *ud)
{
    real *restrict M = work->acc.M, *restrict h = work->acc.h, *restrict Q = work->acc.Q, *restrict J = work->acc.J;
    real *restrict bias = work->acc.bias;
    real *restrict V = work->acc.V, *restrict wk = work->acc.wk, *restrict X = work->acc.X;
    real *restrict Bs = work->acc.B, *restrict A = work->acc.A;
    real *restrict f = work->acc.f;
    int *piv = work->acc.piv;
    R(ld_dynamics)(q, u, t, work->p, M, h, Q, J, bias, V, wk);
    if (!B) {
        if (LD_M && R(eliminate)(LD_M, J, NULL, ind_u, dep_u, X, NULL, &work->acc.F)) return LD_SINGULAR;
        R(spread)(X, ind_u, dep_u, Bs, NULL);
        B = Bs;
    }
    for (int i = 0; i < LD_N; i++) {
        f[i] = -h[i];
        for (int j = 0; j < LD_K; j++) f[i] += Q[i * SZ(LD_K) + j] * tau[j];
    }
    R(project)(B, M, LD_N, LD_N, f, A, ud);
    for (int i = 0; i < LD_M; i++) {
        for (int c = 0; c < LD_N; c++) A[(LD_P + i) * LD_N + c] = J[i * LD_N + c];
        ud[LD_P + i] = -bias[i];
    }
    if (R(lu_stacked)(A, piv)) return LD_SINGULAR;
    R(lu_solve_stacked)(A, piv, ud);
    for (int i = 0; i < LD_N; i++) {
        real s = wk[i];
        for (int j = 0; j < LD_N; j++) s += V[i * LD_N + j] * u[j];
        qd[i] = s;
    }
    return isfinite(R(max_abs)(LD_N, ud)) ? LD_OK : LD_SINGULAR;
}

/* --- position level: Newton on the dependent coordinates -------------------------------------- */
static int R(newton)(R(ld_work_t) *work, real *q, real t, const int *dep_q, real tol, int max_iter, real *res,
                     real accept)
{
    real *restrict f = work->newton.f, *restrict Phi = work->newton.Phi, *restrict A = work->newton.A;
    real last = INFINITY;
    int *piv = work->newton.piv;
    for (int it = 0; it <= max_iter; it++) {
        R(ld_position)(q, t, work->p, f, Phi);
        real r = 0.0, dist = 0.0;
        for (int i = 0; i < LD_MH; i++) r += f[i] * f[i];
        *res = sqrt(r);
        if (!isfinite(*res)) return LD_NEWTON;
        for (int i = 0; i < LD_MH; i++) {
            const real sc = R(row_scale)(Phi + i * LD_N);
            for (int j = 0; j < LD_MH; j++) A[i * LD_MH + j] = sc * Phi[i * LD_N + dep_q[j]];
            f[i] *= sc;
            dist = fmax(dist, fabs(f[i]));
        }
        /* converged when |f| and each row's residual over its size, the distance it measures in
         * q, are below tol: near a singular position the rows vanish together and |f| is small
         * long before q is (|f| 1e-13 left q 4e-12 off 0.04 rad from the flat N four-bar) */
        if ((dist <= tol && *res <= tol) || it == max_iter) break;
        if (R(lu)(LD_MH, A, piv)) return LD_NEWTON;
        R(lu_solve)(LD_MH, A, piv, f, 1);
        for (int j = 0; j < LD_MH; j++) q[dep_q[j]] -= f[j];
        const real size = R(max_abs)(LD_MH, f);
        if (size <= 1e3 * tol && size > 0.9 * last) break;     /* steps at rounding stop shrinking */
        last = size;
    }
    return *res <= accept ? LD_OK : LD_NEWTON;
}


/* One evaluation of the partitioned right-hand side: q (entering as Newton's start) completed
 * by Newton, u by eq. (12), q̇ and dy/dt = [q̇_ind, u̇_ind] by eq. (20).  *shrink is the spread
 * of Ĵ's row sizes (largest / smallest): near a singular position where Ĵ's rows vanish together
 * (the flat N four-bar) it grows like 1 / distance, although the row-scaled Ĵ stays well
 * conditioned; Newton's leftover, eq. (12) and eq. (20) then amplify rounding by that much each. */
static int R(evaluate)(const ld_rhs_t *c, R(ld_work_t) *work, real t, const real *y, real *q, real *u, real *qd,
                       real *dy, double *growth, double *shrink)
{
    real *restrict J = work->eval.J, *restrict w = work->eval.w, *restrict V = work->eval.V;
    real *restrict wk = work->eval.wk, *restrict X = work->eval.X;
    real *restrict B = work->eval.B, *restrict d = work->eval.d, *restrict ud = work->eval.ud;
    real *restrict tau = work->eval.tau, res, g = 0.0;
    R(ld_factor_t) *F = &work->eval.F;
    for (int j = 0; j < LD_NQ; j++) q[c->ind_q[j]] = y[j];
    /* Newton's tolerance follows the precision: its leftover is what the window amplifies */
    {   /* Newton aims LD_NEWTON_AIM below the tolerance (its leftover is noise in every stage, which
         * the error estimate reads as error from rest on) and accepts 100 times it */
        const real tol = c->tol * (REAL_EPSILON / DBL_EPSILON);
        if (LD_MH && R(newton)(work, q, t, c->dep_q, LD_NEWTON_AIM * tol, 20, &res, 100.0 * tol)) return LD_NEWTON;
    }
    memset(d, 0, sizeof(real) * LD_N);
    *shrink = 1.0;
    if (LD_M) {
        R(ld_velocity)(q, t, work->p, J, w, V, wk);
        if (R(eliminate)(LD_M, J, w, c->ind_u, c->dep_u, X, &g, F)) return LD_SINGULAR;
        real lo = F->sc[0], hi = F->sc[0];
        for (int i = 1; i < LD_M; i++) { lo = fmin(lo, F->sc[i]); hi = fmax(hi, F->sc[i]); }
        *shrink = (double)(hi / lo);
    }
    R(spread)(X, c->ind_u, c->dep_u, B, d);
    for (int i = 0; i < LD_N; i++) {
        real v = d[i];
        for (int j = 0; j < LD_P; j++) v += B[i * LD_P + j] * y[LD_NQ + j];
        u[i] = v;
    }
    if (c->law == LD_LAW_CONSTANT) {           /* the common case: no copy of the state */
        for (int j = 0; j < LD_K; j++) tau[j] = c->tau[j];
    } else {   /* the input law works in double: a controller does not need the long double repetition */
        double qs[LD_N], us[LD_N], taus[SZ(LD_K)];
        for (int i = 0; i < LD_N; i++) { qs[i] = (double)q[i]; us[i] = (double)u[i]; }
        if (ld_inputs(c, work->law, (double)t, qs, us, taus)) return LD_SINGULAR;
        for (int j = 0; j < LD_K; j++) tau[j] = taus[j];
    }
    if (R(accelerations)(work, q, u, t, tau, c->ind_u, c->dep_u, B, qd, ud)) return LD_SINGULAR;
    *growth = (double)g;
    for (int j = 0; j < LD_NQ; j++) dy[j] = qd[c->ind_q[j]];
    for (int j = 0; j < LD_P; j++) dy[LD_NQ + j] = ud[c->ind_u[j]];
    return LD_OK;
}
