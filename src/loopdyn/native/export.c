/* The entry points of an exported library (loopdyn.io.export_c): one state per call, over the
 * same chain (chain.c) and drivers (runtime.c) loopdyn runs.  LDX(name) is the library's
 * prefixed name and LDX_PARAMETER_VALUES its parameters at export, both defined before this
 * text; the calling convention is documented in the generated header.
 */
#define LD_INDEX 9                 /* an index array that is not a partition */

/* ind (nind distinct indices in 0..LD_N-1, or NULL for fallback) into ind_out and the other
 * LD_N - nind coordinates, ascending, into dep_out. */
static int split(const int *ind, int nind, const int *fallback, int *ind_out, int *dep_out)
{
    int taken[LD_N] = {0}, ndep = 0;
    if (!ind) ind = fallback;
    for (int j = 0; j < nind; j++) {
        if (ind[j] < 0 || ind[j] >= LD_N || taken[ind[j]]) return LD_INDEX;
        taken[ind[j]] = 1;
        ind_out[j] = ind[j];
    }
    for (int i = 0; i < LD_N; i++)
        if (!taken[i]) dep_out[ndep++] = i;
    return LD_OK;
}

static const double *parameters(const double *p)
{
    return p ? p : LDX_PARAMETER_VALUES;
}

int LDX(inverse_dynamics)(const double *p, double t, const double *q, const double *u, const double *ud,
                          const int *ind_u, double *tau, double *cond)
{
    int ind[SZ(LD_P)], dep[SZ(LD_M)], bad = 0;
    double c = 0.0, growth = 0.0, sign = 0.0, out[SZ(LD_K)];
    if (split(ind_u, LD_P, LDX(independent_speeds), ind, dep)) return LD_INDEX;
    const int code = ld_inverse_dynamics(parameters(p), 1, 1, &t, q, u, ud, ind, dep, LDX_COND_LIMIT, LDX_COND_LIMIT,
                                         out, &c, &growth, &sign, &bad);
    if (cond) *cond = c;
    if (!code)
        for (int j = 0; j < LD_K; j++) tau[j] = out[j];
    return code;
}

int LDX(forward_dynamics)(const double *p, double t, const double *q, const double *u, const double *tau,
                          const int *ind_u, double *qd, double *ud)
{
    int ind[SZ(LD_P)], dep[SZ(LD_M)], bad = 0;
    const double none[1] = {0.0};
    if (split(ind_u, LD_P, LDX(independent_speeds), ind, dep)) return LD_INDEX;
    return ld_forward_dynamics(parameters(p), 1, 1, &t, q, u, LD_K ? tau : none, ind, dep, qd, ud, &bad);
}

/* Newton on the dependent coordinates (the complement of ind_q), from q in place (chain.c). */
static int newton_on(const double *p, double t, double *q, const int *ind_q, double tol, int max_iter,
                     double accept, double *residual)
{
    int ind[SZ(LD_NQ)], dep[SZ(LD_MH)], code = LD_OK;
    double res = 0.0, tr[2 * LD_N];
    if (split(ind_q, LD_NQ, LDX(independent_coordinates), ind, dep)) return LD_INDEX;
    if (max_iter < 1) return LD_FAILED;
    if (LD_MH) {
        ld_work_t *w = LD_ALLOC(sizeof(ld_work_t));     /* zeroed on the sparse path (codegen) */
        if (!w) return LD_MEMORY;
        w->p = parameters(p);
        ld_trig(q, tr);
        code = newton(w, q, t, dep, tol, max_iter, &res, accept, 0, tr);
        free(w);
    }
    if (residual) *residual = res;
    return code;
}

int LDX(assemble)(const double *p, double t, double *q, const int *ind_q, double tol, int max_iter, double *residual)
{
    return newton_on(p, t, q, ind_q, tol, max_iter, tol, residual);
}

int LDX(newton_step)(const double *p, double t, double *q, const int *ind_q, double *residual)
{
    /* tol 0: no convergence test stops it before the step; any finite residual is accepted */
    return newton_on(p, t, q, ind_q, 0.0, 1, INFINITY, residual);
}
