/* loopdyn native runtime: coordinate partitioning, eq. (20), eq. (19) and DOP853.
 *
 * The generated source is: this header; then twice, once in double and once in long double,
 * the generated groups (ld_position, ld_trig, ld_velocity, ld_bias, ld_dynamics; the position,
 * velocity and dynamics groups read the sines and cosines of q from ld_trig's table) and the numeric chain
 * (chain.c); then the DOP853 tables (DOP_A, DOP_B, DOP_C, DOP_E3, DOP_E5, taken from SciPy when
 * the source is generated, so this integrator and the reference path step alike) and the
 * drivers (runtime.c).  All matrices are row-major; index arrays name the independent ("ind")
 * and dependent ("dep") columns.  Every function returns 0 on success and a positive code
 * otherwise (see LD_* below).  On the sparse path (LD_SPARSE) a group writes only its matrices'
 * nonzeros: whoever calls one passes outputs zeroed once and kept for that group alone.
 */
#define LD_P (LD_N - LD_M)          /* independent speeds */
#define LD_NQ (LD_N - LD_MH)        /* independent coordinates */
#define NY (LD_NQ + LD_P)           /* the integrated state [q_ind, u_ind] */
#define SZ(x) ((x) > 0 ? (x) : 1)   /* C has no zero-length arrays */

/* the small dense kernels, unrolled (GCC); the generated groups stay at the build's -O2, and
 * their long double copies, evaluated only near singular positions, are built unoptimised
 * (the N = 40 four-bar builds in 3.0 s instead of 5.6 s) */
#if defined(__GNUC__) && !defined(__clang__)
#define LD_KERNEL __attribute__((optimize("O3")))
#define LD_SELDOM __attribute__((optimize("O0")))
#else
#define LD_KERNEL
#define LD_SELDOM
#endif
/* the LU and its solves inlined where the double chain calls them, so each is compiled for its
 * caller's constant size (the 2RSS+PPaP's inverse dynamics 10 % faster, same numbers bit for
 * bit); not in the long double copy, which would only build slower */
#if defined(__GNUC__)
#define LD_HOT __attribute__((always_inline)) inline
#else
#define LD_HOT
#endif
/* what only inverse kinematics calls, in double: its long double copy is never called, and
 * -Wall would reject it in the exported library (loopdyn.io.export_c) */
#if defined(__GNUC__)
#define LD_MAYBE_UNUSED __attribute__((unused))
#else
#define LD_MAYBE_UNUSED
#endif

/* LD_W samples at a time in the lanes of a vector (GCC, AVX2; the sparse path; runtime.c): the
 * types here, where unit 1's dynamics groups in the lanes (codegen) see them too.  x86-64 only:
 * elsewhere scalar double arithmetic need not be the lanes' (x87) */
#if LD_SPARSE && LD_M && defined(LD_THREADS) && defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define LD_LANES 1
/* the ID's too (beyond p = 3 its condition takes the LU inverse; p = 0 has none) */
#define LD_ID_LANES (LD_K == LD_P && LD_P >= 1 && LD_P <= 3)
#define LD_W 4
#define LD_LANE_CODE __attribute__((target("avx2")))
/* aligned as a double: the work arrays come from calloc (16 bytes), the loads are unaligned ones */
typedef double ld_v __attribute__((vector_size(8 * LD_W), aligned(8)));
typedef long long ld_vm __attribute__((vector_size(8 * LD_W), aligned(8)));
#define V_ALL(x) ((ld_v){0} + (x))
#define V_SPLAT(x) ((ld_v){(x), (x), (x), (x)})        /* (V_ALL turns a -0 into +0) */
#define V_GATHER(arrays, at) ((ld_v){(arrays)[0][at], (arrays)[1][at], (arrays)[2][at], (arrays)[3][at]})
/* f lane by lane; x may be a constant (sqrt(2) inside an expression), which the product makes a
 * vector exactly */
#define V_MAP(f, x) ({ const ld_v x_ = (x) * V_SPLAT(1.0); (ld_v){f(x_[0]), f(x_[1]), f(x_[2]), f(x_[3])}; })
#endif

#define LD_NEWTON_AIM 1e-3         /* the integrator's Newton aims this far below its tolerance */
enum { LD_OK = 0, LD_FAILED = 1, LD_CONDITION = 2, LD_FULL = 3, LD_SINGULAR = 4, LD_NEWTON = 5, LD_PAUSE = 6,
       LD_BUDGET = 7, LD_MEMORY = 8 };
/* how the direct dynamics' inputs τ are found at each evaluation (ld_rhs_t.law; runtime.c: ld_inputs()) */
enum { LD_LAW_CONSTANT = 0, LD_LAW_TABLE = 1, LD_LAW_PD = 2, LD_LAW_COMPUTED_TORQUE = 3 };

/* The right-hand side of one partition for the direct dynamics. */
typedef struct {
    /* partition */
    int ind_q[SZ(LD_NQ)], dep_q[SZ(LD_MH)], ind_u[SZ(LD_P)], dep_u[SZ(LD_M)];
    double tau[SZ(LD_K)], tol;
    /* Newton's reference: the last accepted state, its q̇ and q̈ ≈ V u̇ (runtime.c: new_rates),
     * and q⃛ from q̈ of the accepted state before (rated: q̈ and q⃛ are there) */
    double t_ref, q_ref[LD_N], qd_ref[LD_N], qdd_ref[LD_N], qddd_ref[LD_N];
    /* and ∂q_dep/∂q_ind there (eliminate()'s X of ∂f/∂q, LD_MH x (LD_NQ + 1); sloped: it is there) */
    double slope_ref[SZ(LD_MH * (LD_NQ + 1))];
    /* the last evaluation, reused when its state is accepted (the FSAL stage) */
    double q[LD_N], u[LD_N], qd[LD_N], growth;
    /* the spread of Ĵ's row sizes at the partition's first evaluation (0: not yet), and whether
     * the last evaluation found it LD_NEAR times that (a singular position within a hair) */
    double shrink0;
    int near, rated, sloped;
    long nfev, nfev_x;               /* evaluations, and those repeated in long double */
    /* the input law: LD_LAW_CONSTANT τ = tau; LD_LAW_TABLE τ(t) the piecewise polynomial pp; the
     * feedbacks track pp as the reference of the coordinates act (input j drives act[j]), with the
     * gains kp [1/s²], kd [1/s] (computed torque) or in the inputs' units per m or rad (PD) */
    int law;
    int pp_n, pp_order;              /* intervals, and the polynomials' order */
    const double *pp_x, *pp_c;       /* breakpoints (pp_n + 1), coefficients (pp_n, pp_order + 1, LD_K), highest power first */
    int act[SZ(LD_K)], act_dep[SZ(LD_M)];   /* computed torque: act independent, act_dep the dependent speeds */
    double kp[SZ(LD_K)], kd[SZ(LD_K)];
} ld_rhs_t;

/* The inputs at one state (t, q, u), in double whatever the precision of the evaluation; w: the
 * law's work arrays (runtime.c). */
struct ld_law_work;
static int ld_inputs(const ld_rhs_t *c, struct ld_law_work *w, double t, const double *q, const double *u, double *tau);
