/* The simplified shaker (spec shaker.md sections 2-6) as a hand-written ODE solved by
 * SUNDIALS CVODE (BDF, Newton, dense direct linear solver, analytic Jacobian; `--dq`
 * switches to CVODE's difference-quotient Jacobian). A line-by-line transcription of
 * crates/powerbond/benches/common/shaker_ode.rs (the reference that
 * crates/powerbond/tests/shaker_reference.rs checks the bond-graph model against).
 *
 * usage: shaker_cvode step|sine T_END REPS [--dq]
 *
 * Integrates from 0 to T_END with rtol 1e-6, atol 1e-9 (the shaker files' tolerances),
 * output every 1 ms by CVODE's interpolation (CV_NORMAL), REPS times in this process; the
 * reported time is the median (process CPU time; the wall-clock median is printed too)
 * over the repetitions of one whole solve (create, solve,
 * store the states at each output instant, free), so process start and library loading
 * are excluded. Prints `key value` lines: median_seconds, the solver statistics and the
 * final state, which the benchmark compares with powerbond's.
 *
 * Built by bench/setup.sh: gcc -O2 shaker_cvode.c -lsundials_cvode -lsundials_nvecserial
 *   -lsundials_sunmatrixdense -lsundials_sunlinsoldense -lm
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

enum { I_ = 0, XV, XVD, PA, PB, X, V, ZE, INT, N };

typedef struct {
    double beta, mu, p_vap;
    double q_n, dp_n, rho_v, dp_lam, r_c, l_c, i_rated, zeta_v, omega_v;
    double d_p, d_r, l_barrel, l_piston, v_a0, v_b0, c_r, m_p, m_l, b, k_stop, c_stop,
        p_knee, s_min;
    double p_crack, k_rv;
    double k_p, k_i, k_d, t_f, k_v, k_a;
    double p_s, p_t;
    double r_base, r_step, t_step, r_amp, f_ref;
    /* derived */
    double a_a, a_b, stroke, mass, g_leak, k_vpl, k_vrl;
} Params;

static void params_init(Params *p, int sine) {
    double rho = 867.0, nu = 27e-6;
    p->beta = 1.5e9; p->mu = rho * nu; p->p_vap = -1e5;
    p->q_n = 38e-3 / 60.0; p->dp_n = 7e6; p->rho_v = 1.0; p->dp_lam = 1e4;
    p->r_c = 40.0; p->l_c = 0.05; p->i_rated = 0.030; p->zeta_v = 0.48; p->omega_v = 205.6;
    p->d_p = 2.5 * 0.0254; p->d_r = 1.75 * 0.0254; p->l_barrel = 0.3; p->l_piston = 0.01;
    p->v_a0 = 2e-5; p->v_b0 = 2e-5; p->c_r = 10e-6; p->m_p = 2.5; p->m_l = 500.0;
    p->b = 2000.0; p->k_stop = 1e9; p->c_stop = 1e6; p->p_knee = 1e5; p->s_min = 1e-3;
    p->p_crack = 24e6; p->k_rv = 1e-9;
    p->k_p = 40.0; p->k_i = 0.0; p->k_d = 0.0; p->t_f = 0.002; p->k_v = 2.5; p->k_a = 0.0;
    p->p_s = 21e6; p->p_t = 0.0;
    p->r_base = 0.15; p->t_step = 0.0; p->f_ref = 1.0;
    p->r_step = sine ? 0.0 : 0.05;
    p->r_amp = sine ? 0.02 : 0.0;
    p->a_a = M_PI / 4.0 * p->d_p * p->d_p;
    p->a_b = p->a_a - M_PI / 4.0 * p->d_r * p->d_r;
    p->stroke = p->l_barrel - p->l_piston;
    p->mass = p->m_p + p->m_l;
    p->g_leak = M_PI * p->d_p * pow(p->c_r, 3) / (12.0 * p->mu * p->l_piston);
    p->k_vpl = p->q_n / sqrt(p->dp_n) * sqrt(1.0 + p->rho_v * p->rho_v);
    p->k_vrl = p->k_vpl / p->rho_v;
}

static double clampd(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

static double sroot(const Params *p, double dp) {
    return dp / pow(dp * dp + p->dp_lam * p->dp_lam, 0.25);
}
static double sroot_d(const Params *p, double dp) {
    double l2 = p->dp_lam * p->dp_lam;
    return (0.5 * dp * dp + l2) / pow(dp * dp + l2, 1.25);
}
static double beta_e(const Params *p, double pr) {
    double s = fmax(pr - p->p_vap, p->s_min);
    return p->beta * s / (s + p->p_knee);
}
static double beta_e_d(const Params *p, double pr) {
    double s = pr - p->p_vap;
    return s > p->s_min ? p->beta * p->p_knee / ((s + p->p_knee) * (s + p->p_knee)) : 0.0;
}
static double relief(const Params *p, double pr) {
    return p->k_rv * fmax(pr - p->p_t - p->p_crack, 0.0);
}

/* u_raw and e at (t, s); the reference and its derivatives */
static void control(const Params *p, double t, const double *s, double *u_raw, double *e) {
    double w = 2.0 * M_PI * p->f_ref;
    double h = t >= p->t_step ? 1.0 : 0.0;
    double r = p->r_base + p->r_step * h + p->r_amp * sin(w * t);
    double r_dot = p->r_amp * w * cos(w * t);
    double r_ddot = -p->r_amp * w * w * sin(w * t);
    *e = r - s[X];
    double e_dot_f = (*e - s[ZE]) / p->t_f;
    *u_raw = p->k_p * *e + p->k_i * s[INT] + p->k_d * e_dot_f + p->k_v * r_dot + p->k_a * r_ddot;
}

static void valve(const Params *p, double x_v, double p_a, double p_b, double *q_a, double *q_b) {
    double y = clampd(x_v, -1.0, 1.0);
    if (y >= 0.0) {
        *q_a = p->k_vpl * y * sroot(p, p->p_s - p_a);
        *q_b = -p->k_vrl * y * sroot(p, p_b - p->p_t);
    } else {
        *q_a = -p->k_vrl * (-y) * sroot(p, p_a - p->p_t);
        *q_b = p->k_vpl * (-y) * sroot(p, p->p_s - p_b);
    }
}

static void rhs(const Params *p, double t, const double *s, double *d) {
    double u_raw, e;
    control(p, t, s, &u_raw, &e);
    double u = clampd(u_raw, -1.0, 1.0);
    d[I_] = (u * p->r_c * p->i_rated - p->r_c * s[I_]) / p->l_c;
    double w = p->omega_v;
    d[XV] = s[XVD];
    d[XVD] = w * w * (s[I_] / p->i_rated - s[XV]) - 2.0 * p->zeta_v * w * s[XVD];
    double p_a = s[PA], p_b = s[PB], x = s[X], v = s[V], q_a, q_b;
    valve(p, s[XV], p_a, p_b, &q_a, &q_b);
    double q_leak = p->g_leak * (p_a - p_b);
    double v_a = fmax(p->v_a0 + p->a_a * x, 0.01 * p->v_a0);
    double v_b = fmax(p->v_b0 + p->a_b * (p->stroke - x), 0.01 * p->v_b0);
    d[PA] = beta_e(p, p_a) / v_a * (q_a - p->a_a * v - q_leak - relief(p, p_a));
    d[PB] = beta_e(p, p_b) / v_b * (q_b + p->a_b * v + q_leak - relief(p, p_b));
    int outside = x < 0.0 || x > p->stroke;
    double f_stop = -p->k_stop * (fmax(x - p->stroke, 0.0) + fmin(x, 0.0)) - (outside ? p->c_stop * v : 0.0);
    d[X] = v;
    d[V] = (p_a * p->a_a - p_b * p->a_b - p->b * v + f_stop) / p->mass;
    d[ZE] = (e - s[ZE]) / p->t_f;
    d[INT] = u_raw > 1.0 ? fmin(e, 0.0) : (u_raw < -1.0 ? fmax(e, 0.0) : e);
}

/* j[r][c] = d f_r / d s_c */
static void jacobian(const Params *p, double t, const double *s, double j[N][N]) {
    memset(j, 0, sizeof(double) * N * N);
    double u_raw, e;
    control(p, t, s, &u_raw, &e);
    if (u_raw >= -1.0 && u_raw <= 1.0) {
        double c = p->r_c * p->i_rated / p->l_c;
        j[I_][X] = -c * (p->k_p + p->k_d / p->t_f);
        j[I_][ZE] = -c * p->k_d / p->t_f;
        j[I_][INT] = c * p->k_i;
    }
    j[I_][I_] = -p->r_c / p->l_c;
    j[XV][XVD] = 1.0;
    double w = p->omega_v;
    j[XVD][I_] = w * w / p->i_rated;
    j[XVD][XV] = -w * w;
    j[XVD][XVD] = -2.0 * p->zeta_v * w;

    double p_a = s[PA], p_b = s[PB], x = s[X], v = s[V];
    double y = clampd(s[XV], -1.0, 1.0);
    double dy = (s[XV] >= -1.0 && s[XV] <= 1.0) ? 1.0 : 0.0;
    double kpl = p->k_vpl, krl = p->k_vrl, q_a, qa_pa, qa_y, q_b, qb_pb, qb_y;
    if (y >= 0.0) {
        q_a = kpl * y * sroot(p, p->p_s - p_a);
        qa_pa = -kpl * y * sroot_d(p, p->p_s - p_a);
        qa_y = kpl * sroot(p, p->p_s - p_a);
        q_b = -krl * y * sroot(p, p_b - p->p_t);
        qb_pb = -krl * y * sroot_d(p, p_b - p->p_t);
        qb_y = -krl * sroot(p, p_b - p->p_t);
    } else {
        q_a = krl * y * sroot(p, p_a - p->p_t);
        qa_pa = krl * y * sroot_d(p, p_a - p->p_t);
        qa_y = krl * sroot(p, p_a - p->p_t);
        q_b = -kpl * y * sroot(p, p->p_s - p_b);
        qb_pb = kpl * y * sroot_d(p, p->p_s - p_b);
        qb_y = -kpl * sroot(p, p->p_s - p_b);
    }
    double gl = p->g_leak, q_leak = gl * (p_a - p_b);
    double rv_a = p_a - p->p_t - p->p_crack > 0.0 ? p->k_rv : 0.0;
    double rv_b = p_b - p->p_t - p->p_crack > 0.0 ? p->k_rv : 0.0;
    double va_raw = p->v_a0 + p->a_a * x, vb_raw = p->v_b0 + p->a_b * (p->stroke - x);
    double v_a = fmax(va_raw, 0.01 * p->v_a0), v_b = fmax(vb_raw, 0.01 * p->v_b0);
    double dva = va_raw > 0.01 * p->v_a0 ? p->a_a : 0.0;
    double dvb = vb_raw > 0.01 * p->v_b0 ? -p->a_b : 0.0;
    double be_a = beta_e(p, p_a), be_b = beta_e(p, p_b);
    double g = q_a - p->a_a * v - q_leak - relief(p, p_a);
    double h = q_b + p->a_b * v + q_leak - relief(p, p_b);
    j[PA][PA] = beta_e_d(p, p_a) / v_a * g + be_a / v_a * (qa_pa - gl - rv_a);
    j[PA][PB] = be_a / v_a * gl;
    j[PA][XV] = be_a / v_a * qa_y * dy;
    j[PA][V] = -be_a / v_a * p->a_a;
    j[PA][X] = -be_a * g / (v_a * v_a) * dva;
    j[PB][PB] = beta_e_d(p, p_b) / v_b * h + be_b / v_b * (qb_pb - gl - rv_b);
    j[PB][PA] = be_b / v_b * gl;
    j[PB][XV] = be_b / v_b * qb_y * dy;
    j[PB][V] = be_b / v_b * p->a_b;
    j[PB][X] = -be_b * h / (v_b * v_b) * dvb;

    j[X][V] = 1.0;
    int outside = x < 0.0 || x > p->stroke;
    j[V][PA] = p->a_a / p->mass;
    j[V][PB] = -p->a_b / p->mass;
    j[V][V] = -(p->b + (outside ? p->c_stop : 0.0)) / p->mass;
    j[V][X] = outside ? -p->k_stop / p->mass : 0.0;
    j[ZE][X] = -1.0 / p->t_f;
    j[ZE][ZE] = -1.0 / p->t_f;
    int passes = u_raw > 1.0 ? e < 0.0 : (u_raw < -1.0 ? e > 0.0 : 1);
    j[INT][X] = passes ? -1.0 : 0.0;
}

static int f_cv(sunrealtype t, N_Vector y, N_Vector ydot, void *ud) {
    rhs((const Params *)ud, t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
    return 0;
}

static int jac_cv(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *ud, N_Vector t1,
                  N_Vector t2, N_Vector t3) {
    (void)fy; (void)t1; (void)t2; (void)t3;
    double j[N][N];
    jacobian((const Params *)ud, t, N_VGetArrayPointer(y), j);
    for (int r = 0; r < N; r++)
        for (int c = 0; c < N; c++) SM_ELEMENT_D(J, r, c) = j[r][c];
    return 0;
}

static void initial(const Params *p, double *s) {
    for (int k = 0; k < N; k++) s[k] = 0.0;
    s[X] = 0.15;
    s[PA] = p->p_s * p->a_b / (p->a_a + p->a_b);
    s[PB] = p->p_s * p->a_a / (p->a_a + p->a_b);
}

typedef struct {
    long steps, rhs, rhs_ls, jac, setups, etf, ncf;
    double final[N];
} Run;

/* process CPU time, as the benchmark measures powerbond (wall: CLOCK_MONOTONIC) */
static double now_clock(clockid_t id) {
    struct timespec ts;
    clock_gettime(id, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

#define CHECK(call)                                                     \
    do {                                                                \
        int flag_ = (call);                                             \
        if (flag_ < 0) {                                                \
            fprintf(stderr, "%s failed with flag %d\n", #call, flag_); \
            exit(3);                                                    \
        }                                                               \
    } while (0)

static void solve_once(Params *p, double t_end, int dq, double *store, long n_out, Run *run) {
    SUNContext ctx;
    CHECK(SUNContext_Create(NULL, &ctx));
    N_Vector y = N_VNew_Serial(N, ctx);
    initial(p, N_VGetArrayPointer(y));
    void *mem = CVodeCreate(CV_BDF, ctx);
    CHECK(CVodeInit(mem, f_cv, 0.0, y));
    CHECK(CVodeSStolerances(mem, 1e-6, 1e-9));
    CHECK(CVodeSetUserData(mem, p));
    CHECK(CVodeSetMaxNumSteps(mem, 10000000));
    SUNMatrix A = SUNDenseMatrix(N, N, ctx);
    SUNLinearSolver LS = SUNLinSol_Dense(y, A, ctx);
    CHECK(CVodeSetLinearSolver(mem, LS, A));
    if (!dq) CHECK(CVodeSetJacFn(mem, jac_cv));
    double *y0 = N_VGetArrayPointer(y);
    memcpy(store, y0, sizeof(double) * N);
    double t = 0.0;
    for (long k = 1; k < n_out; k++) {
        double tout = k == n_out - 1 ? t_end : k * 1e-3;
        CHECK(CVode(mem, tout, y, &t, CV_NORMAL));
        memcpy(store + k * N, N_VGetArrayPointer(y), sizeof(double) * N);
    }
    CHECK(CVodeGetNumSteps(mem, &run->steps));
    CHECK(CVodeGetNumRhsEvals(mem, &run->rhs));
    CHECK(CVodeGetNumLinRhsEvals(mem, &run->rhs_ls));
    CHECK(CVodeGetNumJacEvals(mem, &run->jac));
    CHECK(CVodeGetNumLinSolvSetups(mem, &run->setups));
    CHECK(CVodeGetNumErrTestFails(mem, &run->etf));
    CHECK(CVodeGetNumNonlinSolvConvFails(mem, &run->ncf));
    memcpy(run->final, N_VGetArrayPointer(y), sizeof(double) * N);
    N_VDestroy(y);
    CVodeFree(&mem);
    SUNLinSolFree(LS);
    SUNMatDestroy(A);
    SUNContext_Free(&ctx);
}

static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv) {
    if (argc < 4) {
        fprintf(stderr, "usage: %s step|sine T_END REPS [--dq]\n", argv[0]);
        return 2;
    }
    int sine;
    if (strcmp(argv[1], "step") == 0) sine = 0;
    else if (strcmp(argv[1], "sine") == 0) sine = 1;
    else {
        fprintf(stderr, "unknown scenario '%s' (step or sine)\n", argv[1]);
        return 2;
    }
    double t_end = atof(argv[2]);
    int reps = atoi(argv[3]);
    int dq = argc > 4 && strcmp(argv[4], "--dq") == 0;
    if (!(t_end > 0.0) || reps < 1) {
        fprintf(stderr, "T_END must be > 0 and REPS >= 1\n");
        return 2;
    }
    Params p;
    params_init(&p, sine);
    long n_out = (long)floor(t_end / 1e-3 + 0.5) + 1;
    double *store = malloc(sizeof(double) * N * n_out);
    double *times = malloc(sizeof(double) * reps);
    double *walls = malloc(sizeof(double) * reps);
    if (!store || !times || !walls) return 1;
    Run run;
    for (int r = 0; r < reps; r++) {
        double c0 = now_clock(CLOCK_PROCESS_CPUTIME_ID), w0 = now_clock(CLOCK_MONOTONIC);
        solve_once(&p, t_end, dq, store, n_out, &run);
        times[r] = now_clock(CLOCK_PROCESS_CPUTIME_ID) - c0;
        walls[r] = now_clock(CLOCK_MONOTONIC) - w0;
    }
    qsort(times, reps, sizeof(double), cmp);
    qsort(walls, reps, sizeof(double), cmp);
    printf("scenario %s\n", argv[1]);
    printf("jacobian %s\n", dq ? "difference-quotient" : "analytic");
    printf("linear_solver dense\n");
    printf("reps %d\n", reps);
    printf("median_seconds %.9g\n", times[reps / 2]);
    printf("clock process-cpu\n");
    printf("min_seconds %.9g\n", times[0]);
    printf("median_wall_seconds %.9g\n", walls[reps / 2]);
    printf("steps %ld\n", run.steps);
    printf("rhs_evals %ld\n", run.rhs + run.rhs_ls);
    printf("jac_evals %ld\n", run.jac);
    printf("lu_setups %ld\n", run.setups);
    printf("error_test_fails %ld\n", run.etf);
    printf("newton_conv_fails %ld\n", run.ncf);
    printf("outputs %ld\n", n_out);
    printf("final_x %.17g\n", run.final[X]);
    printf("final_v %.17g\n", run.final[V]);
    printf("final_pA %.17g\n", run.final[PA]);
    printf("final_pB %.17g\n", run.final[PB]);
    printf("final_xv %.17g\n", run.final[XV]);
    free(store);
    free(times);
    free(walls);
    return 0;
}
