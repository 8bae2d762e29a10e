/* The drivers of the runtime (double; see runtime.h for the layout of the generated source). */
#undef abs                /* the groups' spelling of fabs, which <stdlib.h> would clash with */
#include <stdlib.h>
#include <time.h>
#ifdef LD_THREADS                /* defined by loopdyn's own build; the exported C is single-threaded */
#include <pthread.h>
#endif

/* Each driver takes its work arrays from one heap allocation per call (the n x n ones overflowed
 * the stack near n = 270), zeroed on the sparse path (LD_ALLOC), whose groups write only their
 * matrices' nonzeros; WITH_WORK(type, name, init, call) runs init, then call, with name pointing
 * at them (init hands the parameters p to the work arrays that call the groups). */
#define WITH_WORK(type, name, init, call) do {                         \
        type *name = LD_ALLOC(sizeof(type));                           \
        if (!name) return LD_MEMORY;                                   \
        init;                                                          \
        const int code_ = (call);                                      \
        free(name);                                                    \
        return code_;                                                  \
    } while (0)

/* --- the batched drivers over T threads --------------------------------------------------------
 * The N samples are cut into contiguous chunks (one chunk on one thread; about LD_CHUNKS_PER_THREAD
 * chunks a thread on more), which the T threads take in order as each becomes free, each thread
 * with its own work arrays, kept from chunk to chunk.  Taken, not dealt: on a shared machine one core may run at
 * half the other's speed, or wake a millisecond late from idle (a vCPU the host had lent out),
 * and fixed halves then wait for the slower one.  A chunk stops at its first failing sample, and
 * no chunk after the lowest failed one is started, while every chunk before it was taken earlier
 * and runs to its end: its failure is the first in sample order, the code and the sample one
 * thread reports.  Samples are independent of each other, so every output is bit for bit that of
 * one thread, whichever thread took it (after a failure, later samples are unspecified in both
 * cases). */
#define LD_MAX_THREADS 64
#define LD_CHUNKS_PER_THREAD 8
#define LD_MAX_CHUNKS (LD_CHUNKS_PER_THREAD * LD_MAX_THREADS)

/* fn(args, s0, n, work, bad): items s0 .. s0 + n - 1, with the work arrays of the thread that runs it
 * in *work (NULL at its first chunk: fn allocates them there, with CHUNK_WORK) */
typedef int (*ld_block_fn)(const void *args, int s0, int n, void **work, int *bad);
typedef struct {
    ld_block_fn fn;
    const void *args;
    int N, size, chunks;
    int next;            /* the next chunk to take (taken atomically) */
    int failed;          /* the lowest chunk that failed so far, else chunks (lowered atomically) */
    int code[LD_MAX_CHUNKS], bad[LD_MAX_CHUNKS];     /* each chunk's, written once, read after the join */
} ld_chunks_t;

#ifdef LD_THREADS
#define LD_TAKE(x) __atomic_fetch_add(x, 1, __ATOMIC_RELAXED)
#define LD_READ(x) __atomic_load_n(x, __ATOMIC_RELAXED)
#define LD_LOWER(x, v) do {                                                                              \
        int seen_ = LD_READ(x);                                                                      \
        while ((v) < seen_ && !__atomic_compare_exchange_n(x, &seen_, v, 0, __ATOMIC_RELAXED, __ATOMIC_RELAXED)) {} \
    } while (0)
#else
#define LD_TAKE(x) ((*(x))++)
#define LD_READ(x) (*(x))
#define LD_LOWER(x, v) do { if ((v) < *(x)) *(x) = (v); } while (0)
#endif

/* The work arrays of a chunk, those of the thread's chunks before if any (zeroed once on the sparse
 * path, LD_ALLOC, as the groups there write the same nonzeros at every evaluation) */
#define CHUNK_WORK(type, name, work)                                                               \
    type *name = *(work) ? *(work) : (*(work) = LD_ALLOC(sizeof(type)));                           \
    if (!name) return LD_MEMORY

typedef struct {
    ld_chunks_t *c;
    void *work;
} ld_worker_t;

static void *run_chunks(void *w_)
{
    ld_worker_t *w = w_;
    ld_chunks_t *c = w->c;
    for (int k; (k = LD_TAKE(&c->next)) < c->chunks && k < LD_READ(&c->failed);) {
        const int s0 = k * c->size, n = s0 + c->size < c->N ? c->size : c->N - s0;
        int bad = -1;                   /* written at every sample: on this thread's stack */
        c->code[k] = c->fn(c->args, s0, n, &w->work, &bad);
        c->bad[k] = c->code[k] && bad >= 0 ? bad + s0 : bad;
        if (c->code[k]) LD_LOWER(&c->failed, k);
    }
    free(w->work);
    return NULL;
}

/* fn over items 0 .. N-1 (samples, or the segments of a path) on T threads, in chunks of a
 * multiple of `align` items (the lanes' group of samples, or 1) */
static int in_blocks(ld_block_fn fn, const void *args, int N, int T, int align, int *bad)
{
    T = T < 1 ? 1 : T > LD_MAX_THREADS ? LD_MAX_THREADS : T;
    const int want = T == 1 ? 1 : LD_CHUNKS_PER_THREAD * T;
    const int size = N > 0 ? ((N + want - 1) / want + align - 1) / align * align : 1;
    ld_chunks_t c = {.fn = fn, .args = args, .N = N, .size = size, .chunks = N > 0 ? (N + size - 1) / size : 0};
    c.failed = c.chunks;
    T = T > c.chunks ? (c.chunks > 0 ? c.chunks : 1) : T;      /* no thread without a chunk to take */
    ld_worker_t w[LD_MAX_THREADS];
    for (int k = 0; k < T; k++) w[k] = (ld_worker_t){&c, NULL};
#ifdef LD_THREADS
    pthread_t th[LD_MAX_THREADS];
    int started[LD_MAX_THREADS] = {0};
    for (int k = 1; k < T; k++) started[k] = !pthread_create(&th[k], NULL, run_chunks, &w[k]);
    run_chunks(&w[0]);                  /* this thread takes chunks too (all of them, if no other came) */
    for (int k = 1; k < T; k++)
        if (started[k]) pthread_join(th[k], NULL);
#else
    run_chunks(&w[0]);
#endif
    *bad = c.failed < c.chunks ? c.bad[c.failed] : -1;
    return c.failed < c.chunks ? c.code[c.failed] : LD_OK;
}

/* --- LD_W samples at a time, in the lanes of a vector (GCC, AVX2; the sparse path) -------------------
 * The chain after the groups is mostly short dependency chains (the band LU's divisions, the
 * solves' sums): LD_W samples side by side in the lanes of one register run them at once.  The
 * same arithmetic in the same order as the one-sample code, lane by lane, with its branches as
 * selects: the row swaps of each lane's own pivots, and the terms the one-sample code skips where
 * a multiplier is zero kept out lane by lane (computed, x - 0 y would turn a -0 into +0, or an
 * inf into NaN).  The dynamics group runs in the lanes too, as its copy on vectors (codegen's
 * lanes_function; the group sample by sample where it has none).  The results are those of the
 * one-sample code bit for bit (tests/test_native.py).  A group of samples with any lane
 * off the one-sample code's usual way (a singular or degenerate Ĵ, a growth or a condition past
 * its limit, a non-finite τ, a BᵀQ whose condition needs the LU inverse) is done again one
 * sample at a time, which then reports it as always.  On a processor without AVX2 (asked at
 * run time) every sample goes one at a time. */
#ifdef LD_LANES                 /* (runtime.h) */
/* samples one at a time after a group the lanes gave back (the batched RHS along a motion whose
 * partition grows past LD_REFINE_ABOVE everywhere would otherwise try every group twice) */
#define LD_LANES_WAIT 64
#define VM_ALL(x) ((ld_vm){0} + (x))
#define V_ABS(x) ((ld_v)((ld_vm)(x) & VM_ALL(0x7fffffffffffffffLL)))
#define V_SEL(m, a, b) ((ld_v)(((ld_vm)(a) & (m)) | ((ld_vm)(b) & ~(m))))
#define V_BAD(x) (~(V_ABS(x) < INFINITY))                      /* NaN or inf */
#define V_SWAP(m, x, y) do { const ld_v a_ = *(x), b_ = *(y); *(x) = V_SEL(m, b_, a_); *(y) = V_SEL(m, a_, b_); } while (0)
#define V_MAX(a, b) V_SEL((a) > (b), a, b)             /* a > b ? a : b lane by lane (b where a is NaN) */
#define V_MIN(a, b) V_SEL((a) < (b), a, b)
/* In a driver's loop over samples s (of N): samples s .. s + LD_W - 1 by the lane code `call` where
 * `on`, else (and for the LD_LANES_WAIT samples after a group the lanes gave back) one at a time */
#define LD_TRY_LANES(on, call)                                                                     \
    if ((on) && !wait && s + LD_W <= N) {                                                          \
        if ((call) == LD_OK) { s += LD_W - 1; continue; }                                          \
        wait = LD_LANES_WAIT;                                                                      \
    }                                                                                              \
    wait -= wait > 0
/* The lanes' code is unit 3 of loopdyn's own build (codegen), which compiles it on the core that
 * unit 1 leaves free while unit 2 compiles the rest of the runtime; unit 2 calls its two entries,
 * lanes_forward() and lanes_inverse(), across the units (out of line either way: the callers are
 * not AVX2 code).  The single unit (LD_UNIT 0) holds both halves. */
#if LD_UNIT >= 2
#define LD_LANE_ENTRY LD_INTERNAL LD_LANE_CODE
#else
#define LD_LANE_ENTRY LD_LANE_CODE static
#endif

/* whether this processor has AVX2 (GCC's record of it, filled once) and the lanes are not turned
 * off ($LOOPDYN_LANES=0: every sample one at a time, the same numbers; read at each batch) */
static int lanes_available(void)
{
    const char *off = getenv("LOOPDYN_LANES");
    if (off && off[0] == '0' && !off[1]) return 0;
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2");
}

typedef struct {
    ld_v band[SZ(LD_M * 3 * LD_M)], dinv[SZ(LD_M)], Y[SZ(LD_M * (LD_P + 1))], X[SZ(LD_M * (LD_P + 1))];
    ld_v sc[SZ(LD_M)], B[SZ(LD_N * LD_P)], r[LD_N], A[SZ(LD_P * LD_P)], tau[SZ(LD_P)], MB[SZ(LD_N * LD_P)];
    ld_v f[LD_N], d[LD_N], rest[LD_N];
    ld_v Jv[SZ(LD_NNZ)];                       /* J's nonzeros in pattern order (lanes_eliminate) */
    ld_vm piv[SZ(LD_M)], apiv[SZ(LD_P)];
    /* the one-sample group's outputs, sample by sample, where the group has no copy in the lanes */
    double M[LD_W][LD_N * LD_N], h[LD_W][LD_N], Q[LD_W][SZ(LD_N * LD_K)], J[LD_W][SZ(LD_M * LD_N)];
    double bias[LD_W][SZ(LD_M)], V[LD_W][LD_N * LD_N], wk[LD_W][LD_N];
    /* the dynamics' group in the lanes (ld_dynamics_v, ld_dynamics_id_v: codegen), its outputs
     * as the one-sample group lays them out, each entry the LD_W samples' */
    ld_v Mg[LD_N * LD_N], hg[LD_N], Qg[SZ(LD_N * LD_K)], Jg[SZ(LD_M * LD_N)], biasg[SZ(LD_M)], Vg[LD_N * LD_N], wkg[LD_N];
} ld_lanes_t;

/* the work arrays of the batched forward dynamics: the chain's, and the lanes' */
typedef struct {
    ld_work_t chain;
    ld_lanes_t lanes;
} ld_fd_work_t;
#define LD_FD_LANES(w) (&(w)->lanes)
#else
typedef struct {
    ld_work_t chain;
} ld_fd_work_t;
#define LD_FD_LANES(w) NULL
#endif

/* ‖A⁻¹‖₁ of BᵀQ (LD_P x LD_P) from its adjugate where LD_P <= 3, else NaN (lu_inverse_norm1()
 * then serves): one division where the inverse from the LU took LD_P² and a solve of its own
 * (2RSS+PPaP ID 0.96x). */
#define LD_MAX(a, b) ((a) > (b) ? (a) : (b))
/* the body, for a type T with ABS and MAX (the lanes' too) */
#if LD_P == 1
#define LD_ADJUGATE_NORM1(T, A, ABS, MAX) { return 1.0 / ABS(A[0]); }
#elif LD_P == 2
#define LD_ADJUGATE_NORM1(T, A, ABS, MAX) {                                                                  \
    const T det = A[0] * A[3] - A[1] * A[2], s0 = ABS(A[3]) + ABS(A[2]), s1 = ABS(A[1]) + ABS(A[0]);         \
    return MAX(s0, s1) / ABS(det);                                                                           \
}
#elif LD_P == 3
/* column j of adj A is row j of the cofactors */
#define LD_ADJUGATE_NORM1(T, A, ABS, MAX) {                                                                  \
    const T c00 = A[4] * A[8] - A[5] * A[7], c01 = A[5] * A[6] - A[3] * A[8], c02 = A[3] * A[7] - A[4] * A[6]; \
    const T det = A[0] * c00 + A[1] * c01 + A[2] * c02;                                                      \
    const T s0 = ABS(c00) + ABS(c01) + ABS(c02);                                                             \
    const T s1 = ABS(A[2] * A[7] - A[1] * A[8]) + ABS(A[0] * A[8] - A[2] * A[6]) + ABS(A[1] * A[6] - A[0] * A[7]); \
    const T s2 = ABS(A[1] * A[5] - A[2] * A[4]) + ABS(A[2] * A[3] - A[0] * A[5]) + ABS(A[0] * A[4] - A[1] * A[3]); \
    const T big = MAX(s0, s1);                                                                               \
    return MAX(big, s2) / ABS(det);                                                                          \
}
#else
#define LD_ADJUGATE_NORM1(T, A, ABS, MAX) { (void)A; return NAN; }
#endif

/* the work arrays of the batched inverse dynamics (the lanes' too) */
typedef struct {
    double M[LD_N * LD_N], h[LD_N], Q[SZ(LD_N * LD_K)], J[SZ(LD_M * LD_N)];
    double X[SZ(LD_M * (LD_P + 1))], B[SZ(LD_N * LD_P)], A[SZ(LD_P * LD_P)], r[LD_N];
    int piv[SZ(LD_P)];
    ld_factor_t F;
    const double *p;
#if LD_ID_LANES
    ld_lanes_t lanes;
#endif
} ld_id_work_t;

/* --- the lanes' code ------------------------------------------------------------------------------ */
#ifdef LD_LANES
/* Samples s .. s + LD_W - 1 of forward_dynamics() or inverse_dynamics() (their arguments) in the
 * lanes: LD_OK with their outputs written, or not (a lane off the usual way; nothing written then
 * that the one-sample code does not write again).  Defined in unit 3 (or the single unit). */
LD_LANE_ENTRY int lanes_forward(ld_work_t *w, ld_lanes_t *L, int s, const double *t, const double *q,
                                const double *u, const double *tau, const int *ind_u, const int *dep_u,
                                double *qd, double *ud);
#if LD_ID_LANES
LD_LANE_ENTRY int lanes_inverse(ld_id_work_t *w, ld_lanes_t *L, int s, const double *t, const double *q,
                                const double *u, const double *ud, const int *ind_u, const int *dep_u,
                                double growth_limit, double cond_limit, double *tau, double *cond,
                                double *growth_out, double *sign_out);
#endif

/* where a batch of N samples goes through the lanes: a group of LD_W fits, and lanes_available()
 * (asked only then: the one-state entries never pay for its getenv) */
static int lanes_for(int N)
{
    return N >= LD_W && lanes_available();
}

#if LD_UNIT != 2
LD_LANE_CODE static inline int v_any(ld_vm m)
{
    long long any = 0;
    for (int l = 0; l < LD_W; l++) any |= m[l];
    return any != 0;
}

/* band_solve_n() in the lanes: nrhs right-hand sides b (rows x nrhs, row stride ldb) */
LD_LANE_CODE __attribute__((always_inline)) static inline void lanes_band_solve(const ld_lanes_t *L, const ld_plan_t *P, ld_v *b, int nrhs, int ldb)
{
    const int rows = LD_M, kl = P->kl, w = P->kl + P->ku, st = P->ld - 1;
    const ld_v *a = L->band + kl;
    for (int k = 0; k < rows; k++) {
        const int last = k + kl < rows - 1 ? k + kl : rows - 1;
        ld_v *restrict bk = b + k * ldb;
        for (int i = k + 1; i <= last; i++) {
            const ld_vm m = L->piv[k] == i;
            if (v_any(m))
                for (int j = 0; j < nrhs; j++) V_SWAP(m, bk + j, b + i * ldb + j);
        }
        for (int i = k + 1; i <= last; i++) {
            const ld_v l = a[i * st + k];
            const ld_vm nz = l != 0.0;
            for (int j = 0; j < nrhs; j++) b[i * ldb + j] = V_SEL(nz, b[i * ldb + j] - l * bk[j], b[i * ldb + j]);
        }
    }
    for (int i = rows - 1; i >= 0; i--) {
        const int end = i + w < rows - 1 ? i + w : rows - 1;
        const ld_v *ri = a + i * st;
        ld_v *restrict bi = b + i * ldb, acc[SZ(LD_P + 1)];
        for (int j = 0; j < nrhs; j++) acc[j] = bi[j];
        for (int k = i + 1; k <= end; k++) {
            const ld_vm nz = ri[k] != 0.0;
            for (int j = 0; j < nrhs; j++) acc[j] = V_SEL(nz, acc[j] - ri[k] * b[k * ldb + j], acc[j]);
        }
        for (int j = 0; j < nrhs; j++) bi[j] = acc[j] * L->dinv[i];
    }
}

/* lu() of LD_P x LD_P matrices A in the lanes, each lane its own pivots; the lanes where a pivot is
 * zero or not finite as a mask */
LD_LANE_CODE static ld_vm lanes_lu(ld_v *A, ld_vm *piv)
{
    ld_vm bad = VM_ALL(0);
    for (int k = 0; k < LD_P; k++) {
        ld_vm p = VM_ALL(k);
        ld_v big = V_ABS(A[k * LD_P + k]);
        for (int i = k + 1; i < LD_P; i++) {
            const ld_v x = V_ABS(A[i * LD_P + k]);
            const ld_vm m = x > big;
            big = V_SEL(m, x, big);
            p = (p & ~m) | (VM_ALL(i) & m);
        }
        piv[k] = p;
        bad |= ~(big > 0.0) | V_BAD(big);
        for (int i = k + 1; i < LD_P; i++) {
            const ld_vm m = p == i;
            if (v_any(m))
                for (int j = 0; j < LD_P; j++) V_SWAP(m, A + k * LD_P + j, A + i * LD_P + j);
        }
        const ld_v inv = 1.0 / A[k * LD_P + k];
        for (int i = k + 1; i < LD_P; i++) {
            const ld_v l = A[i * LD_P + k] * inv;
            const ld_vm nz = l != 0.0;
            A[i * LD_P + k] = l;
            for (int j = k + 1; j < LD_P; j++) A[i * LD_P + j] = V_SEL(nz, A[i * LD_P + j] - l * A[k * LD_P + j], A[i * LD_P + j]);
        }
    }
    return bad;
}

/* lu_solve() with lanes_lu()'s factors for one right-hand side b (LD_P) */
LD_LANE_CODE static void lanes_lu_solve(const ld_v *A, const ld_vm *piv, ld_v *b)
{
    for (int k = 0; k < LD_P - 1; k++)
        for (int i = k + 1; i < LD_P; i++) {
            const ld_vm m = piv[k] == i;
            if (v_any(m)) V_SWAP(m, b + k, b + i);
        }
    for (int i = 1; i < LD_P; i++)
        for (int k = 0; k < i; k++) b[i] = V_SEL(A[i * LD_P + k] != 0.0, b[i] - A[i * LD_P + k] * b[k], b[i]);
    for (int i = LD_P - 1; i >= 0; i--) {
        for (int k = i + 1; k < LD_P; k++) b[i] = V_SEL(A[i * LD_P + k] != 0.0, b[i] - A[i * LD_P + k] * b[k], b[i]);
        b[i] /= A[i * LD_P + i];
    }
}

/* max_abs() per lane: NaN where a lane holds one */
LD_LANE_CODE static ld_v lanes_max_abs(int n, const ld_v *x)
{
    ld_v most = V_ALL(0.0);
    ld_vm nan = VM_ALL(0);
    for (int i = 0; i < n; i++) {
        most = V_MAX(V_ABS(x[i]), most);
        nan |= x[i] != x[i];
    }
    return V_SEL(nan, V_ALL(NAN), most);
}

/* spread() in the lanes: B (LD_N x LD_P) of eq. (12) from lanes_eliminate()'s X */
LD_LANE_CODE __attribute__((always_inline)) static inline void lanes_spread(ld_lanes_t *L, const int *ind_u, const int *dep_u)
{
    memset(L->B, 0, sizeof(L->B));
    for (int j = 0; j < LD_P; j++) L->B[ind_u[j] * LD_P + j] = V_ALL(1.0);
    for (int i = 0; i < LD_M; i++)
        for (int j = 0; j < LD_P; j++) L->B[dep_u[i] * LD_P + j] = L->X[i * (LD_P + 1) + j];
}

/* band_fill(), band_lu(), band_solve() and band_unpermute_max() of eliminate() without w for the
 * LD_W J's in the lanes (laid out as the one-sample group's, pattern pat): X, *growth per lane;
 * the lanes that failed as a mask */
LD_LANE_CODE static ld_vm lanes_eliminate(ld_lanes_t *L, const ld_plan_t *P, const ld_pattern_t *pat,
                                          const ld_v *J, ld_v *growth)
{
    const int rows = LD_M, nind = LD_P, cols = nind + 1, kl = P->kl, w = P->kl + P->ku, st = P->ld - 1;
    ld_v *restrict band = L->band, *restrict Y = L->Y;
    ld_vm bad = VM_ALL(0);
    memset(band, 0, sizeof(ld_v) * rows * P->ld);
    memset(Y, 0, sizeof(ld_v) * rows * cols);
    for (int i = 0; i < rows; i++) {
        ld_v big = V_ALL(0.0);
        for (int e = pat->ptr[i]; e < pat->ptr[i + 1]; e++) {
            const ld_v x = V_ABS(L->Jv[e] = J[i * LD_N + pat->col[e]]);
            big = V_MAX(x, big);
        }
        const ld_v sc = L->sc[i] = V_SEL(big > 0.0, 1.0 / big, V_ALL(1.0));
        for (int e = pat->ptr[i]; e < pat->ptr[i + 1]; e++) {
            const int to = P->to[e];
            const ld_v x = L->Jv[e];
            if (to >= 0) band[to] = sc * x;
            else Y[-1 - to] = -sc * x;
        }
    }
    ld_v *a = band + kl;
    for (int k = 0; k < rows; k++) {                               /* band_lu_k() */
        const int last = k + kl < rows - 1 ? k + kl : rows - 1, end = k + w < rows - 1 ? k + w : rows - 1;
        ld_vm p = VM_ALL(k);
        ld_v big = V_ABS(a[k * st + k]);
        for (int i = k + 1; i <= last; i++) {
            const ld_v x = V_ABS(a[i * st + k]);
            const ld_vm m = x > big;
            big = V_SEL(m, x, big);
            p = (p & ~m) | (VM_ALL(i) & m);
        }
        L->piv[k] = p;
        bad |= ~(big > 0.0) | V_BAD(big);
        ld_v *restrict rk = a + k * st;
        for (int i = k + 1; i <= last; i++) {
            const ld_vm m = p == i;
            if (v_any(m))
                for (int j = k; j <= end; j++) V_SWAP(m, rk + j, a + i * st + j);
        }
        const ld_v inv = L->dinv[k] = 1.0 / rk[k];
        for (int i = k + 1; i <= last; i++) {
            ld_v *restrict ri = a + i * st;
            const ld_v l = ri[k] * inv;
            const ld_vm nz = l != 0.0;
            ri[k] = l;
            for (int j = k + 1; j <= end; j++) ri[j] = V_SEL(nz, ri[j] - l * rk[j], ri[j]);
        }
    }
    ld_v lo = V_ALL(INFINITY), hi = V_ALL(0.0);                    /* degenerate() */
    for (int k = 0; k < rows; k++) {
        const ld_v v = V_ABS(L->dinv[k]);
        lo = V_MIN(v, lo);
        hi = V_MAX(v, hi);
    }
    bad |= ~(lo > 64.0 * DBL_EPSILON * hi);
    lanes_band_solve(L, P, Y, nind, cols);
    ld_v most = V_ALL(0.0);                                        /* band_unpermute_max(), in one pass */
    ld_vm nan = VM_ALL(0);
    for (int s = 0; s < rows; s++) {
        const ld_v *y = Y + s * cols;
        ld_v *x = L->X + P->order[s] * cols;
        for (int c = 0; c < cols; c++) {           /* the last column is zero (no w): the max is the growth */
            x[c] = y[c];
            most = V_MAX(V_ABS(y[c]), most);
            nan |= y[c] != y[c];
        }
    }
    *growth = most;
    return bad | nan | V_BAD(most);
}

/* The sign of det Ĵ (factor_sign()) or of det BᵀQ (lu_sign()) per lane, from the pivots and the
 * diagonal of U (diag[k * step]) */
LD_LANE_CODE LD_MAYBE_UNUSED static ld_v lanes_sign(double sign, int n, const ld_vm *piv, const ld_v *diag, int step)
{
    ld_v out = V_ALL(sign);
    for (int k = 0; k < n; k++) {
        out = V_SEL(piv[k] != k, -out, out);
        out = V_SEL(diag[k * step] < 0.0, -out, out);
    }
    return out;
}

/* mv() in the lanes: out = A x + add (add NULL: 0), A LD_N x LD_N laid out as the group's (pattern pat) */
LD_LANE_CODE __attribute__((always_inline)) static inline void lanes_mv(const ld_pattern_t *pat, const ld_v *A, const ld_v *x,
                                                                        const ld_v *add, ld_v *out)
{
    for (int i = 0; i < LD_N; i++) {
        ld_v v = add ? add[i] : V_ALL(0.0);
        for (int e = pat->ptr[i]; e < pat->ptr[i + 1]; e++) v += A[i * LD_N + pat->col[e]] * x[pat->col[e]];
        out[i] = v;
    }
}

/* null_solve() in the lanes: u̇ = B a + d̄ from f (LD_N) and ρ (LD_M), with L's factors of Ĵ, B in
 * L->B and BᵀMB factored in L->A (M in L->Mg) */
LD_LANE_CODE static void lanes_null_solve(ld_lanes_t *L, const ld_plan_t *P, const int *ind_u, const int *dep_u,
                                          const ld_v *f, const ld_v *rho, ld_v *out)
{
    const ld_pattern_t *pm = LD_PATTERN(M);
    const ld_v *B = L->B;
    ld_v y[SZ(LD_M)], a[SZ(LD_P)];
    for (int i = 0; i < LD_M; i++) y[P->row[i]] = rho[i] * L->sc[i];      /* factor_solve() */
    lanes_band_solve(L, P, y, 1, 1);
    for (int j = 0; j < LD_P; j++) L->d[ind_u[j]] = V_ALL(0.0);
    for (int k = 0; k < LD_M; k++) L->d[dep_u[P->order[k]]] = y[k];
    lanes_mv(pm, L->Mg, L->d, NULL, L->rest);                     /* f - M d̄ */
    for (int i = 0; i < LD_N; i++) L->rest[i] = f[i] - L->rest[i];
    for (int r = 0; r < LD_P; r++) {                               /* a = Bᵀ (f - M d̄), BᵀMB a = it */
        ld_v v = V_ALL(0.0);
        for (int i = 0; i < LD_N; i++) {
            const ld_v b = B[i * LD_P + r];
            v = V_SEL(b != 0.0, v + b * L->rest[i], v);
        }
        a[r] = v;
    }
    lanes_lu_solve(L->A, L->apiv, a);
    for (int i = 0; i < LD_N; i++) {                               /* u̇ = d̄ + B a */
        ld_v v = L->d[i];
        for (int c = 0; c < LD_P; c++) v += B[i * LD_P + c] * a[c];
        out[i] = v;
    }
}

/* the nonzeros (pattern pat, rows x cols) of the LD_W samples' matrices src[l] into dst, laid out alike */
#define LANES_TAKE(dst, src, pat, rows, cols)                                                          \
    for (int i_ = 0; i_ < (rows); i_++)                                                                \
        for (int e_ = (pat)->ptr[i_]; e_ < (pat)->ptr[i_ + 1]; e_++)                                   \
            (dst)[i_ * (cols) + (pat)->col[e_]] = V_GATHER(src, i_ * (cols) + (pat)->col[e_])

/* The one-sample group sample by sample, where it has no copy in the lanes (the dynamics group if
 * all, else the inverse dynamics': M, h, Q, J), into L->M .. L->wk, and their nonzeros into the
 * lanes' Mg .. wkg */
LD_LANE_CODE static void lanes_groups(ld_lanes_t *L, const double *const *qs, const double *const *us, const double *t,
                                      const double *p, int all)
{
    for (int l = 0; l < LD_W; l++) {
        double tr[2 * LD_N];
        ld_trig(qs[l], tr);
        if (all) ld_dynamics(tr, qs[l], us[l], t[l], p, L->M[l], L->h[l], L->Q[l], L->J[l], L->bias[l], L->V[l], L->wk[l]);
        else ld_dynamics_id(tr, qs[l], us[l], t[l], p, L->M[l], L->h[l], L->Q[l], L->J[l]);
    }
    for (int i = 0; i < LD_N; i++) L->hg[i] = V_GATHER(L->h, i);
    LANES_TAKE(L->Mg, L->M, LD_PATTERN(M), LD_N, LD_N);
    LANES_TAKE(L->Qg, L->Q, LD_PATTERN(Q), LD_N, SZ(LD_K));
    LANES_TAKE(L->Jg, L->J, LD_PATTERN(J), LD_M, LD_N);
    if (!all) return;
    for (int i = 0; i < LD_N; i++) L->wkg[i] = V_GATHER(L->wk, i);
    for (int i = 0; i < LD_M; i++) L->biasg[i] = V_GATHER(L->bias, i);
    LANES_TAKE(L->Vg, L->V, LD_PATTERN(V), LD_N, LD_N);
}

/* forward_dynamics() in the lanes: accelerations_null() with B made there, and its refinement where
 * B's growth passes LD_REFINE_ABOVE, lane by lane (a lane that stops keeps its u̇ while the others
 * go on) */
LD_LANE_ENTRY int lanes_forward(ld_work_t *w, ld_lanes_t *L, int s, const double *t, const double *q,
                                const double *u, const double *tau, const int *ind_u, const int *dep_u,
                                double *qd, double *ud)
{
    ld_plan_t *P = &w->acc.F.plan;
    const ld_pattern_t *pj = LD_PATTERN(J), *pm = LD_PATTERN(M), *pv = LD_PATTERN(V);
    const double *qs[LD_W], *us[LD_W], *taus[LD_W];
    for (int l = 0; l < LD_W; l++) qs[l] = q + (s + l) * LD_N, us[l] = u + (s + l) * LD_N, taus[l] = tau + (s + l) * LD_K;
    if (!ld_dynamics_v(qs, us, t + s, w->p, L->Mg, L->hg, L->Qg, L->Jg, L->biasg, L->Vg, L->wkg))
        lanes_groups(L, qs, us, t + s, w->p, 1);
    if (!plan_fits(P, pj, LD_M, ind_u, dep_u)) plan_make(P, pj, LD_M, ind_u, dep_u);
    ld_v g;
    ld_vm bad = lanes_eliminate(L, P, pj, L->Jg, &g);
    if (v_any(bad)) return LD_FAILED;
    lanes_spread(L, ind_u, dep_u);
    const ld_v *B = L->B;
    ld_v tv[SZ(LD_K)];
    for (int j = 0; j < LD_K; j++) tv[j] = V_GATHER(taus, j);
    for (int i = 0; i < LD_N; i++) {                               /* f = Qτ - h, MB = M B */
        ld_v v = -L->hg[i], acc[SZ(LD_P)];
        for (int j = 0; j < LD_K; j++) v += L->Qg[i * SZ(LD_K) + j] * tv[j];
        L->f[i] = v;
        for (int c = 0; c < LD_P; c++) acc[c] = V_ALL(0.0);
        for (int e = pm->ptr[i]; e < pm->ptr[i + 1]; e++) {
            const ld_v m = L->Mg[i * LD_N + pm->col[e]];
            const ld_v *b = B + pm->col[e] * LD_P;
            for (int c = 0; c < LD_P; c++) acc[c] += m * b[c];
        }
        for (int c = 0; c < LD_P; c++) L->MB[i * LD_P + c] = acc[c];
    }
    for (int r = 0; r < LD_P; r++) {                               /* project(): BᵀMB */
        ld_v acc[SZ(LD_P)];
        for (int c = 0; c < LD_P; c++) acc[c] = V_ALL(0.0);
        for (int i = 0; i < LD_N; i++) {
            const ld_v b = B[i * LD_P + r];
            const ld_vm nz = b != 0.0;
            if (!v_any(nz)) continue;
            for (int c = 0; c < LD_P; c++) acc[c] = V_SEL(nz, acc[c] + b * L->MB[i * LD_P + c], acc[c]);
        }
        for (int c = 0; c < LD_P; c++) L->A[r * LD_P + c] = acc[c];
    }
    bad = lanes_lu(L->A, L->apiv);
    if (v_any(bad)) return LD_FAILED;
    ld_v rho[SZ(LD_M)], out[LD_N], res[LD_N], du[LD_N];
    for (int i = 0; i < LD_M; i++) rho[i] = -L->biasg[i];
    lanes_null_solve(L, P, ind_u, dep_u, L->f, rho, out);
    ld_vm active = g > LD_REFINE_ABOVE;                            /* the refinement, lane by lane */
    ld_v last = V_ALL(INFINITY);
    for (int it = 0; it < LD_REFINE && v_any(active); it++) {
        lanes_mv(pm, L->Mg, out, NULL, res);                       /* [f - M u̇; -bias - J u̇] */
        for (int i = 0; i < LD_N; i++) res[i] = L->f[i] - res[i];
        for (int i = 0; i < LD_M; i++) {
            ld_v v = -L->biasg[i];
            for (int e = pj->ptr[i]; e < pj->ptr[i + 1]; e++) v -= L->Jv[e] * out[pj->col[e]];
            rho[i] = v;
        }
        lanes_null_solve(L, P, ind_u, dep_u, res, rho, du);
        const ld_v size = lanes_max_abs(LD_N, du);
        active &= size < 0.5 * last;
        for (int i = 0; i < LD_N; i++) out[i] = V_SEL(active, out[i] + du[i], out[i]);
        active &= ~(size <= 16 * DBL_EPSILON * g * lanes_max_abs(LD_N, out));
        last = size;
    }
    for (int i = 0; i < LD_N; i++) bad |= V_BAD(out[i]);
    if (v_any(bad)) return LD_FAILED;
    ld_v uv[LD_N], qdv[LD_N];
    for (int c = 0; c < LD_N; c++) uv[c] = V_GATHER(us, c);
    lanes_mv(pv, L->Vg, uv, L->wkg, qdv);                         /* q̇ = V u + wk */
    for (int l = 0; l < LD_W; l++)
        for (int i = 0; i < LD_N; i++) ud[(s + l) * LD_N + i] = out[i][l], qd[(s + l) * LD_N + i] = qdv[i][l];
    return LD_OK;
}

#if LD_ID_LANES
LD_LANE_CODE static inline ld_v lanes_adjugate_norm1(const ld_v *A) LD_ADJUGATE_NORM1(ld_v, A, V_ABS, V_MAX)

LD_LANE_ENTRY int lanes_inverse(ld_id_work_t *w, ld_lanes_t *L, int s, const double *t, const double *q,
                                const double *u, const double *ud, const int *ind_u, const int *dep_u,
                                double growth_limit, double cond_limit, double *tau, double *cond,
                                double *growth_out, double *sign_out)
{
    ld_plan_t *P = &w->F.plan;
    const ld_pattern_t *pj = LD_PATTERN(J), *pm = LD_PATTERN(M), *pq = LD_PATTERN(Q);
    const double *qs[LD_W], *us[LD_W], *uds[LD_W];
    for (int l = 0; l < LD_W; l++) qs[l] = q + (s + l) * LD_N, us[l] = u + (s + l) * LD_N, uds[l] = ud + (s + l) * LD_N;
    if (!ld_dynamics_id_v(qs, us, t + s, w->p, L->Mg, L->hg, L->Qg, L->Jg))
        lanes_groups(L, qs, us, t + s, w->p, 0);
    if (!plan_fits(P, pj, LD_M, ind_u, dep_u)) plan_make(P, pj, LD_M, ind_u, dep_u);
    ld_v growth;
    ld_vm bad = lanes_eliminate(L, P, pj, L->Jg, &growth);
    bad |= ~(growth < growth_limit);
    if (v_any(bad)) return LD_FAILED;
    const ld_v sign_j = lanes_sign(P->sign, LD_M, L->piv, L->band + P->kl, P->ld);
    lanes_spread(L, ind_u, dep_u);
    ld_v udv[LD_N];
    for (int c = 0; c < LD_N; c++) udv[c] = V_GATHER(uds, c);
    lanes_mv(pm, L->Mg, udv, L->hg, L->r);                        /* r = h + M u̇ */
    for (int r = 0; r < LD_P; r++) {                               /* project_rows(): BᵀQ and Bᵀr */
        ld_v v = V_ALL(0.0), acc[SZ(LD_K)];
        for (int c = 0; c < LD_P; c++) acc[c] = V_ALL(0.0);
        for (int i = 0; i < LD_N; i++) {
            const ld_v b = L->B[i * LD_P + r];
            const ld_vm nz = b != 0.0;
            if (!v_any(nz)) continue;
            v = V_SEL(nz, v + b * L->r[i], v);
            for (int e = pq->ptr[i]; e < pq->ptr[i + 1]; e++) {
                const int c = pq->col[e];
                acc[c] = V_SEL(nz, acc[c] + b * L->Qg[i * SZ(LD_K) + c], acc[c]);
            }
        }
        for (int c = 0; c < LD_P; c++) L->A[r * LD_P + c] = acc[c];
        L->tau[r] = v;
    }
    ld_v *A = L->A, norm_a = V_ALL(0.0), small;                    /* norm1() */
    for (int j = 0; j < LD_P; j++) {
        ld_v c = V_ALL(0.0);
        for (int i = 0; i < LD_P; i++) c += V_ABS(A[i * LD_P + j]);
        norm_a = V_MAX(c, norm_a);
    }
    small = V_SEL((norm_a > 1e-100) & (norm_a < 1e100), lanes_adjugate_norm1(A), V_ALL(NAN));
    bad = ~(small > 0.0) | V_BAD(small);                           /* the LU inverse's case: one at a time */
    bad |= lanes_lu(A, L->apiv);
    if (v_any(bad)) return LD_FAILED;
    const ld_v sign = sign_j * lanes_sign(1.0, LD_P, L->apiv, A, LD_P + 1);
    ld_v *b = L->tau;
    lanes_lu_solve(A, L->apiv, b);
    const ld_v c = norm_a * small;
    bad = ~(c < cond_limit);
    for (int j = 0; j < LD_K; j++) bad |= V_BAD(b[j]);
    if (v_any(bad)) return LD_FAILED;
    for (int l = 0; l < LD_W; l++) {
        for (int j = 0; j < LD_K; j++) tau[(s + l) * SZ(LD_K) + j] = b[j][l];
        cond[s + l] = c[l];
        growth_out[s + l] = growth[l];
        sign_out[s + l] = sign[l];
    }
    return LD_OK;
}
#endif
#endif
#endif

#if LD_UNIT != 3                /* the drivers: unit 2 of loopdyn's own build (codegen) */

/* --- the right-hand side of eq. (20) for full (q, u), over N states (q̇, u̇ each N x LD_N) -------- */
static int forward_dynamics(ld_work_t *w, void *lanes_work, int N, const double *t, const double *q, const double *u,
                            const double *tau, const int *ind_u, const int *dep_u, double *qd, double *ud, int *bad)
{
#ifdef LD_LANES
    ld_lanes_t *lanes = lanes_work && lanes_for(N) ? lanes_work : NULL;      /* NULL: one sample at a time */
    int wait = 0;
#else
    (void)lanes_work;
#endif
    for (int s = 0; s < N; s++) {
#ifdef LD_LANES
        LD_TRY_LANES(lanes, lanes_forward(w, lanes, s, t, q, u, tau, ind_u, dep_u, qd, ud));
#endif
        double tr[2 * LD_N];
        *bad = s;
        ld_trig(q + s * LD_N, tr);
        if (accelerations(w, tr, q + s * LD_N, u + s * LD_N, t[s], tau + s * LD_K, ind_u, dep_u, NULL, NULL, 0.0,
                          qd + s * LD_N, ud + s * LD_N))
            return LD_SINGULAR;
    }
    *bad = -1;
    return LD_OK;
}

typedef struct {
    const double *p, *t, *q, *u, *tau;
    const int *ind_u, *dep_u;
    double *qd, *ud;
} ld_fd_args_t;

static int forward_block(const void *args, int s0, int n, void **work, int *bad)
{
    const ld_fd_args_t *a = args;
    CHUNK_WORK(ld_fd_work_t, w, work);
    w->chain.p = a->p;
    return forward_dynamics(&w->chain, LD_FD_LANES(w), n, a->t + s0, a->q + s0 * LD_N, a->u + s0 * LD_N,
                            a->tau + s0 * LD_K, a->ind_u, a->dep_u, a->qd + s0 * LD_N, a->ud + s0 * LD_N, bad);
}

int ld_forward_dynamics(const double *p, int N, int threads, const double *t, const double *q, const double *u,
                        const double *tau, const int *ind_u, const int *dep_u, double *qd, double *ud, int *bad)
{
    const ld_fd_args_t a = {p, t, q, u, tau, ind_u, dep_u, qd, ud};
    return in_blocks(forward_block, &a, N, threads, 4, bad);
}

/* The 1-norm (largest column sum) of an n x n matrix. */
static double norm1(int n, const double *A)
{
    double big = 0.0;
    for (int j = 0; j < n; j++) {
        double c = 0.0;
        for (int i = 0; i < n; i++) c += fabs(A[i * n + j]);
        big = c > big ? c : big;
    }
    return big;
}

static double adjugate_norm1(const double *A) LD_ADJUGATE_NORM1(double, A, fabs, LD_MAX)

/* ‖A⁻¹‖₁ from the LU factors lu, piv of A (LD_P x LD_P), its inverse column by column: where
 * adjugate_norm1() does not serve (p > 3, a scale out of its range, det A rounded to 0).  Out of
 * line: inlined in the loop for its rare use, it cost the 2RSS+PPaP's ID 2 %. */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static double lu_inverse_norm1(const double *lu, const int *piv)
{
    double Ainv[SZ(LD_P * LD_P)];
    for (int i = 0; i < LD_P * LD_P; i++) Ainv[i] = (i % (LD_P + 1)) == 0 ? 1.0 : 0.0;
    lu_solve(LD_P, lu, piv, Ainv, LD_P, LD_P);
    return norm1(LD_P, Ainv);
}

/* --- inverse dynamics over N samples: Bᵀ Q τ = Bᵀ (M u̇ + h), eq. (19) ----------------------------- */
static int inverse_dynamics(ld_id_work_t *w, int N, const double *t, const double *q, const double *u,
                            const double *ud, const int *ind_u, const int *dep_u, double growth_limit,
                            double cond_limit, double *tau, double *cond, double *growth_out, double *sign_out, int *bad)
{
    double *restrict M = w->M, *restrict h = w->h, *restrict Q = w->Q, *restrict J = w->J, *restrict X = w->X;
    double *restrict B = w->B, *restrict A = w->A, *restrict r = w->r;
    int *piv = w->piv;
    if (LD_K != LD_P) return LD_FAILED;
#if LD_ID_LANES
    const int lanes = lanes_for(N);
    int wait = 0;
#endif
    for (int s = 0; s < N; s++) {
#if LD_ID_LANES
        LD_TRY_LANES(lanes, lanes_inverse(w, &w->lanes, s, t, q, u, ud, ind_u, dep_u, growth_limit, cond_limit, tau,
                                          cond, growth_out, sign_out));
#endif
        const double *qs = q + s * LD_N, *us = u + s * LD_N, *uds = ud + s * LD_N;
        double growth = 0.0, tr[2 * LD_N];
        *bad = s;
        ld_trig(qs, tr);
        ld_dynamics_id(tr, qs, us, t[s], w->p, M, h, Q, J);
        if (LD_M && eliminate(LD_PATTERN(J), LD_M, J, NULL, ind_u, dep_u, X, &growth, &w->F)) return LD_SINGULAR;
        growth_out[s] = LD_M ? growth : 1.0;
        sign_out[s] = LD_M ? factor_sign(&w->F) : 1.0;
        if (!(growth < growth_limit)) return LD_CONDITION;
        spread(X, ind_u, dep_u, B, NULL);
        mv(LD_PATTERN(M), M, uds, h, r);
        project(B, LD_PATTERN(Q), Q, LD_P, SZ(LD_K), r, A, tau + s * SZ(LD_K));
        /* the 1-norm condition number of BᵀQ: from its adjugate where p <= 3 (whose products stay
         * normal numbers where |A| lies within 1e±100), else from its explicit inverse */
        const double norm_a = norm1(LD_P, A);
        double small = LD_P <= 3 && norm_a > 1e-100 && norm_a < 1e100 ? adjugate_norm1(A) : NAN;
        if (lu(LD_P, A, piv)) { cond[s] = INFINITY; return LD_CONDITION; }
        /* the sign of det BᵀQ too: whatever the partition, a type II position crossed between
         * samples flips it (BᵀQ loses rank where the inputs cannot move the mechanism) */
        sign_out[s] *= lu_sign(LD_P, A, piv);
        lu_solve(LD_P, A, piv, tau + s * SZ(LD_K), 1, 1);
        if (!(small > 0.0 && small < INFINITY)) small = lu_inverse_norm1(A, piv);
        cond[s] = norm_a * small;
        if (!(cond[s] < cond_limit)) return LD_CONDITION;
        if (!isfinite(max_abs(LD_K, tau + s * SZ(LD_K)))) return LD_SINGULAR;   /* a NaN or inf in u, u̇ */
    }
    *bad = -1;
    return LD_OK;
}

typedef struct {
    const double *p, *t, *q, *u, *ud;
    const int *ind_u, *dep_u;
    double growth_limit, cond_limit, *tau, *cond, *growth, *sign;
} ld_id_args_t;

static int inverse_block(const void *args, int s0, int n, void **work, int *bad)
{
    const ld_id_args_t *a = args;
    CHUNK_WORK(ld_id_work_t, w, work);
    w->p = a->p;
    return inverse_dynamics(w, n, a->t + s0, a->q + s0 * LD_N, a->u + s0 * LD_N, a->ud + s0 * LD_N, a->ind_u,
                            a->dep_u, a->growth_limit, a->cond_limit, a->tau + s0 * SZ(LD_K), a->cond + s0,
                            a->growth + s0, a->sign + s0, bad);
}

int ld_inverse_dynamics(const double *p, int N, int threads, const double *t, const double *q, const double *u,
                        const double *ud, const int *ind_u, const int *dep_u, double growth_limit, double cond_limit,
                        double *tau, double *cond, double *growth, double *sign, int *bad)
{
    const ld_id_args_t a = {p, t, q, u, ud, ind_u, dep_u, growth_limit, cond_limit, tau, cond, growth, sign};
    return in_blocks(inverse_block, &a, N, threads, 4, bad);
}

/* --- inverse kinematics by continuation, then speeds and accelerations (eq. 12 and its rate) ---- */
typedef struct {
    ld_work_t chain;                         /* Newton's */
    double J[SZ(LD_M * LD_N)], w[SZ(LD_M)], V[LD_N * LD_N], wk[LD_N], bias[SZ(LD_M)];
    double X[SZ(LD_M * (LD_P + 1))], rhs[SZ(LD_M)];
    ld_factor_t F;
} ld_ik_work_t;

/* The arguments of one ld_inverse_kinematics call, and its path's segments (see below). */
#define LD_IK_SEGMENT 256           /* samples per segment, at least */
#define LD_IK_SEGMENTS 32           /* segments, at most */
#define LD_IK_AGREE 1e-6            /* a segment's seeded start and the continuation's agree this well */
typedef struct {
    const double *p, *t, *qi, *ui, *udi;
    const int *ind, *dep;
    double tol, cond_limit, *q, *u, *ud, *res, *growth, *sign;
    int S, start[LD_IK_SEGMENTS + 1], *code, *bad, *seeded;
} ld_ik_args_t;

/* The second-order Taylor step from (q, u, u̇) over dt: the continuation's guess, which keeps the branch. */
static void taylor(double dt, const double *q, const double *u, const double *ud, double *out)
{
    for (int i = 0; i < LD_N; i++) out[i] = q[i] + dt * u[i] + 0.5 * dt * dt * ud[i];
}

/* Sample s's guess from sample s - 1 of the path (q, u, u̇ of a->q, a->u, a->ud) into out. */
static void predict(const ld_ik_args_t *a, int s, double *out)
{
    taylor(a->t[s] - a->t[s - 1], a->q + (s - 1) * LD_N, a->u + (s - 1) * LD_N, a->ud + (s - 1) * LD_N, out);
}

/* Samples s0 .. s1-1 of the path in place: sample s0 from the guess q[s0], each later one from the
 * Taylor step of the one before. */
static int inverse_kinematics(ld_ik_work_t *work, const ld_ik_args_t *a, int s0, int s1, int *bad)
{
    double *restrict J = work->J, *restrict w = work->w, *restrict V = work->V, *restrict wk = work->wk;
    double *restrict bias = work->bias, *restrict X = work->X;
    double *restrict rhs = work->rhs;
    ld_factor_t *F = &work->F;
    const double *t = a->t, *qi = a->qi, *ui = a->ui, *udi = a->udi;
    const int *ind = a->ind, *dep = a->dep;
    for (int s = s0; s < s1; s++) {
        double *qs = a->q + s * LD_N, *us = a->u + s * LD_N, *uds = a->ud + s * LD_N, growth = 0.0;
        *bad = s;
        if (s > s0) predict(a, s, qs);
        for (int j = 0; j < LD_P; j++) qs[ind[j]] = qi[s * LD_P + j];
        a->res[s] = 0.0;
        double tr[2 * LD_N];
        ld_trig(qs, tr);
        if (LD_MH && newton(&work->chain, qs, t[s], dep, a->tol, 50, a->res + s, 100.0 * a->tol, 0, tr)) return LD_NEWTON;
        ld_velocity(tr, qs, t[s], work->chain.p, J, w, V, wk);
        if (LD_M && eliminate(LD_PATTERN(J), LD_M, J, w, ind, dep, X, &growth, F)) return LD_SINGULAR;
        a->growth[s] = LD_M ? growth : 1.0;
        a->sign[s] = LD_M ? factor_sign(F) : 1.0;
        if (!(growth < a->cond_limit)) return LD_CONDITION;
        for (int j = 0; j < LD_P; j++) { us[ind[j]] = ui[s * LD_P + j]; uds[ind[j]] = udi[s * LD_P + j]; }
        for (int i = 0; i < LD_M; i++) {
            double v = X[i * (LD_P + 1) + LD_P];
            for (int j = 0; j < LD_P; j++) v += X[i * (LD_P + 1) + j] * ui[s * LD_P + j];
            us[dep[i]] = v;
        }
        if (!LD_M) continue;
        ld_bias(qs, us, t[s], work->chain.p, bias);
        for (int i = 0; i < LD_M; i++) {
            double v = -bias[i];
            for (int j = 0; j < LD_P; j++) v -= J[i * LD_N + ind[j]] * udi[s * LD_P + j];
            rhs[i] = v;
        }
        factor_solve(F, rhs);           /* the Ĵ of the speeds, already factored */
        for (int i = 0; i < LD_M; i++) uds[dep[i]] = rhs[i];
    }
    *bad = -1;
    return LD_OK;
}

/* Segments k0 .. k0+nk-1 that have a seeded start (a chunk of in_blocks): each continues from
 * its first sample, already solved, to its end; its code and failing sample are kept. */
static int ik_segments(const void *args, int k0, int nk, void **work, int *bad)
{
    const ld_ik_args_t *a = args;
    CHUNK_WORK(ld_ik_work_t, w, work);
    w->chain.p = a->p;
    for (int k = k0; k < k0 + nk; k++) {
        const int s = a->start[k] + 1;
        if (!a->seeded[k] || s >= a->start[k + 1]) continue;
        int at = -1;                    /* written at every sample: on this thread's stack, not beside
                                         * the other threads' entries of a->bad */
        predict(a, s, a->q + s * LD_N);
        a->code[k] = inverse_kinematics(w, a, s, a->start[k + 1], &at);
        a->bad[k] = at;
    }
    *bad = -1;
    return LD_OK;
}

/* Whether segment k's seeded first sample is where the continuation from the end of segment k-1
 * goes: Newton from the Taylor step (in guess) lands within LD_IK_AGREE of it. */
static int continues(ld_ik_work_t *w, const ld_ik_args_t *a, int k, double *guess)
{
    const int s = a->start[k];
    const double *qs = a->q + s * LD_N;
    double r = 0.0, tr[2 * LD_N];
    for (int j = 0; j < LD_P; j++) guess[a->ind[j]] = a->qi[s * LD_P + j];
    ld_trig(guess, tr);
    if (LD_MH && newton(&w->chain, guess, a->t[s], a->dep, a->tol, 50, &r, 100.0 * a->tol, 0, tr)) return 0;
    for (int i = 0; i < LD_N; i++)
        if (!(fabs(guess[i] - qs[i]) <= LD_IK_AGREE * (1.0 + fabs(qs[i])))) return 0;
    return 1;
}

/* The whole path.  It is cut into S segments, S fixed by N alone (one below 2 LD_IK_SEGMENT
 * samples: then this is the plain continuation).  Each segment's first sample is seeded, in
 * order, by a Taylor step from the previous segment's first; the segments then continue in
 * parallel (T threads); then, in order, each segment whose start is not where the continuation
 * from its predecessor's end goes, or that failed, is solved again by that continuation.  So the
 * result does not depend on T (bit for bit), every sample is on the branch the continuation
 * keeps, and a failure is the first in sample order with the continuation's own code. */
static int inverse_path(ld_ik_work_t *w, ld_ik_args_t *a, int T, int *bad)
{
    double guess[LD_N];
    int code = LD_OK;
    for (int k = 0; k < a->S; k++) a->seeded[k] = 0, a->code[k] = LD_OK;
    for (int k = 0; k < a->S; k++) {            /* the seeds, one sample each */
        const int s = a->start[k], r = k ? a->start[k - 1] : 0;
        if (k) taylor(a->t[s] - a->t[r], a->q + r * LD_N, a->u + r * LD_N, a->ud + r * LD_N, a->q + s * LD_N);
        code = inverse_kinematics(w, a, s, s + 1, bad);
        if (code && !k) return code;            /* the first sample fails as in any continuation */
        if (code) break;
        a->seeded[k] = 1;
    }
    code = in_blocks(ik_segments, a, a->S, T, 1, bad);
    if (code) return code;
    for (int k = 0; k < a->S; k++) {            /* in order: each start checked against the path before it */
        const int s = a->start[k];
        if (k) predict(a, s, guess);
        if (k && (!a->seeded[k] || a->code[k] || !continues(w, a, k, guess))) {
            predict(a, s, a->q + s * LD_N);
            a->code[k] = inverse_kinematics(w, a, s, a->start[k + 1], a->bad + k);
        }
        if (a->code[k]) { *bad = a->bad[k]; return a->code[k]; }
    }
    *bad = -1;
    return LD_OK;
}

int ld_inverse_kinematics(const double *p, int N, int threads, const double *t, const double *qi, const double *ui,
                          const double *udi, const int *ind, const int *dep, double tol, double cond_limit,
                          double *q, double *u, double *ud, double *res, double *growth, double *sign, int *bad)
{
    int code_k[LD_IK_SEGMENTS], bad_k[LD_IK_SEGMENTS], seeded[LD_IK_SEGMENTS];
    ld_ik_args_t a = {p, t, qi, ui, udi, ind, dep, tol, cond_limit, q, u, ud, res, growth, sign,
                      0, {0}, code_k, bad_k, seeded};
    a.S = N / LD_IK_SEGMENT < 2 ? 1 : N / LD_IK_SEGMENT > LD_IK_SEGMENTS ? LD_IK_SEGMENTS : N / LD_IK_SEGMENT;
    for (int k = 0; k <= a.S; k++) a.start[k] = (int)((long long)N * k / a.S);
    WITH_WORK(ld_ik_work_t, w, w->chain.p = p, inverse_path(w, &a, threads, bad));
}

/* --- direct dynamics: DOP853 on y = [q_ind, u_ind] of one partition ----------------------------- */
/* Ĵ's row sizes spread this much more than at the partition's start: evaluate in long double */
#define LD_WINDOW 30.0
/* ... and this much more: a singular position within ~1e-3 of the partition's scale, where even
 * long double leaves noise, so the step is moved (at most LD_NUDGES times; see ld_simulate) */
#define LD_NEAR 1000.0
#define LD_NUDGES 2

#define STAGES 12

/* --- the input law of the direct dynamics: constant, tabulated, PD or computed torque ----------- */
struct ld_law_work {
    double M[LD_N * LD_N], h[LD_N], Q[SZ(LD_N * LD_K)], J[SZ(LD_M * LD_N)], bias[SZ(LD_M)], V[LD_N * LD_N], wk[LD_N];
    double X[SZ(LD_M * (LD_P + 1))], B[SZ(LD_N * LD_P)], A[SZ(LD_P * LD_P)], ud[LD_N], r[LD_N], rhs[SZ(LD_M)];
    int piv[SZ(LD_P)];
    ld_factor_t F;
    const double *p;
};

/* c's piecewise polynomial at t and its first `rates` (<= 2) time derivatives, into out
 * ((rates + 1) x LD_K); outside the breakpoints the end is held, its rates zero (as
 * loopdyn.control.piecewise and loopdyn.trajectory hold a motion's ends). */
static void piecewise(const ld_rhs_t *c, double t, int rates, double *out)
{
    const double *x = c->pp_x;
    const int n = c->pp_n, o = c->pp_order, held = !(t >= x[0] && t <= x[n]);
    const double tc = t < x[0] ? x[0] : (t > x[n] ? x[n] : t);
    int lo = 0, hi = n - 1;             /* the last interval i with x[i] <= tc, by bisection */
    while (lo < hi) {
        const int mid = (lo + hi + 1) / 2;
        if (x[mid] <= tc) lo = mid; else hi = mid - 1;
    }
    const double s = tc - x[lo], *cf = c->pp_c + (size_t)lo * (o + 1) * LD_K;
    for (int j = 0; j < LD_K; j++) {
        double v[3] = {0.0, 0.0, 0.0};  /* Horner's scheme for the value and its two rates */
        for (int k = 0; k <= o; k++) {
            v[2] = v[2] * s + 2.0 * v[1];
            v[1] = v[1] * s + v[0];
            v[0] = v[0] * s + cf[k * LD_K + j];
        }
        for (int d = 0; d <= rates; d++) out[d * LD_K + j] = (d && held) ? 0.0 : v[d];
    }
}

/* τ from eq. (19), Bᵀ Q τ = Bᵀ (M u̇ + h), with B of the partition ind (LD_K = LD_P coordinates) and
 * u̇ given there by a (in tau on entry), completed by J u̇ + J̇u + ẇ = 0: the feed-forward of
 * computed torque, which the exact model turns into exactly those accelerations. */
static int computed_torque(struct ld_law_work *w, double t, const double *q, const double *u, const int *ind,
                           const int *dep, double *tau)
{
    double *restrict ud = w->ud, *restrict r = w->r, *restrict rhs = w->rhs;
    double tr[2 * LD_N];
    if (LD_K != LD_P) return LD_FAILED;
    ld_trig(q, tr);
    ld_dynamics(tr, q, u, t, w->p, w->M, w->h, w->Q, w->J, w->bias, w->V, w->wk);
    if (LD_M && eliminate(LD_PATTERN(J), LD_M, w->J, NULL, ind, dep, w->X, NULL, &w->F)) return LD_SINGULAR;
    spread(w->X, ind, dep, w->B, NULL);
    for (int j = 0; j < LD_P; j++) ud[ind[j]] = tau[j];
    for (int i = 0; i < LD_M; i++) {    /* Ĵ u̇_dep = -(J̇u + ẇ) - J_ind a */
        double v = -w->bias[i];
        for (int j = 0; j < LD_P; j++) v -= w->J[i * LD_N + ind[j]] * tau[j];
        rhs[i] = v;
    }
    if (LD_M) factor_solve(&w->F, rhs);
    for (int i = 0; i < LD_M; i++) ud[dep[i]] = rhs[i];
    mv(LD_PATTERN(M), w->M, ud, w->h, r);
    project(w->B, LD_PATTERN(Q), w->Q, LD_P, SZ(LD_K), r, w->A, tau);
    if (lu(LD_P, w->A, w->piv)) return LD_SINGULAR;
    lu_solve(LD_P, w->A, w->piv, tau, 1, 1);
    return isfinite(max_abs(LD_P, tau)) ? LD_OK : LD_SINGULAR;
}

/* The inputs of c's law at (t, q, u).  The feedbacks' error e = reference - q[act] (and ė with
 * the speeds u[act], the rates with u = q̇): PD τ = kp e + kd ė; computed torque the inputs of
 * the accelerations q̈_ref + kd ė + kp e, so that ë + kd ė + kp e = 0. */
static int ld_inputs(const ld_rhs_t *c, struct ld_law_work *w, double t, const double *q, const double *u, double *tau)
{
    double ref[3 * SZ(LD_K)];
    if (c->law == LD_LAW_CONSTANT) {
        for (int j = 0; j < LD_K; j++) tau[j] = c->tau[j];
        return LD_OK;
    }
    piecewise(c, t, c->law == LD_LAW_TABLE ? 0 : 2, ref);
    for (int j = 0; j < LD_K; j++) {
        const double e = ref[j] - q[c->act[j]], ed = ref[LD_K + j] - u[c->act[j]];
        tau[j] = c->law == LD_LAW_TABLE ? ref[j]
               : c->law == LD_LAW_PD ? c->kp[j] * e + c->kd[j] * ed
               : ref[2 * LD_K + j] + c->kd[j] * ed + c->kp[j] * e;
    }
    return c->law == LD_LAW_COMPUTED_TORQUE ? computed_torque(w, t, q, u, c->act, c->act_dep, tau) : LD_OK;
}

/* The work arrays of one ld_simulate call: the chain's in both precisions (the long double ones
 * are touched only near singular positions), the stages, and coordinate_growth's. */
typedef struct {
    ld_work_t d;
    ld_work_t_x x;
    double K[STAGES + 1][SZ(NY)], yt[SZ(NY)], yn[SZ(NY)], scale[SZ(NY)];
    double f[SZ(LD_MH)], Phi[SZ(LD_MH * LD_N)];
    ld_factor_t F;
    struct ld_law_work law;
} ld_sim_work_t;

/* dy/dt at (t, y) for the integrator, and c->q, c->u, c->qd of that state.  Evaluated in double;
 * where Ĵ's rows have spread apart past LD_WINDOW times c->shrink0 (a singular position is near)
 * the evaluation is repeated in long double from the double answer, since there rounding is
 * amplified like 1 / distance³ (the A02 N four-bar: u̇ wrong by 1e-5 relative 3e-4 rad from the
 * flat position) and a stage that lands there spoils the step without the error estimate
 * noticing.  c->near flags a stage past LD_NEAR times c->shrink0. */
static int rhs(ld_rhs_t *c, ld_sim_work_t *w, double t, const double *y, double *dy)
{
    double g = 0.0, shrink = 1.0;
    c->nfev++;
    const double dt = t - c->t_ref;
    for (int i = 0; i < LD_N; i++)      /* Newton's guess: the reference's Taylor series */
        c->q[i] = c->q_ref[i] + dt * (c->qd_ref[i] + dt * (0.5 * c->qdd_ref[i] + dt * c->qddd_ref[i] / 6.0));
    for (int r = 0; c->sloped && r < LD_MH; r++) {   /* ... moved with the stage's q_ind off the series */
        double v = 0.0;
        for (int j = 0; j < LD_NQ; j++) v += c->slope_ref[r * (LD_NQ + 1) + j] * (y[j] - c->q[c->ind_q[j]]);
        c->q[c->dep_q[r]] += v;
    }
    const int code = evaluate(c, &w->d, t, y, c->q, c->u, c->qd, dy, &g, &shrink);
    if (!(c->shrink0 > 0.0)) c->shrink0 = shrink;
    c->near = shrink > LD_NEAR * c->shrink0;
    if (!code && shrink > LD_WINDOW * c->shrink0) {
        long double q[LD_N], u[LD_N], qd[LD_N], yx[SZ(NY)], dyx[SZ(NY)];
        for (int i = 0; i < LD_N; i++) q[i] = c->q[i];
        for (int i = 0; i < NY; i++) yx[i] = y[i];
        if (!evaluate_x(c, &w->x, t, yx, q, u, qd, dyx, &g, &shrink)) {
            c->nfev_x++;
            for (int i = 0; i < LD_N; i++) { c->q[i] = (double)q[i]; c->u[i] = (double)u[i]; c->qd[i] = (double)qd[i]; }
            for (int i = 0; i < NY; i++) dy[i] = (double)dyx[i];
        }
    }
    c->growth = g;
    return code;
}

/* q̈ ≈ V u̇ (exact for the default speeds; V̇u + ẇ left out) of the last evaluation, and q⃛ a
 * backward difference of q̈ over the step: Newton's reference at the accepted state at t (before
 * c->t_ref moves there), for its guess of the next step's stages (rhs()).  The second-order guess
 * saved a fifth of Newton's LUs over the first-order one (2RSS+PPaP: 2.61 -> 2.16 per evaluation);
 * the third order with the slope of coordinate_growth() halves Newton's first step, median
 * 6.9e-6 -> 2.4e-6 (2RSS+PPaP, 1 s of simulation; the five-bar 7.1e-5 -> 3.4e-5), and its chord
 * steps go 1.87 -> 1.39 per evaluation (five-bar 2.67 -> 2.47). */
static void new_rates(ld_rhs_t *c, const ld_sim_work_t *w, double t)
{
    double qdd[LD_N];
    mv(LD_PATTERN(V), w->d.acc.V, w->d.eval.ud, NULL, qdd);
    for (int i = 0; i < LD_N; i++) {
        c->qddd_ref[i] = c->rated ? (qdd[i] - c->qdd_ref[i]) / (t - c->t_ref) : 0.0;
        c->qdd_ref[i] = qdd[i];
    }
    c->rated = 1;
}

/* Growth of the coordinate partition (∂f/∂q split by ind_q/dep_q) at c->q, and its ∂q_dep/∂q_ind
 * into c->slope_ref for Newton's guess (rhs()). */
static double coordinate_growth(ld_rhs_t *c, ld_sim_work_t *w, double t)
{
    double g = INFINITY, tr[2 * LD_N];
    if (!LD_MH) return 0.0;
    ld_trig(c->q, tr);
    ld_position(tr, c->q, t, w->d.p, w->f, w->Phi);
    c->sloped = !eliminate(LD_PATTERN(Phi), LD_MH, w->Phi, NULL, c->ind_q, c->dep_q, c->slope_ref, &g, &w->F);
    return c->sloped ? g : INFINITY;
}

typedef struct {
    double t, t_end, h_abs, rtol, atol, max_step, limit;
    double min_step;                 /* a step below this (and below 10 ulp of t) fails the run */
    long max_nfev;                   /* evaluations of the context allowed (<= 0: no limit) */
    long pause;                      /* return LD_PAUSE after this many evaluations of a call (<= 0: never) */
    double pause_cpu;                /* ... or this much processor time [s] (<= 0: never) */
    double y[SZ(NY)], f[SZ(NY)];   /* state and its derivative at t (f valid when have_f) */
    int have_f;
    const double *t_eval;            /* output times (NULL: every accepted step) */
    int n_eval, i_eval;
    double *t_out, *q_out, *u_out;   /* output buffers of cap samples */
    int cap, n_out;
    double growth;                   /* the proxy at the last accepted step */
} ld_sim_t;

static double rms(int n, const double *x, const double *scale)
{
    double s = 0.0;
    for (int i = 0; i < n; i++) s += (x[i] / scale[i]) * (x[i] / scale[i]);
    return n ? sqrt(s / n) : 0.0;
}

/* SciPy's select_initial_step for order 7. */
static void initial_step(ld_rhs_t *c, ld_sim_work_t *w, ld_sim_t *s, double t_stop)
{
    double *restrict scale = w->scale, *restrict y1 = w->yt, *restrict f1 = w->K[1], *restrict diff = w->K[2];
    const double span = fabs(t_stop - s->t);
    for (int i = 0; i < NY; i++) scale[i] = s->atol + fabs(s->y[i]) * s->rtol;
    const double d0 = rms(NY, s->y, scale), d1 = rms(NY, s->f, scale);
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    h0 = h0 < span ? h0 : span;
    for (int i = 0; i < NY; i++) y1[i] = s->y[i] + h0 * s->f[i];
    if (rhs(c, w, s->t + h0, y1, f1)) { s->h_abs = h0 * 1e-3; return; }
    for (int i = 0; i < NY; i++) diff[i] = f1[i] - s->f[i];
    const double d2 = rms(NY, diff, scale) / h0, dm = d1 > d2 ? d1 : d2;
    double h1 = (d1 <= 1e-15 && d2 <= 1e-15) ? fmax(1e-6, h0 * 1e-3) : pow(0.01 / dm, 1.0 / 8.0);
    double h = fmin(100 * h0, h1);
    h = fmin(h, span);
    s->h_abs = fmin(h, s->max_step);
}

static void record(ld_rhs_t *c, ld_sim_t *s, double t)
{
    s->t_out[s->n_out] = t;
    memcpy(s->q_out + s->n_out * LD_N, c->q, sizeof(double) * LD_N);
    memcpy(s->u_out + s->n_out * LD_N, c->u, sizeof(double) * LD_N);
    s->n_out++;
}

/* Whether a call that started at (nfev0, cpu0) has run long enough to give Python its turn. */
static int paused(const ld_rhs_t *c, const ld_sim_t *s, long nfev0, clock_t cpu0, long *last_read)
{
    if (s->pause > 0 && c->nfev - nfev0 >= s->pause) return 1;
    /* the clock is read after every 256 evaluations: it costs about as much as a small model's
     * evaluation, and a large model's 256 take well under the pause (counting steps instead let a
     * model of 1 ms per evaluation run a second between reads) */
    if (!(s->pause_cpu > 0.0) || c->nfev - *last_read < 256) return 0;
    *last_read = c->nfev;
    return (double)(clock() - cpu0) >= s->pause_cpu * CLOCKS_PER_SEC;
}

static int simulate(ld_rhs_t *c, ld_sim_t *s, ld_sim_work_t *w)
{
    double (*K)[SZ(NY)] = w->K, *yt = w->yt, *yn = w->yn, *scale = w->scale;
    const long nfev0 = c->nfev;
    const clock_t cpu0 = clock();
    long last_read = nfev0;
    if (!s->have_f) {
        if (rhs(c, w, s->t, s->y, s->f)) return LD_SINGULAR;
        s->have_f = 1;
        if (s->h_abs <= 0.0) initial_step(c, w, s, s->t_end);
    }
    while (s->t < s->t_end) {
        if (s->n_out >= s->cap) return LD_FULL;
        const double t_stop = (s->t_eval && s->i_eval < s->n_eval) ? fmin(s->t_eval[s->i_eval], s->t_end) : s->t_end;
        const double min_step = fmax(s->min_step, 10.0 * fabs(nextafter(s->t, INFINITY) - s->t));
        double h_abs = fmin(s->h_abs, s->max_step), err = 0.0;
        h_abs = h_abs < min_step ? min_step : h_abs;
        int rejected = 0, nudges = 0;
        for (;;) {
            if (h_abs < min_step) return LD_FAILED;
            if (s->max_nfev > 0 && c->nfev >= s->max_nfev) return LD_BUDGET;
            double t_new = s->t + h_abs;
            if (t_new > t_stop) t_new = t_stop;
            const double h = t_new - s->t;
            int bad = 0, near = 0;
            h_abs = fabs(h);            /* as SciPy: the factor applies to the step taken */
            memcpy(K[0], s->f, sizeof(double) * NY);
            for (int st = 1; st < STAGES && !bad; st++) {
                for (int i = 0; i < NY; i++) {
                    double v = 0.0;
                    for (int r = 0; r < st; r++) v += K[r][i] * DOP_A[st * STAGES + r];
                    yt[i] = s->y[i] + h * v;
                }
                bad = rhs(c, w, s->t + DOP_C[st] * h, yt, K[st]);
                near |= c->near;
            }
            if (!bad) {
                for (int i = 0; i < NY; i++) {
                    double v = 0.0;
                    for (int r = 0; r < STAGES; r++) v += K[r][i] * DOP_B[r];
                    yn[i] = s->y[i] + h * v;
                }
                bad = rhs(c, w, t_new, yn, K[STAGES]);
                near |= c->near;
            }
            if (!bad) {     /* DOP853's error estimate, blending its 5th- and 3rd-order embedded pairs */
                double e5 = 0.0, e3 = 0.0;
                for (int i = 0; i < NY; i++) {
                    scale[i] = s->atol + fmax(fabs(s->y[i]), fabs(yn[i])) * s->rtol;
                    double a5 = 0.0, a3 = 0.0;
                    for (int r = 0; r <= STAGES; r++) { a5 += K[r][i] * DOP_E5[r]; a3 += K[r][i] * DOP_E3[r]; }
                    e5 += (a5 / scale[i]) * (a5 / scale[i]);
                    e3 += (a3 / scale[i]) * (a3 / scale[i]);
                }
                err = (e5 == 0.0 && e3 == 0.0) ? 0.0 : fabs(h) * e5 / sqrt((e5 + 0.01 * e3) * NY);
            }
            if (!bad && near && nudges < LD_NUDGES) {
                /* a stage within a hair of a singular position: the same step a tenth shorter
                 * moves every stage away from it (the error estimate would not see the noise) */
                nudges++;
                h_abs *= 0.9;
                continue;
            }
            if (!bad && err < 1.0) {    /* (a non-finite state has a NaN error and is rejected) */
                double factor = err == 0.0 ? 10.0 : fmin(10.0, 0.9 * pow(err, -1.0 / 8.0));
                if (rejected) factor = fmin(1.0, factor);
                s->h_abs = h_abs * factor;
                s->t = t_new;
                break;
            }
            h_abs *= (bad || !isfinite(err)) ? 0.2 : fmax(0.2, 0.9 * pow(err, -1.0 / 8.0));
            rejected = 1;
        }
        /* accepted: the last evaluation is the new state (FSAL), and Newton's new reference */
        memcpy(s->y, yn, sizeof(double) * NY);
        memcpy(s->f, K[STAGES], sizeof(double) * NY);
        new_rates(c, w, s->t);
        c->t_ref = s->t;
        memcpy(c->q_ref, c->q, sizeof c->q);
        memcpy(c->qd_ref, c->qd, sizeof c->qd);
        if (!s->t_eval) record(c, s, s->t);
        else if (s->i_eval < s->n_eval && s->t >= s->t_eval[s->i_eval]) { record(c, s, s->t); s->i_eval++; }
        const double gq = coordinate_growth(c, w, s->t);     /* at the end too: Newton's slope */
        if (s->t < s->t_end) {                                /* for a run that goes on from it */
            s->growth = gq > c->growth ? gq : c->growth;
            if (s->growth > s->limit) return LD_CONDITION;
            if (paused(c, s, nfev0, cpu0, &last_read)) return LD_PAUSE;
        }
    }
    return LD_OK;
}

/* Step from s->t towards s->t_end.  Returns LD_OK at the end, LD_CONDITION when the proxy of an
 * accepted state exceeds s->limit, LD_FULL when the output buffer is full, LD_PAUSE when the call
 * has run s->pause evaluations or s->pause_cpu seconds (so Python can take a Ctrl-C), LD_BUDGET
 * when the context has spent s->max_nfev evaluations, LD_FAILED when the step size falls below
 * its minimum, LD_SINGULAR/LD_NEWTON when an accepted state cannot be completed.  The state is
 * always an accepted one on return, so the caller may go on from it: a run paused and resumed
 * takes the same steps as one that is not. */
int ld_simulate(const double *p, ld_rhs_t *c, ld_sim_t *s)
{
    WITH_WORK(ld_sim_work_t, w, (w->d.p = w->x.p = w->law.p = p, w->d.law = w->x.law = &w->law), simulate(c, s, w));
}

/* max_i |f_i(q, t)| over N samples (q N x LD_N): the constraint residual of a simulation's
 * output (NaN where one is NaN), at the price of its Φ alone */
double ld_residual(const double *p, int N, const double *t, const double *q)
{
    double f[SZ(LD_MH)] = {0}, most = 0.0, tr[2 * LD_N];
    for (int s = 0; s < N; s++) {
        ld_trig(q + s * LD_N, tr);
        ld_position_f(tr, q + s * LD_N, t[s], p, f);
        for (int i = 0; i < LD_MH; i++) {
            const double a = fabs(f[i]);
            if (a != a) return a;
            if (a > most) most = a;
        }
    }
    return most;
}

/* the samples the batched drivers take at a time here (LD_W where the lanes are built, the
 * processor has AVX2 and $LOOPDYN_LANES is not 0, else 1): for the tests, which hold the lanes to
 * the one-sample code */
int ld_lanes(void)
{
#ifdef LD_LANES
    return lanes_available() ? LD_W : 1;
#else
    return 1;
#endif
}

int ld_sizes(int *out)
{
    out[0] = LD_N; out[1] = LD_M; out[2] = LD_MH; out[3] = LD_K;
    out[4] = (int)sizeof(ld_rhs_t); out[5] = (int)sizeof(ld_sim_t);
    return 0;
}

/* --- one state with the caller's work arrays, kept between calls: the one-evaluation entry from
 * Python (call.c), which spares the per-call allocation of the drivers.  Each entry has arrays of
 * its own, ld_work_size(0) bytes for the forward dynamics and ld_work_size(1) for the inverse,
 * zeroed once (the sparse path's groups write only their matrices' nonzeros, as with LD_ALLOC) */
size_t ld_work_size(int inverse)
{
    return inverse ? sizeof(ld_id_work_t) : sizeof(ld_work_t);
}

int ld_forward_dynamics_1(void *work, const double *p, double t, const double *q, const double *u, const double *tau,
                          const int *ind_u, const int *dep_u, double *qd, double *ud)
{
    ld_work_t *w = work;
    int bad;
    w->p = p;
    return forward_dynamics(w, NULL, 1, &t, q, u, tau, ind_u, dep_u, qd, ud, &bad);
}

/* tau: SZ(LD_K) values; cond: the 1-norm condition of BᵀQ */
int ld_inverse_dynamics_1(void *work, const double *p, double t, const double *q, const double *u, const double *ud,
                          const int *ind_u, const int *dep_u, double growth_limit, double cond_limit, double *tau,
                          double *cond)
{
    ld_id_work_t *w = work;
    double growth, sign;
    int bad;
    w->p = p;
    return inverse_dynamics(w, 1, &t, q, u, ud, ind_u, dep_u, growth_limit, cond_limit, tau, cond, &growth, &sign, &bad);
}
#endif
