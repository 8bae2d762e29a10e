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

/* Solve with the factors of lu() for nrhs right-hand sides stored row-major in b (n x nrhs, row
 * stride ldb >= nrhs). */
LD_KERNEL static LD_INLINE void R(lu_solve)(int n, const real *a, const int *piv, real *b, int nrhs, int ldb)
{
    for (int k = 0; k < n - 1; k++)        /* piv[n - 1] is n - 1 (which a strict build cannot tell) */
        if (piv[k] != k)
            for (int j = 0; j < nrhs; j++) { real s = b[k * ldb + j]; b[k * ldb + j] = b[piv[k] * ldb + j]; b[piv[k] * ldb + j] = s; }
    for (int i = 1; i < n; i++)
        for (int k = 0; k < i; k++)
            if (a[i * n + k] != 0.0)
                for (int j = 0; j < nrhs; j++) b[i * ldb + j] -= a[i * n + k] * b[k * ldb + j];
    for (int i = n - 1; i >= 0; i--) {
        for (int k = i + 1; k < n; k++)
            if (a[i * n + k] != 0.0)
                for (int j = 0; j < nrhs; j++) b[i * ldb + j] -= a[i * n + k] * b[k * ldb + j];
        for (int j = 0; j < nrhs; j++) b[i * ldb + j] /= a[i * n + i];
    }
}

/* lu() and lu_solve() not inlined, for the whole stacked system of eq. (20): at its size (LD_N)
 * an inlined copy only makes the build slower (the N = 10 four-bar 1.5 -> 2.1 s) */
#if !LD_SPARSE
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static int R(lu_stacked)(real *a, int *piv) { return R(lu)(LD_N, a, piv); }
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static void R(lu_solve_stacked)(const real *a, const int *piv, real *b) { R(lu_solve)(LD_N, a, piv, b, 1, 1); }
#endif

/* max |x|, or NaN if x holds one: a bare `>` never takes a NaN, and the finiteness checks below
 * must see one made anywhere upstream, not only an inf (the flag keeps the loop branch-free). */
static real R(max_abs)(int n, const real *x)
{
    real big = 0.0;
    int nan = 0;
    for (int i = 0; i < n; i++) {
        big = fabs(x[i]) > big ? fabs(x[i]) : big;
        nan |= x[i] != x[i];
    }
    return nan ? (real)NAN : big;
}

/* Whether a factored Ĵ (its row-scaled U's diagonal u_kk, given as d[k * step], or their
 * reciprocals: the test is the same) is singular to rounding: min |u_kk| <= 64 ε max |u_kk|.
 * Row-scaled, a valid partition keeps the ratio near 1 even 1e-9 rad from the flat N four-bar; a
 * partition that is singular there (a coupler angle of the parallel N four-bar) leaves a
 * rounding-sized pivot that `big > 0` lets through, with the growth proxy still at 1. */
static int R(degenerate)(int n, const real *d, int step)
{
    real lo = INFINITY, hi = 0.0;
    for (int k = 0; k < n; k++) {
        const real v = fabs(d[k * step]);
        lo = v < lo ? v : lo;
        hi = v > hi ? v : hi;
    }
    return n > 0 && !(lo > 64.0 * REAL_EPSILON * hi);
}

/* 1 / the largest entry of a row of LD_N: each row of a Jacobian is scaled to unit size before it
 * is factored, since near a singular position whole rows shrink together (the flat N four-bar),
 * and scaled they stay well conditioned. */
LD_MAYBE_UNUSED static real R(row_scale)(const real *row)
{
    const real big = R(max_abs)(LD_N, row);
    return big > 0.0 ? 1.0 / big : 1.0;
}

#if LD_SPARSE && !defined(LD_PLAN_DEFINED)      /* once, whatever the precision */
#define LD_PLAN_DEFINED
/* The rows and columns of a dependent block Ĵ in an order that makes it banded: kl and ku its lower
 * and upper bandwidths in that order, and Ĵ stored by rows of its band and fill (LAPACK's gbtrf
 * layout by rows): entry (i, j) at i * ld + j - i + kl, ld = 2 kl + ku + 1.  The order is the
 * cheapest band (LU and solves) of two kinds: the rows as they come (loop by loop) with the
 * columns in the order of their first appearance down them, or of their last (a platform's
 * coordinates, in every loop, then come after the loops' own); and rows and columns together in
 * the order a breadth-first search from one row meets them (Cuthill-McKee on the graph of rows
 * and columns, from each row, forwards and reversed), with its own column order or the columns
 * again by first or last appearance.  The 2RSS+PPaP's integrated partition: kl, ku 2, 5 -> 1, 3
 * (its inverse dynamics' partition and the N four-bar's keep theirs: on the structural pattern
 * no search is cheaper).  Ties keep the first kind.  Made for one partition at its first use and
 * checked at each (the partition is chosen at run time): any partition works, a wide band only
 * costs more (kl = ku = rows - 1 is the dense LU). */
typedef struct {
    int pat;                 /* the pattern's id (each unit has its own copy of the patterns) */
    int made, rows, has_ind, kl, ku, ld;
    int ind[SZ(LD_N)], dep[SZ(LD_M)];
    int slot[LD_N];          /* coordinate c: its column of Ĵ (>= 0), or -1 - j for ind[j] */
    int order[SZ(LD_M)];     /* Ĵ's column s: its index in dep */
    int to[SZ(LD_NNZ)];      /* nonzero e of the pattern: its place in the band (>= 0), or -1 - its
                              * place in [A_ind | w] (rows x (nind + 1), Ĵ's rows) */
    double sign;             /* of the two permutations (det Ĵ in dep's order has sign * this) */
    int row[SZ(LD_M)];       /* the pattern's row i: its row of Ĵ */
} ld_plan_t;

static int plan_fits(const ld_plan_t *P, const ld_pattern_t *pat, int rows, const int *ind, const int *dep)
{
    if (!P->made || P->pat != pat->id || P->rows != rows || P->has_ind != (ind != NULL)) return 0;
    if (memcmp(P->dep, dep, sizeof(int) * rows)) return 0;
    return !ind || !memcmp(P->ind, ind, sizeof(int) * (LD_N - rows));
}

/* The cost of the band with rows at P->row and columns at P->slot (LU and solves; kl, ku set). */
static int plan_cost(ld_plan_t *P, const ld_pattern_t *pat, int rows)
{
    P->kl = P->ku = 0;
    for (int i = 0; i < rows; i++)
        for (int e = pat->ptr[i]; e < pat->ptr[i + 1]; e++) {
            const int s = P->slot[pat->col[e]], r = P->row[i];
            if (s < 0) continue;
            P->kl = r - s > P->kl ? r - s : P->kl;
            P->ku = s - r > P->ku ? s - r : P->ku;
        }
    return rows * P->kl * (P->kl + P->ku + 1) + (LD_N - rows + 1) * rows * (2 * P->kl + P->ku + 1);
}

/* dep's coordinates marked in P->slot (-2 - LD_N - j for dep[j]): the columns not placed yet. */
static void plan_unplace(ld_plan_t *P, int rows, const int *dep)
{
    for (int j = 0; j < rows; j++) P->slot[dep[j]] = -2 - LD_N - j;
}

/* Ĵ's columns in the order of their first appearance down its rows (by_last 0) or of their last,
 * ties in the order they have (prev[s]: the index in dep of column s; NULL: dep's order). */
static void plan_columns(ld_plan_t *P, const ld_pattern_t *pat, int rows, const int *dep, int by_last,
                         const int *prev)
{
    int key[SZ(LD_M)], next = 0;
    plan_unplace(P, rows, dep);
    for (int j = 0; j < rows; j++) key[j] = -1;
    for (int i = 0; i < rows; i++)
        for (int e = pat->ptr[i]; e < pat->ptr[i + 1]; e++) {
            const int j = -2 - LD_N - P->slot[pat->col[e]], r = P->row[i];
            if (j >= 0 && (key[j] < 0 || (by_last ? r > key[j] : r < key[j]))) key[j] = r;
        }
    int start[SZ(LD_M) + 1] = {0};              /* stable by key (a counting sort); a column no row holds
                                                 * (Ĵ singular) last */
    for (int j = 0; j < rows; j++) start[key[j] < 0 ? rows : key[j]]++;
    for (int r = 0; r <= rows; r++) {
        const int count = start[r];
        start[r] = next, next += count;
    }
    for (int s = 0; s < rows; s++) {
        const int j = prev ? prev[s] : s;
        P->slot[dep[j]] = start[key[j] < 0 ? rows : key[j]]++;
    }
}

/* Rows (P->row) and columns (P->slot) in the order a breadth-first search from row start meets
 * them: a row's columns not yet met, then those columns' rows not yet met (a row or column the
 * search does not reach comes after, in index order); reversed with reverse. */
static void plan_search(ld_plan_t *P, const ld_pattern_t *pat, int rows, const int *dep, const int *colptr,
                        const int *colrow, int start, int reverse)
{
    int rq[SZ(LD_M)], cq[SZ(LD_M)], nr = 0, nc = 0, head = 0;
    plan_unplace(P, rows, dep);
    for (int i = 0; i < rows; i++) P->row[i] = -1;
    while (nr < rows) {
        if (head == nr) {                              /* the next row not met yet starts a new search */
            int i = start;
            while (P->row[i] >= 0) i = (i + 1) % rows;
            P->row[i] = nr, rq[nr++] = i;
        }
        const int i = rq[head++], c0 = nc;
        for (int e = pat->ptr[i]; e < pat->ptr[i + 1]; e++) {
            const int j = -2 - LD_N - P->slot[pat->col[e]];
            if (j >= 0) cq[nc] = j, P->slot[dep[j]] = nc++;
        }
        for (int s = c0; s < nc; s++)                  /* the rows of the columns just placed */
            for (int k = colptr[cq[s]]; k < colptr[cq[s] + 1]; k++)
                if (P->row[colrow[k]] < 0) P->row[colrow[k]] = nr, rq[nr++] = colrow[k];
    }
    for (int j = 0; j < rows; j++)
        if (P->slot[dep[j]] < -1) P->slot[dep[j]] = nc++;
    if (reverse) {
        for (int i = 0; i < rows; i++) P->row[i] = rows - 1 - P->row[i];
        for (int j = 0; j < rows; j++) P->slot[dep[j]] = rows - 1 - P->slot[dep[j]];
    }
}

/* The searches start from LD_PLAN_STARTS rows at most, spread over Ĵ (every row of the small
 * models; the N = 40 four-bar's plan 0.70 -> 0.24 ms). */
#define LD_PLAN_STARTS 16
#define LD_PLAN_CANDIDATES(rows) (2 + 6 * ((rows) < LD_PLAN_STARTS ? (rows) : LD_PLAN_STARTS))

/* Candidate k < LD_PLAN_CANDIDATES(rows) of plan_make(): 0, 1 the rows as they come, the columns
 * by first / last appearance; 2 + 6 s + 3 reverse + c the search from start s (reversed or not),
 * its own columns (c = 2) or those by first / last appearance (c = 0, 1). */
static void plan_candidate(ld_plan_t *P, const ld_pattern_t *pat, int rows, const int *dep, const int *colptr,
                           const int *colrow, int k)
{
    int prev[SZ(LD_M)];
    if (k < 2) {
        for (int i = 0; i < rows; i++) P->row[i] = i;
        plan_columns(P, pat, rows, dep, k, NULL);
        return;
    }
    const int starts = (LD_PLAN_CANDIDATES(rows) - 2) / 6;
    plan_search(P, pat, rows, dep, colptr, colrow, (k - 2) / 6 * rows / starts, ((k - 2) / 3) % 2);
    for (int j = 0; j < rows; j++) prev[P->slot[dep[j]]] = j;
    if ((k - 2) % 3 < 2) plan_columns(P, pat, rows, dep, (k - 2) % 3, prev);
}

/* The sign of a permutation of 0 .. n-1 (p[i] the image of i) from its cycles. */
static double perm_sign(int n, const int *p)
{
    int seen[SZ(LD_M)] = {0}, cycles = 0;
    for (int j = 0; j < n; j++) {
        if (seen[j]) continue;
        cycles++;
        for (int k = j; !seen[k]; k = p[k]) seen[k] = 1;
    }
    return (n - cycles) % 2 ? -1.0 : 1.0;
}

/* not inlined into band_fill(), which runs at every sample and plan_make() once a partition: inlined,
 * its search took the registers of band_fill()'s loop (2RSS+PPaP batched RHS 1.07-1.11x) */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static void plan_make(ld_plan_t *P, const ld_pattern_t *pat, int rows, const int *ind, const int *dep)
{
    const int cols = LD_N - rows + 1;
    int colptr[SZ(LD_M) + 1] = {0}, colrow[SZ(LD_NNZ)] = {0}, fill[SZ(LD_M)], best = -1, choice = 0;
    P->pat = pat->id, P->rows = rows, P->has_ind = ind != NULL;
    for (int c = 0; c < LD_N; c++) P->slot[c] = -1;                /* independent, ind not given */
    for (int j = 0; ind && j < LD_N - rows; j++) P->ind[j] = ind[j], P->slot[ind[j]] = -1 - j;
    for (int j = 0; j < rows; j++) P->dep[j] = dep[j];
    plan_unplace(P, rows, dep);                    /* the rows of each column, for the search */
    for (int i = 0; i < rows; i++)
        for (int e = pat->ptr[i]; e < pat->ptr[i + 1]; e++) {
            const int j = -2 - LD_N - P->slot[pat->col[e]];
            if (j >= 0) colptr[j + 1]++;
        }
    for (int j = 0; j < rows; j++) colptr[j + 1] += colptr[j], fill[j] = colptr[j];
    for (int i = 0; i < rows; i++)
        for (int e = pat->ptr[i]; e < pat->ptr[i + 1]; e++) {
            const int j = -2 - LD_N - P->slot[pat->col[e]];
            if (j >= 0) colrow[fill[j]++] = i;
        }
    for (int k = 0; k < LD_PLAN_CANDIDATES(rows); k++) {      /* the candidates, then the cheapest again */
        plan_candidate(P, pat, rows, dep, colptr, colrow, k);
        const int cost = plan_cost(P, pat, rows);
        if (best < 0 || cost < best) best = cost, choice = k;
    }
    plan_candidate(P, pat, rows, dep, colptr, colrow, choice);
    plan_cost(P, pat, rows);
    for (int j = 0; j < rows; j++) P->order[P->slot[dep[j]]] = j;
    P->ld = 2 * P->kl + P->ku + 1;
    for (int i = 0; i < rows; i++)
        for (int e = pat->ptr[i]; e < pat->ptr[i + 1]; e++) {
            const int s = P->slot[pat->col[e]], r = P->row[i];
            P->to[e] = s >= 0 ? r * P->ld + s - r + P->kl : -1 - (r * cols + (-1 - s));
        }
    P->sign = perm_sign(rows, P->order) * perm_sign(rows, P->row);
    P->made = 1;
}
/* the largest scratch of eliminate(): rows x (nind + 1) for J or for ∂f/∂q */
#define LD_XMAX (LD_M * (LD_P + 1) > LD_MH * (LD_NQ + 1) ? LD_M * (LD_P + 1) : LD_MH * (LD_NQ + 1))
#endif

/* The row-scaled LU of a dependent block Ĵ, kept to solve further right-hand sides. */
typedef struct {
    int n, piv[SZ(LD_M)];
#if LD_SPARSE
    ld_plan_t plan;          /* the sparse path: band holds the banded LU of Ĵ in the plan's layout */
    real band[SZ(LD_M * 3 * LD_M)], dinv[SZ(LD_M)], tmp[SZ(LD_XMAX)];
#else
    real lu[SZ(LD_M * LD_M)];
#endif
    real sc[SZ(LD_M)];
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
#if LD_SPARSE
        real d[LD_N], Md[LD_N], MB[SZ(LD_N * LD_P)], r[SZ(LD_M)], res[LD_N], rho[SZ(LD_M)], du[LD_N];
#endif
    } acc;                                   /* accelerations() */
    struct {
        real f[SZ(LD_MH)], Phi[SZ(LD_MH * LD_N)], A[SZ(LD_MH * LD_MH)];
        int piv[SZ(LD_MH)];
#if LD_SPARSE
        R(ld_factor_t) F;
#endif
    } newton;                                /* newton() */
    struct {
        real J[SZ(LD_M * LD_N)], w[SZ(LD_M)], V[LD_N * LD_N], wk[LD_N], X[SZ(LD_M * (LD_P + 1))];
        real B[SZ(LD_N * LD_P)], d[LD_N], ud[LD_N], tau[SZ(LD_K)];
        R(ld_factor_t) F;
    } eval;                                  /* evaluate() */
    const double *p;                         /* the parameters the groups take */
    struct ld_law_work *law;                 /* the input law's (evaluate() only; runtime.c) */
} R(ld_work_t);


/* The sign of det Ĵ (rows scaled, which keeps it) from its factors: along a continuous motion it
 * changes only through a singular configuration, however far apart the samples. */
LD_MAYBE_UNUSED static double R(lu_sign)(int n, const real *lu, const int *piv)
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
#if LD_SPARSE
    double sign = F->plan.sign;
    for (int k = 0; k < F->n; k++) {
        if (F->piv[k] != k) sign = -sign;
        if (F->band[k * F->plan.ld + F->plan.kl] < 0.0) sign = -sign;
    }
    return sign;
#else
    return R(lu_sign)(F->n, F->lu, F->piv);
#endif
}

#if LD_SPARSE
/* --- the sparse path: Ĵ banded in the plan's column order, J and M read by their patterns ------- */
/* Ĵ of the rows x LD_N matrix A (pattern pat) split by ind/dep into f's band, each row scaled to
 * unit size as on the dense path (row_scale: the largest of its nonzeros); with Y (ind given), the
 * right-hand sides [-A_ind | -w] of eliminate() in the same scale into Y (rows x (nind + 1); w
 * may be NULL: its column is then 0). */
static void R(band_fill)(R(ld_factor_t) *f, const ld_pattern_t *pat, int rows, const real *A, const real *w,
                         const int *ind, const int *dep, real *Y)
{
    ld_plan_t *P = &f->plan;
    const int cols = LD_N - rows + 1;
    if (!plan_fits(P, pat, rows, ind, dep)) plan_make(P, pat, rows, ind, dep);
    f->n = rows;
    memset(f->band, 0, sizeof(real) * rows * P->ld);
    if (Y) memset(Y, 0, sizeof(real) * rows * cols);
    for (int i = 0; i < rows; i++) {
        const real *a = A + i * LD_N;
        real big = 0.0;
        for (int e = pat->ptr[i]; e < pat->ptr[i + 1]; e++)       /* a NaN passes into the band, then X */
            big = fabs(a[pat->col[e]]) > big ? fabs(a[pat->col[e]]) : big;
        const real sc = f->sc[i] = big > 0.0 ? 1.0 / big : 1.0;
        for (int e = pat->ptr[i]; e < pat->ptr[i + 1]; e++) {
            const int to = P->to[e];
            if (to >= 0) f->band[to] = sc * a[pat->col[e]];
            else if (Y) Y[-1 - to] = -sc * a[pat->col[e]];
        }
        if (Y && w) Y[P->row[i] * cols + cols - 1] = -sc * w[i];
    }
}

/* The LU with partial pivoting of band_fill()'s Ĵ in place, as LAPACK's gbtf2: a pivot comes from
 * the kl rows below the diagonal, U's rows grow to kl + ku past it, L's multipliers stay where
 * they were computed (band_solve() applies the row swaps step by step).  O(rows kl (kl + ku)). */
static LD_INLINE int R(band_lu_k)(R(ld_factor_t) *f, const int kl)
{
    const int n = f->n, w = f->plan.kl + f->plan.ku, ld = f->plan.ld;
    real *a = f->band + kl;                      /* (i, j) at a[i * (ld - 1) + j] */
    const int st = ld - 1;
    for (int k = 0; k < n; k++) {
        const int last = k + kl < n - 1 ? k + kl : n - 1, end = k + w < n - 1 ? k + w : n - 1;
        int p = k;
        real big = fabs(a[k * st + k]);
        for (int i = k + 1; i <= last; i++)
            if (fabs(a[i * st + k]) > big) { big = fabs(a[i * st + k]); p = i; }
        f->piv[k] = p;
        if (!(big > 0.0) || !isfinite(big)) return LD_SINGULAR;
        real *restrict rk = a + k * st;
        if (p != k) {
            real *restrict rp = a + p * st;
            for (int j = k; j <= end; j++) { real t = rk[j]; rk[j] = rp[j]; rp[j] = t; }
        }
        const real inv = f->dinv[k] = 1.0 / rk[k];
        for (int i = k + 1; i <= last; i++) {
            real *restrict ri = a + i * st;
            const real l = ri[k] * inv;
            ri[k] = l;
            if (l != 0.0)
                for (int j = k + 1; j <= end; j++) ri[j] -= l * rk[j];
        }
    }
    return LD_OK;
}

/* band_lu_k() with one row below the diagonal as a constant where the plan has it (every plan of
 * the 2RSS+PPaP): the pivot from two candidates, one multiplier a column. */
LD_KERNEL static int R(band_lu)(R(ld_factor_t) *f)
{
    return f->plan.kl == 1 ? R(band_lu_k)(f, 1) : R(band_lu_k)(f, f->plan.kl);
}

/* Solve with band_lu()'s factors for nrhs right-hand sides b (rows x nrhs, row stride ldb) in Ĵ's
 * rows; the solution comes out in the plan's column order.  The back substitution sums each row in
 * acc: in b, each term waited on the store of the one before (2RSS+PPaP ID 0.94x, batched RHS
 * 0.95x; the same arithmetic in the same order).  Inlined into band_solve() below. */
static LD_INLINE void R(band_solve_n)(const R(ld_factor_t) *f, real *b, const int nrhs, const int ldb)
{
    const int n = f->n, kl = f->plan.kl, w = f->plan.kl + f->plan.ku, st = f->plan.ld - 1;
    const real *a = f->band + kl;
    for (int k = 0; k < n; k++) {
        const int p = f->piv[k], last = k + kl < n - 1 ? k + kl : n - 1;
        real *restrict bk = b + k * ldb;
        if (p != k)
            for (int j = 0; j < nrhs; j++) { real t = bk[j]; bk[j] = b[p * ldb + j]; b[p * ldb + j] = t; }
        for (int i = k + 1; i <= last; i++) {
            const real l = a[i * st + k];
            if (l != 0.0)
                for (int j = 0; j < nrhs; j++) b[i * ldb + j] -= l * bk[j];
        }
    }
    for (int i = n - 1; i >= 0; i--) {
        const int end = i + w < n - 1 ? i + w : n - 1;
        const real *ri = a + i * st;
        real *restrict bi = b + i * ldb, acc[SZ(LD_N + 1)];       /* nrhs <= LD_N - rows + 1 */
        for (int j = 0; j < nrhs; j++) acc[j] = bi[j];
        for (int k = i + 1; k <= end; k++)
            if (ri[k] != 0.0)
                for (int j = 0; j < nrhs; j++) acc[j] -= ri[k] * b[k * ldb + j];
        for (int j = 0; j < nrhs; j++) bi[j] = acc[j] * f->dinv[i];   /* off the chain of divisions */
    }
}

/* band_solve_n() with the counts of eq. (12)'s right-hand sides as constants, LD_P (B) and LD_P + 1
 * (B and d), the loops over them unrolled: 2RSS+PPaP ID 0.90-0.93x, the batched RHS and the
 * simulation within 4 % either way; unit 2 0.05 s longer to compile (a constant count of one, for
 * Newton and factor_solve, cost 0.4 s more). */
LD_KERNEL static void R(band_solve)(const R(ld_factor_t) *f, real *b, int nrhs, int ldb)
{
    if (nrhs == LD_P && ldb == LD_P + 1) R(band_solve_n)(f, b, LD_P, LD_P + 1);
    else if (nrhs == LD_P + 1 && ldb == LD_P + 1) R(band_solve_n)(f, b, LD_P + 1, LD_P + 1);
    else R(band_solve_n)(f, b, nrhs, ldb);
}

/* Ĵ⁻¹ b in place for one right-hand side b (f->n) in the pattern's rows, already row-scaled: b
 * placed in Ĵ's rows, solved, and the solution put back in dep's order (factor_solve, Newton).
 * Inlined: a call of its own moved the batched RHS 1.08x (code placement; the same arithmetic). */
static LD_INLINE void R(band_solve_scaled)(const R(ld_factor_t) *f, real *b)
{
    real y[SZ(LD_M)];
    for (int i = 0; i < f->n; i++) y[f->plan.row[i]] = b[i];
    R(band_solve)(f, y, 1, 1);
    for (int s = 0; s < f->n; s++) b[f->plan.order[s]] = y[s];
}

/* eliminate()'s solution Y (rows x cols, the plan's column order) into X (the same, dep's order),
 * returning max |X| (NaN if X holds one, as max_abs) with *growth = max |X[:, :cols - 1]| in the
 * same pass. */
static real R(band_unpermute_max)(const R(ld_factor_t) *f, const real *Y, int cols, real *X, real *growth)
{
    real big = 0.0, last = 0.0;
    int nan = 0;
    for (int s = 0; s < f->n; s++) {
        const real *y = Y + s * cols;
        real *x = X + f->plan.order[s] * cols;
        for (int c = 0; c < cols - 1; c++) {
            x[c] = y[c];
            big = fabs(y[c]) > big ? fabs(y[c]) : big;
            nan |= y[c] != y[c];
        }
        x[cols - 1] = y[cols - 1];
        last = fabs(y[cols - 1]) > last ? fabs(y[cols - 1]) : last;
        nan |= y[cols - 1] != y[cols - 1];
    }
    *growth = big;
    return nan ? (real)NAN : big > last ? big : last;
}

/* eliminate() on the sparse path (same arguments, pattern pat of A); without w the last column of
 * X is zero and not solved for. */
static int R(eliminate_banded)(const ld_pattern_t *pat, int rows, const real *A, const real *w, const int *ind,
                               const int *dep, real *X, real *growth, R(ld_factor_t) *f)
{
    const int nind = LD_N - rows, cols = nind + 1;
    real *restrict Y = f->tmp, big;
    R(band_fill)(f, pat, rows, A, w, ind, dep, Y);
    if (R(band_lu)(f) || R(degenerate)(rows, f->dinv, 1)) return LD_SINGULAR;
    R(band_solve)(f, Y, w ? cols : nind, cols);
    const real all = R(band_unpermute_max)(f, Y, cols, X, &big);
    if (growth) *growth = big;
    return isfinite(all) ? LD_OK : LD_SINGULAR;     /* NaN and inf alike */
}
#endif

/* Ĵ⁻¹ b in place for a right-hand side b (F->n) in the unscaled rows. */
LD_MAYBE_UNUSED static void R(factor_solve)(const R(ld_factor_t) *F, real *b)
{
    for (int i = 0; i < F->n; i++) b[i] *= F->sc[i];
#if LD_SPARSE
    R(band_solve_scaled)(F, b);
#else
    R(lu_solve)(F->n, F->lu, F->piv, b, 1, 1);
#endif
}

/* X = Ĵ⁻¹ [-A_ind | -w] for a rows x LD_N matrix A (J or ∂f/∂q) split by ind/dep: the
 * dependent rows of B and d in eq. (12).  X is rows x (nind + 1); w may be NULL (X's last column
 * is then 0, not solved for: the inverse dynamics, the batched RHS, the growth proxy); pat: A's
 * nonzeros (LD_PATTERN: read on the sparse path only).
 * *growth = max |X[:, :nind]|, which grows like 1/σ_min(Ĵ): the cheap conditioning proxy.
 * The factors of Ĵ are left in *f. */
LD_KERNEL static int R(eliminate)(const ld_pattern_t *pat, int rows, const real *A, const real *w, const int *ind,
                                  const int *dep, real *X, real *growth, R(ld_factor_t) *f)
{
#if LD_SPARSE
    return R(eliminate_banded)(pat, rows, A, w, ind, dep, X, growth, f);
#else
    (void)pat;
    const int nind = LD_N - rows, cols = nind + 1;
    f->n = rows;
    for (int i = 0; i < rows; i++) {
        const real sc = f->sc[i] = R(row_scale)(A + i * LD_N);
        for (int j = 0; j < rows; j++) f->lu[i * rows + j] = sc * A[i * LD_N + dep[j]];
        for (int j = 0; j < nind; j++) X[i * cols + j] = -sc * A[i * LD_N + ind[j]];
        X[i * cols + nind] = w ? -sc * w[i] : 0.0;
    }
    if (R(lu)(rows, f->lu, f->piv) || R(degenerate)(rows, f->lu, rows + 1)) return LD_SINGULAR;
    R(lu_solve)(rows, f->lu, f->piv, X, w ? cols : nind, cols);     /* without w its column stays 0 */
    if (growth) {
        real big = 0.0;
        for (int i = 0; i < rows; i++) for (int j = 0; j < nind; j++) big = fabs(X[i * cols + j]) > big ? fabs(X[i * cols + j]) : big;
        *growth = big;
    }
    return isfinite(R(max_abs)(rows * cols, X)) ? LD_OK : LD_SINGULAR;
#endif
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
 * the projections onto the independent motions in eq. (19) and (20); B's zeros are skipped, and
 * Y's where its pattern pat is given (Q on the sparse path; NULL: Y read whole).  Each row of
 * out_m is summed in acc, which the compiler keeps in registers where cols is a small constant
 * (project() below): summed in out_m, each term waited for the store of the one before. */
static LD_INLINE void R(project_rows)(const real *restrict B, const ld_pattern_t *pat, const real *restrict Y,
                                      const int cols, int ldy, const real *restrict v, real *restrict out_m,
                                      real *restrict out_v)
{
    for (int r = 0; r < LD_P; r++) {
        real s = 0.0, acc[LD_N];
        for (int c = 0; c < cols; c++) acc[c] = 0.0;
        for (int i = 0; i < LD_N; i++) {
            const real b = B[i * LD_P + r], *y = Y ? Y + i * ldy : NULL;   /* Bᵀv alone: Y NULL, cols 0 */
            if (b == 0.0) continue;
            s += b * v[i];
            if (pat)
                for (int e = pat->ptr[i]; e < pat->ptr[i + 1]; e++) acc[pat->col[e]] += b * y[pat->col[e]];
            else
                for (int c = 0; c < cols; c++) acc[c] += b * y[c];
        }
        for (int c = 0; c < cols; c++) out_m[r * cols + c] = acc[c];
        out_v[r] = s;
    }
}

LD_KERNEL static void R(project)(const real *B, const ld_pattern_t *pat, const real *Y, int cols, int ldy,
                                 const real *v, real *out_m, real *out_v)
{
    if (cols == LD_P && !pat) R(project_rows)(B, NULL, Y, LD_P, ldy, v, out_m, out_v);    /* BᵀMB, eq. (20) */
    else R(project_rows)(B, pat, Y, cols, ldy, v, out_m, out_v);
}

/* out = add + A x for an LD_N x LD_N matrix A (q̇ = V u + wk, r = M u̇ + h; add may be NULL), over
 * A's nonzeros (pattern pat) on the sparse path: the same sums, less the zero terms. */
static void R(mv)(const ld_pattern_t *pat, const real *A, const real *x, const real *add, real *out)
{
#if LD_SPARSE
    for (int i = 0; i < LD_N; i++) {
        real s = add ? add[i] : 0.0;
        for (int e = pat->ptr[i]; e < pat->ptr[i + 1]; e++) s += A[i * LD_N + pat->col[e]] * x[pat->col[e]];
        out[i] = s;
    }
#else
    (void)pat;
    for (int i = 0; i < LD_N; i++) {
        real s = add ? add[i] : 0.0;
        for (int j = 0; j < LD_N; j++) s += A[i * LD_N + j] * x[j];
        out[i] = s;
    }
#endif
}

#if LD_SPARSE
#define LD_REFINE 3           /* refinement steps at most (accelerations_null) ... */
#define LD_REFINE_ABOVE 4.0   /* ... where the growth proxy is beyond this (a rounding-level gain below) */
/* u̇ = B a + d̄ solving the stacked system [BᵀM; J] u̇ = [Bᵀ f; ρ] in null-space form: d̄_dep = Ĵ⁻¹ρ,
 * d̄_ind = 0 (a particular solution of the constraint rows) and (BᵀMB) a = Bᵀ(f - M d̄), BᵀMB
 * factored in work->acc.A.  F: the factors of Ĵ that B was made from. */
LD_KERNEL static void R(null_solve)(R(ld_work_t) *work, const R(ld_factor_t) *F, const real *B, const int *ind_u,
                          const int *dep_u, const real *f, const real *rho, real *ud)
{
    real *restrict d = work->acc.d, *restrict rest = work->acc.Md, *restrict r = work->acc.r, a[SZ(LD_P)];
    for (int i = 0; i < LD_M; i++) r[i] = rho[i];
    R(factor_solve)(F, r);
    for (int j = 0; j < LD_P; j++) d[ind_u[j]] = 0.0;
    for (int i = 0; i < LD_M; i++) d[dep_u[i]] = r[i];
    R(mv)(LD_PATTERN(M), work->acc.M, d, NULL, rest);
    for (int i = 0; i < LD_N; i++) rest[i] = f[i] - rest[i];
    R(project)(B, NULL, NULL, 0, 0, rest, NULL, a);
    R(lu_solve)(LD_P, work->acc.A, work->acc.piv, a, 1, 1);
    for (int i = 0; i < LD_N; i++) {
        real v = d[i];
        for (int c = 0; c < LD_P; c++) v += B[i * LD_P + c] * a[c];
        ud[i] = v;
    }
}

/* accelerations() on the sparse path: eq. (20) by null_solve(), in O(n p²) past the groups with M
 * read by its pattern, then refined on the stacked system's residual where B's growth g is beyond
 * LD_REFINE_ABOVE: the null-space form's error grows like g² near a singular position (through
 * BᵀMB), the stacked LU's like g (the 2RSS+PPaP at g = 1e8: 1.6e-5 relative unrefined, 2e-12
 * refined, the dense path's stacked LU 1e-11).  F: the factors of Ĵ that B was made from, g its
 * growth (both ignored when B is NULL: made here). */
LD_KERNEL static int R(accelerations_null)(R(ld_work_t) *work, const real *tr, const real *q, const real *u, real t, const real *tau,
                                 const int *ind_u, const int *dep_u, const real *B, const R(ld_factor_t) *F,
                                 real g, real *qd, real *ud)
{
    real *restrict M = work->acc.M, *restrict h = work->acc.h, *restrict Q = work->acc.Q, *restrict J = work->acc.J;
    real *restrict bias = work->acc.bias, *restrict V = work->acc.V, *restrict wk = work->acc.wk;
    real *restrict X = work->acc.X, *restrict Bs = work->acc.B, *restrict A = work->acc.A, *restrict f = work->acc.f;
    real *restrict MB = work->acc.MB, *restrict res = work->acc.res, *restrict rho = work->acc.rho;
    real *restrict du = work->acc.du, scratch[SZ(LD_P)];
    const ld_pattern_t *pm = LD_PATTERN(M), *pj = LD_PATTERN(J);
    R(ld_dynamics)(tr, q, u, t, work->p, M, h, Q, J, bias, V, wk);
    if (!B) {
        if (R(eliminate)(pj, LD_M, J, NULL, ind_u, dep_u, X, &g, &work->acc.F)) return LD_SINGULAR;
        R(spread)(X, ind_u, dep_u, Bs, NULL);
        B = Bs, F = &work->acc.F;
    }
    for (int i = 0; i < LD_N; i++) {      /* summed in registers (see project_rows) */
        real v = -h[i], acc[SZ(LD_P)];
        for (int j = 0; j < LD_K; j++) v += Q[i * SZ(LD_K) + j] * tau[j];
        f[i] = v;
        for (int c = 0; c < LD_P; c++) acc[c] = 0.0;
        for (int e = pm->ptr[i]; e < pm->ptr[i + 1]; e++) {
            const real m = M[i * LD_N + pm->col[e]], *b = B + pm->col[e] * LD_P;
            for (int c = 0; c < LD_P; c++) acc[c] += m * b[c];
        }
        for (int c = 0; c < LD_P; c++) MB[i * LD_P + c] = acc[c];
    }
    R(project)(B, NULL, MB, LD_P, LD_P, f, A, scratch);          /* BᵀMB into A */
    if (R(lu)(LD_P, A, work->acc.piv)) return LD_SINGULAR;
    for (int i = 0; i < LD_M; i++) rho[i] = -bias[i];
    R(null_solve)(work, F, B, ind_u, dep_u, f, rho, ud);
    real last = INFINITY;
    for (int it = 0; it < (g > LD_REFINE_ABOVE ? LD_REFINE : 0); it++) {
        R(mv)(pm, M, ud, NULL, res);                       /* the residual [f - M u̇; -bias - J u̇] */
        for (int i = 0; i < LD_N; i++) res[i] = f[i] - res[i];
        for (int i = 0; i < LD_M; i++) {
            real s = -bias[i];
            for (int e = pj->ptr[i]; e < pj->ptr[i + 1]; e++) s -= J[i * LD_N + pj->col[e]] * ud[pj->col[e]];
            rho[i] = s;
        }
        R(null_solve)(work, F, B, ind_u, dep_u, res, rho, du);
        /* a correction no smaller than half the one before: the refinement does not contract
         * (ε cond(BᵀMB) near 1, growth ~1e8 in double), and is not applied */
        const real size = R(max_abs)(LD_N, du);
        if (!(size < 0.5 * last)) break;
        for (int i = 0; i < LD_N; i++) ud[i] += du[i];
        if (size <= 16 * REAL_EPSILON * g * R(max_abs)(LD_N, ud)) break;    /* at the rounding it can reach */
        last = size;
    }
    R(mv)(LD_PATTERN(V), V, u, wk, qd);
    return isfinite(R(max_abs)(LD_N, ud)) ? LD_OK : LD_SINGULAR;
}
#endif

/* u̇ from the stacked system [BᵀM; J] u̇ = [Bᵀ(Qτ - h); -(J̇u + ẇ)] (eq. 20), and q̇ = V u + wk.
 * tr: the sines and cosines of q (R(ld_trig)); B (LD_N x LD_P) of the partition ind_u/dep_u at
 * the state, or NULL to form it here; F the factors of Ĵ B was made from and g its growth proxy
 * (read on the sparse path only). */
static int R(accelerations)(R(ld_work_t) *work, const real *tr, const real *q, const real *u, real t, const real *tau,
                            const int *ind_u, const int *dep_u, const real *B, const R(ld_factor_t) *F, real g,
                            real *qd, real *ud)
{
#if LD_SPARSE
    return R(accelerations_null)(work, tr, q, u, t, tau, ind_u, dep_u, B, F, g, qd, ud);
#else
    (void)F, (void)g;
    real *restrict M = work->acc.M, *restrict h = work->acc.h, *restrict Q = work->acc.Q, *restrict J = work->acc.J;
    real *restrict bias = work->acc.bias;
    real *restrict V = work->acc.V, *restrict wk = work->acc.wk, *restrict X = work->acc.X;
    real *restrict Bs = work->acc.B, *restrict A = work->acc.A;
    real *restrict f = work->acc.f;
    int *piv = work->acc.piv;
    R(ld_dynamics)(tr, q, u, t, work->p, M, h, Q, J, bias, V, wk);
    if (!B) {
        if (LD_M && R(eliminate)(LD_PATTERN(J), LD_M, J, NULL, ind_u, dep_u, X, NULL, &work->acc.F)) return LD_SINGULAR;
        R(spread)(X, ind_u, dep_u, Bs, NULL);
        B = Bs;
    }
    for (int i = 0; i < LD_N; i++) {
        f[i] = -h[i];
        for (int j = 0; j < LD_K; j++) f[i] += Q[i * SZ(LD_K) + j] * tau[j];
    }
    R(project)(B, NULL, M, LD_N, LD_N, f, A, ud);
    for (int i = 0; i < LD_M; i++) {
        for (int c = 0; c < LD_N; c++) A[(LD_P + i) * LD_N + c] = J[i * LD_N + c];
        ud[LD_P + i] = -bias[i];
    }
    if (R(lu_stacked)(A, piv)) return LD_SINGULAR;
    R(lu_solve_stacked)(A, piv, ud);
    R(mv)(LD_PATTERN(V), V, u, wk, qd);
    return isfinite(R(max_abs)(LD_N, ud)) ? LD_OK : LD_SINGULAR;
#endif
}

/* --- position level: Newton on the dependent coordinates -------------------------------------- */
#define LD_CHORD_RATE 0.25    /* quick: a chord step must shrink the step at least this much */
/* Newton on Φ(q) = 0 for q[dep_q] from q, to tol (a distance in q); *res the residual's 2-norm;
 * tr (2 LD_N): ld_trig's table of q on entry, kept for the q returned (refreshed after each step for
 * the dependent coordinates alone).
 * quick (the integrator's): after the first step, chord steps on its factors with Φ alone
 * (ld_position_f), Ĵ formed and factored again only where a step shrinks the one before less
 * than LD_CHORD_RATE, and a stop without another evaluation where the leftover the steps' rate
 * predicts, θ/(1 - θ) times the last step, is within tol (*res then the residual before that
 * step times θ/(1 - θ), as accept reads it: the one before the step may be well above it).
 * 2RSS+PPaP, 1 s of simulation: per evaluation 1 Φ with Φ_q, 1.39 Φ alone and 1 LU, where full
 * Newton to a checked leftover took 3.2 Φ with Φ_q and 2.2 LUs; the same steps (the same point to
 * rounding).  Not quick: every step a Newton step and the leftover evaluated (inverse kinematics
 * reports it). */
static int R(newton)(R(ld_work_t) *work, real *q, real t, const int *dep_q, real tol, int max_iter, real *res,
                     real accept, int quick, real *tr)
{
    real *restrict f = work->newton.f, *restrict Phi = work->newton.Phi, *restrict A = work->newton.A;
    real last = INFINITY;
    int *piv = work->newton.piv, fresh = 1;
#if LD_SPARSE
    R(ld_factor_t) *F = &work->newton.F;
    real *sc = F->sc;
    (void)A, (void)piv;
#else
    real sc[SZ(LD_MH)];
#endif
    for (int it = 0; it <= max_iter; it++) {
        if (fresh) R(ld_position)(tr, q, t, work->p, f, Phi);
        else R(ld_position_f)(tr, q, t, work->p, f);
        real r = 0.0, dist = 0.0;
        for (int i = 0; i < LD_MH; i++) r += f[i] * f[i];
        *res = sqrt(r);
        if (!isfinite(*res)) return LD_NEWTON;
#if LD_SPARSE
        if (fresh) R(band_fill)(F, LD_PATTERN(Phi), LD_MH, Phi, NULL, NULL, dep_q, NULL);
#else
        for (int i = 0; fresh && i < LD_MH; i++) {
            sc[i] = R(row_scale)(Phi + i * LD_N);
            for (int j = 0; j < LD_MH; j++) A[i * LD_MH + j] = sc[i] * Phi[i * LD_N + dep_q[j]];
        }
#endif
        for (int i = 0; i < LD_MH; i++) {       /* (fmax would be a call into libm: it orders NaN) */
            f[i] *= sc[i];
            dist = fabs(f[i]) > dist ? fabs(f[i]) : dist;
        }
        /* converged when |f| and each row's residual over its size, the distance it measures in
         * q, are below tol: near a singular position the rows vanish together and |f| is small
         * long before q is (|f| 1e-13 left q 4e-12 off 0.04 rad from the flat N four-bar) */
        if ((dist <= tol && *res <= tol) || it == max_iter) break;
#if LD_SPARSE
        if (fresh && R(band_lu)(F)) return LD_NEWTON;
        R(band_solve_scaled)(F, f);
#else
        if (fresh && R(lu)(LD_MH, A, piv)) return LD_NEWTON;
        R(lu_solve)(LD_MH, A, piv, f, 1, 1);
#endif
        for (int j = 0; j < LD_MH; j++) q[dep_q[j]] -= f[j];
        R(ld_trig_some)(q, dep_q, LD_MH, tr);       /* the other coordinates' did not move */
        const real size = R(max_abs)(LD_MH, f);
        if (fresh && size <= 1e3 * tol && size > 0.9 * last) break;    /* Newton steps at rounding stop shrinking */
        if (quick) {
            const real theta = size / last;          /* 0 after the first step */
            if (it > 0 && theta < LD_CHORD_RATE && theta / (1 - theta) * size <= tol) {
                *res *= theta / (1 - theta);        /* the residual left, as the rate predicts it */
                break;
            }
            fresh = !(theta < LD_CHORD_RATE);
        }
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
    real *restrict tau = work->eval.tau, res, g = 0.0, tr[2 * LD_N];
    R(ld_factor_t) *F = &work->eval.F;
    for (int j = 0; j < LD_NQ; j++) q[c->ind_q[j]] = y[j];
    R(ld_trig)(q, tr);                  /* Newton keeps it, for the velocity and the dynamics groups */
    /* Newton's tolerance follows the precision: its leftover is what the window amplifies */
    {   /* Newton aims LD_NEWTON_AIM below the tolerance (its leftover is noise in every stage, which
         * the error estimate reads as error from rest on) and accepts 100 times it */
        const real tol = c->tol * (REAL_EPSILON / DBL_EPSILON);
        if (LD_MH && R(newton)(work, q, t, c->dep_q, LD_NEWTON_AIM * tol, 20, &res, 100.0 * tol, 1, tr))
            return LD_NEWTON;
    }
    memset(d, 0, sizeof(real) * LD_N);
    *shrink = 1.0;
    if (LD_M) {
        R(ld_velocity)(tr, q, t, work->p, J, w, V, wk);
        if (R(eliminate)(LD_PATTERN(J), LD_M, J, w, c->ind_u, c->dep_u, X, &g, F)) return LD_SINGULAR;
        real lo = F->sc[0], hi = F->sc[0];
        for (int i = 1; i < LD_M; i++) {          /* the scales are finite (row_scale, band_fill) */
            lo = F->sc[i] < lo ? F->sc[i] : lo;
            hi = F->sc[i] > hi ? F->sc[i] : hi;
        }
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
    if (R(accelerations)(work, tr, q, u, t, tau, c->ind_u, c->dep_u, B, F, g, qd, ud)) return LD_SINGULAR;
    *growth = (double)g;
    for (int j = 0; j < LD_NQ; j++) dy[j] = qd[c->ind_q[j]];
    for (int j = 0; j < LD_P; j++) dy[LD_NQ + j] = ud[c->ind_u[j]];
    return LD_OK;
}
