/*
 * One SLIP apex-to-apex stride integrated with DOP853, written the way
 * scipy.integrate._ivp.rk.DOP853 does it, as a native-code baseline for the
 * locomotor stride benchmark (bench/baselines.py builds and runs it).
 *
 * The algorithm follows the benchmark spec, which the numba engine of
 * locomotor follows too:
 *   - steps, error norm and step-size control of scipy's DOP853;
 *   - scipy's select_initial_step (order 7, t_bound = +inf) on entering
 *     every phase, with a fresh f (no FSAL reuse across an event);
 *   - in stance the step control's norms count the foot position as a
 *     fifth state, constant, as locomotor's SLIP carries it;
 *   - after every accepted step [t0, t1] the thresholds are sampled at
 *     theta = j/N_SAMPLES, j = 1..N_SAMPLES, on the cubic Hermite
 *     interpolant; a step that the event rule does not suspect is not
 *     scanned further; a suspect one is sampled again on the dense output,
 *     and the first subinterval with a (half-open) crossing is refined by
 *     scipy's brentq algorithm on g(dense(t)); the event state is
 *     dense(t*);
 *   - the event rule (CROSSING_RULE=1, as bench/baselines.py builds it for
 *     "the same algorithm") is locomotor's (locomotor/engine/crossing.py):
 *     the thresholds' rates at the samples, the cubic model of each
 *     sub-interval, a turn towards zero decided by the dense output there;
 *     with CROSSING_RULE=0 it is the sign test alone, which misses a
 *     crossing and its return between two samples (the engine's algorithm
 *     before its event guarantee).
 *
 * Sums run over the stages in increasing order, one state component at a
 * time, as a plain reading of the numpy expressions in rk.py does; products
 * with the zero entries of the tableau are skipped (they add exact zeros).
 *
 * The DOP853 coefficients are those of scipy's dop853_coefficients.py
 * (Hairer, Norsett & Wanner; BSD licence), with the same decimal literals,
 * so the doubles are identical.
 *
 * Build:  cc -O3 -march=native -DCROSSING_RULE=1 -o slip_dop853 slip_dop853.c -lm
 *         GCC fuses a*b + c into FMAs under -march=native, which moves the
 *         apex in the last bits (~1e-13, not the step count); add
 *         -ffp-contract=off for the spec's unfused arithmetic bit for bit.
 * Run:    ./slip_dop853 [repetitions [y0 vx0]]
 * Output: "key value ..." lines (see main).
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define N_STATES 4
#define N_STAGES 12           /* DOP853 stages; stage 12 is the FSAL f(t1, y1) */
#define N_STAGES_EXTENDED 16  /* + 3 extra stages for the dense output */
#define INTERPOLATOR_POWER 7
#define N_SAMPLES 4           /* threshold samples per accepted step */
#define N_THRESHOLDS 2        /* per phase: the phase's own event, then "fell" */
#ifndef CROSSING_RULE
#define CROSSING_RULE 0       /* 1: locomotor's crossing rule, not the sign test */
#endif

/* Fully unrolled kernel loops turn the tests for zero tableau entries into
 * compile-time constants, so the skipped products cost nothing (about 1.5x
 * faster than rolled loops with GCC 12). */
#define UNROLL _Pragma("GCC unroll 16")

/* ---- SLIP parameters of the benchmark --------------------------------- */
#define MASS 80.0
#define LEG_REST_LENGTH 1.0
#define LEG_STIFFNESS 20000.0
#define GRAVITY 9.81
#define TOUCHDOWN_ANGLE_DEG 68.0
#define PI 3.141592653589793238462643383279502884
#define RTOL 1e-10
#define ATOL 1e-10

/* ---- DOP853 step control (scipy rk.py) -------------------------------- */
#define SAFETY 0.9
#define MIN_FACTOR 0.2
#define MAX_FACTOR 10.0
#define ERROR_ESTIMATOR_ORDER 7
#define ERROR_EXPONENT (-1.0 / (ERROR_ESTIMATOR_ORDER + 1))

/* ---- event refinement (spec) ------------------------------------------ */
#define BRENT_XTOL_FACTOR 1e-12  /* xtol = 1e-12 * (1 + |t0|) */
#define BRENT_RTOL (4.0 * 2.220446049250313e-16)
#define BRENT_MAXITER 100

/* ---- DOP853 tableau (scipy dop853_coefficients.py) -------------------- */
/* The stage nodes C are not needed: the SLIP flows are autonomous. */
static const double A[N_STAGES_EXTENDED][N_STAGES_EXTENDED] = {
    [1] = {[0] = 5.26001519587677318785587544488e-2},
    [2] = {[0] = 1.97250569845378994544595329183e-2,
           [1] = 5.91751709536136983633785987549e-2},
    [3] = {[0] = 2.95875854768068491816892993775e-2,
           [2] = 8.87627564304205475450678981324e-2},
    [4] = {[0] = 2.41365134159266685502369798665e-1,
           [2] = -8.84549479328286085344864962717e-1,
           [3] = 9.24834003261792003115737966543e-1},
    [5] = {[0] = 3.7037037037037037037037037037e-2,
           [3] = 1.70828608729473871279604482173e-1,
           [4] = 1.25467687566822425016691814123e-1},
    [6] = {[0] = 3.7109375e-2,
           [3] = 1.70252211019544039314978060272e-1,
           [4] = 6.02165389804559606850219397283e-2,
           [5] = -1.7578125e-2},
    [7] = {[0] = 3.70920001185047927108779319836e-2,
           [3] = 1.70383925712239993810214054705e-1,
           [4] = 1.07262030446373284651809199168e-1,
           [5] = -1.53194377486244017527936158236e-2,
           [6] = 8.27378916381402288758473766002e-3},
    [8] = {[0] = 6.24110958716075717114429577812e-1,
           [3] = -3.36089262944694129406857109825,
           [4] = -8.68219346841726006818189891453e-1,
           [5] = 2.75920996994467083049415600797e1,
           [6] = 2.01540675504778934086186788979e1,
           [7] = -4.34898841810699588477366255144e1},
    [9] = {[0] = 4.77662536438264365890433908527e-1,
           [3] = -2.48811461997166764192642586468,
           [4] = -5.90290826836842996371446475743e-1,
           [5] = 2.12300514481811942347288949897e1,
           [6] = 1.52792336328824235832596922938e1,
           [7] = -3.32882109689848629194453265587e1,
           [8] = -2.03312017085086261358222928593e-2},
    [10] = {[0] = -9.3714243008598732571704021658e-1,
            [3] = 5.18637242884406370830023853209,
            [4] = 1.09143734899672957818500254654,
            [5] = -8.14978701074692612513997267357,
            [6] = -1.85200656599969598641566180701e1,
            [7] = 2.27394870993505042818970056734e1,
            [8] = 2.49360555267965238987089396762,
            [9] = -3.0467644718982195003823669022},
    [11] = {[0] = 2.27331014751653820792359768449,
            [3] = -1.05344954667372501984066689879e1,
            [4] = -2.00087205822486249909675718444,
            [5] = -1.79589318631187989172765950534e1,
            [6] = 2.79488845294199600508499808837e1,
            [7] = -2.85899827713502369474065508674,
            [8] = -8.87285693353062954433549289258,
            [9] = 1.23605671757943030647266201528e1,
            [10] = 6.43392746015763530355970484046e-1},
    /* row 12 is B, the weights of the 8th-order solution */
    [12] = {[0] = 5.42937341165687622380535766363e-2,
            [5] = 4.45031289275240888144113950566,
            [6] = 1.89151789931450038304281599044,
            [7] = -5.8012039600105847814672114227,
            [8] = 3.1116436695781989440891606237e-1,
            [9] = -1.52160949662516078556178806805e-1,
            [10] = 2.01365400804030348374776537501e-1,
            [11] = 4.47106157277725905176885569043e-2},
    [13] = {[0] = 5.61675022830479523392909219681e-2,
            [6] = 2.53500210216624811088794765333e-1,
            [7] = -2.46239037470802489917441475441e-1,
            [8] = -1.24191423263816360469010140626e-1,
            [9] = 1.5329179827876569731206322685e-1,
            [10] = 8.20105229563468988491666602057e-3,
            [11] = 7.56789766054569976138603589584e-3,
            [12] = -8.298e-3},
    [14] = {[0] = 3.18346481635021405060768473261e-2,
            [5] = 2.83009096723667755288322961402e-2,
            [6] = 5.35419883074385676223797384372e-2,
            [7] = -5.49237485713909884646569340306e-2,
            [10] = -1.08347328697249322858509316994e-4,
            [11] = 3.82571090835658412954920192323e-4,
            [12] = -3.40465008687404560802977114492e-4,
            [13] = 1.41312443674632500278074618366e-1},
    [15] = {[0] = -4.28896301583791923408573538692e-1,
            [5] = -4.69762141536116384314449447206,
            [6] = 7.68342119606259904184240953878,
            [7] = 4.06898981839711007970213554331,
            [8] = 3.56727187455281109270669543021e-1,
            [12] = -1.39902416515901462129418009734e-3,
            [13] = 2.9475147891527723389556272149,
            [14] = -9.15095847217987001081870187138},
};
#define B (A[N_STAGES])

/* E3 = B - (3rd-order weights), as scipy builds it: same subtractions. */
static const double E3[N_STAGES + 1] = {
    5.42937341165687622380535766363e-2 - 0.244094488188976377952755905512,
    0.0, 0.0, 0.0, 0.0,
    4.45031289275240888144113950566,
    1.89151789931450038304281599044,
    -5.8012039600105847814672114227,
    3.1116436695781989440891606237e-1 - 0.733846688281611857341361741547,
    -1.52160949662516078556178806805e-1,
    2.01365400804030348374776537501e-1,
    4.47106157277725905176885569043e-2 - 0.220588235294117647058823529412e-1,
    0.0};

static const double E5[N_STAGES + 1] = {
    0.1312004499419488073250102996e-1,
    0.0, 0.0, 0.0, 0.0,
    -0.1225156446376204440720569753e+1,
    -0.4957589496572501915214079952,
    0.1664377182454986536961530415e+1,
    -0.3503288487499736816886487290,
    0.3341791187130174790297318841,
    0.8192320648511571246570742613e-1,
    -0.2235530786388629525884427845e-1,
    0.0};

/* Rows 3..6 of the dense-output polynomial; rows 0..2 come from y, f. */
static const double D[INTERPOLATOR_POWER - 3][N_STAGES_EXTENDED] = {
    {[0] = -0.84289382761090128651353491142e+1,
     [5] = 0.56671495351937776962531783590,
     [6] = -0.30689499459498916912797304727e+1,
     [7] = 0.23846676565120698287728149680e+1,
     [8] = 0.21170345824450282767155149946e+1,
     [9] = -0.87139158377797299206789907490,
     [10] = 0.22404374302607882758541771650e+1,
     [11] = 0.63157877876946881815570249290,
     [12] = -0.88990336451333310820698117400e-1,
     [13] = 0.18148505520854727256656404962e+2,
     [14] = -0.91946323924783554000451984436e+1,
     [15] = -0.44360363875948939664310572000e+1},
    {[0] = 0.10427508642579134603413151009e+2,
     [5] = 0.24228349177525818288430175319e+3,
     [6] = 0.16520045171727028198505394887e+3,
     [7] = -0.37454675472269020279518312152e+3,
     [8] = -0.22113666853125306036270938578e+2,
     [9] = 0.77334326684722638389603898808e+1,
     [10] = -0.30674084731089398182061213626e+2,
     [11] = -0.93321305264302278729567221706e+1,
     [12] = 0.15697238121770843886131091075e+2,
     [13] = -0.31139403219565177677282850411e+2,
     [14] = -0.93529243588444783865713862664e+1,
     [15] = 0.35816841486394083752465898540e+2},
    {[0] = 0.19985053242002433820987653617e+2,
     [5] = -0.38703730874935176555105901742e+3,
     [6] = -0.18917813819516756882830838328e+3,
     [7] = 0.52780815920542364900561016686e+3,
     [8] = -0.11573902539959630126141871134e+2,
     [9] = 0.68812326946963000169666922661e+1,
     [10] = -0.10006050966910838403183860980e+1,
     [11] = 0.77771377980534432092869265740,
     [12] = -0.27782057523535084065932004339e+1,
     [13] = -0.60196695231264120758267380846e+2,
     [14] = 0.84320405506677161018159903784e+2,
     [15] = 0.11992291136182789328035130030e+2},
    {[0] = -0.25693933462703749003312586129e+2,
     [5] = -0.15418974869023643374053993627e+3,
     [6] = -0.23152937917604549567536039109e+3,
     [7] = 0.35763911791061412378285349910e+3,
     [8] = 0.93405324183624310003907691704e+2,
     [9] = -0.37458323136451633156875139351e+2,
     [10] = 0.10409964950896230045147246184e+3,
     [11] = 0.29840293426660503123344363579e+2,
     [12] = -0.43533456590011143754432175058e+2,
     [13] = 0.96324553959188282948394950600e+2,
     [14] = -0.39177261675615439165231486172e+2,
     [15] = -0.14972683625798562581422125276e+3},
};

/* ---- the SLIP model ---------------------------------------------------- */
enum phase { DESCENT, STANCE, ASCENT };
enum { STATE_X, STATE_Y, STATE_VX, STATE_VY };

typedef struct {
    double foot_x;          /* foot position on the ground during stance */
    double sin_touchdown;   /* sin/cos of the touchdown angle, computed once */
    double cos_touchdown;
} slip_context;

static void slip_rhs(enum phase phase, const slip_context *ctx,
                     const double *s, double *ds)
{
    ds[STATE_X] = s[STATE_VX];
    ds[STATE_Y] = s[STATE_VY];
    if (phase == STANCE) {
        double dx = s[STATE_X] - ctx->foot_x;
        double leg_length = sqrt(dx * dx + s[STATE_Y] * s[STATE_Y]);
        double spring_force = LEG_STIFFNESS * (LEG_REST_LENGTH - leg_length);
        ds[STATE_VX] = spring_force / MASS * dx / leg_length;
        ds[STATE_VY] = spring_force / MASS * s[STATE_Y] / leg_length - GRAVITY;
    } else {
        ds[STATE_VX] = 0.0;
        ds[STATE_VY] = -GRAVITY;
    }
}

/* Threshold 0 is the phase's own event, threshold 1 the terminal "fell"
 * (the body reaches the ground); both have their crossing direction here. */
static const int threshold_direction[3][N_THRESHOLDS] = {
    [DESCENT] = {-1, -1},  /* touchdown, fell */
    [STANCE] = {+1, -1},   /* liftoff, fell */
    [ASCENT] = {-1, -1},   /* apex, fell */
};

static double slip_threshold(enum phase phase, int which,
                             const slip_context *ctx, const double *s)
{
    if (which == 1)
        return s[STATE_Y];
    switch (phase) {
    case DESCENT:
        return s[STATE_Y] - LEG_REST_LENGTH * ctx->sin_touchdown;
    case STANCE: {
        double dx = s[STATE_X] - ctx->foot_x;
        return sqrt(dx * dx + s[STATE_Y] * s[STATE_Y]) - LEG_REST_LENGTH;
    }
    default:
        return s[STATE_VY];
    }
}

/* ---- DOP853 (scipy rk.py) ---------------------------------------------- */

/* locomotor's SLIP carries the foot position as a fifth state of stance
 * (constant, rate zero), so the step control's RMS norms count five
 * components there: the foot adds its own term to the initial step's
 * norm of y and zeros to the others. */
static int norm_size(enum phase phase)
{
    return phase == STANCE ? N_STATES + 1 : N_STATES;
}

/* scipy common.norm: RMS norm of v (N_STATES components) and of the
 * components whose squares sum to extra_sq, n in all */
static double rms_norm(const double *v, double extra_sq, int n)
{
    double sum = 0.0;
    for (int i = 0; i < N_STATES; i++)
        sum += v[i] * v[i];
    return sqrt(sum + extra_sq) / sqrt((double)n);
}

/* scipy common.select_initial_step with t_bound = +inf, max_step = inf,
 * direction = +1, order = 7. */
static double select_initial_step(enum phase phase, const slip_context *ctx,
                                  const double *y0, const double *f0)
{
    double scale[N_STATES], tmp[N_STATES], y1[N_STATES], f1[N_STATES];
    for (int i = 0; i < N_STATES; i++)
        scale[i] = ATOL + fabs(y0[i]) * RTOL;
    for (int i = 0; i < N_STATES; i++)
        tmp[i] = y0[i] / scale[i];
    int n = norm_size(phase);
    double foot_sq = 0.0;
    if (phase == STANCE) {
        double foot = ctx->foot_x / (ATOL + fabs(ctx->foot_x) * RTOL);
        foot_sq = foot * foot;
    }
    double d0 = rms_norm(tmp, foot_sq, n);
    for (int i = 0; i < N_STATES; i++)
        tmp[i] = f0[i] / scale[i];
    double d1 = rms_norm(tmp, 0.0, n);
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    /* h0 = min(h0, interval_length) is a no-op for an infinite interval */
    for (int i = 0; i < N_STATES; i++)
        y1[i] = y0[i] + h0 * f0[i];
    slip_rhs(phase, ctx, y1, f1);
    for (int i = 0; i < N_STATES; i++)
        tmp[i] = (f1[i] - f0[i]) / scale[i];
    double d2 = rms_norm(tmp, 0.0, n) / h0;
    double h1;
    if (d1 <= 1e-15 && d2 <= 1e-15)
        h1 = fmax(1e-6, h0 * 1e-3);
    else
        h1 = pow(0.01 / fmax(d1, d2), 1.0 / (ERROR_ESTIMATOR_ORDER + 1));
    return fmin(100 * h0, h1);
}

/* y + (sum_j K[j] * coef[j]) * h over j < n_stages, as scipy's
 * y + np.dot(K[:s].T, a[:s]) * h (zero coefficients skipped) */
static void stage_state(const double *y, double h, const double *coef,
                        int n_stages, double K[][N_STATES], double *out)
{
    UNROLL for (int i = 0; i < N_STATES; i++) {
        double sum = 0.0;
        UNROLL for (int j = 0; j < n_stages; j++)
            if (coef[j] != 0.0)
                sum += K[j][i] * coef[j];
        out[i] = y[i] + sum * h;
    }
}

/* scipy DOP853._estimate_error_norm; K holds the 13 stages incl. FSAL */
static double error_norm(double K[][N_STATES], double h, const double *scale, int n)
{
    double err5_sq = 0.0, err3_sq = 0.0;
    UNROLL for (int i = 0; i < N_STATES; i++) {
        double e5 = 0.0, e3 = 0.0;
        UNROLL for (int j = 0; j < N_STAGES + 1; j++) {
            if (E5[j] != 0.0)
                e5 += K[j][i] * E5[j];
            if (E3[j] != 0.0)
                e3 += K[j][i] * E3[j];
        }
        e5 /= scale[i];
        e3 /= scale[i];
        err5_sq += e5 * e5;
        err3_sq += e3 * e3;
    }
    if (err5_sq == 0.0 && err3_sq == 0.0)
        return 0.0;
    /* scipy squares np.linalg.norm, i.e. sqrt(sum)^2, not the sum itself */
    double err5_norm_2 = sqrt(err5_sq) * sqrt(err5_sq);
    double err3_norm_2 = sqrt(err3_sq) * sqrt(err3_sq);
    double denom = err5_norm_2 + 0.01 * err3_norm_2;
    return fabs(h) * err5_norm_2 / sqrt(denom * n);
}

typedef struct {
    double t_old, h;
    double y_old[N_STATES];
    double F[INTERPOLATOR_POWER][N_STATES];
} dense_output;

/* scipy Dop853DenseOutput._call_impl at x = (t - t_old) / h */
static void dense_eval(const dense_output *dense, double x, double *out)
{
    UNROLL for (int i = 0; i < N_STATES; i++) {
        double v = 0.0;
        UNROLL for (int k = 0; k < INTERPOLATOR_POWER; k++) {
            v += dense->F[INTERPOLATOR_POWER - 1 - k][i];
            v *= (k % 2 == 0) ? x : 1.0 - x;
        }
        out[i] = v + dense->y_old[i];
    }
}

typedef struct {
    enum phase phase;
    const slip_context *ctx;
    const dense_output *dense;
    int which;
} threshold_on_dense;

static double threshold_at_time(const threshold_on_dense *g, double t)
{
    double s[N_STATES];
    dense_eval(g->dense, (t - g->dense->t_old) / g->dense->h, s);
    return slip_threshold(g->phase, g->which, g->ctx, s);
}

/* scipy optimize/Zeros/brentq.c.  The values at the bracket ends are the
 * samples already taken, so the bracket is the one the crossing test saw
 * (scipy's brentq would evaluate them again). */
static double brentq_threshold(const threshold_on_dense *g, double xa,
                               double xb, double fa, double fb, double xtol)
{
    double xpre = xa, xcur = xb, fpre = fa, fcur = fb;
    double xblk = 0.0, fblk = 0.0, spre = 0.0, scur = 0.0;
    if (fpre == 0.0)
        return xpre;
    if (fcur == 0.0)
        return xcur;
    for (int i = 0; i < BRENT_MAXITER; i++) {
        if (fpre != 0.0 && fcur != 0.0 && (signbit(fpre) != signbit(fcur))) {
            xblk = xpre;
            fblk = fpre;
            spre = scur = xcur - xpre;
        }
        if (fabs(fblk) < fabs(fcur)) {
            xpre = xcur; xcur = xblk; xblk = xpre;
            fpre = fcur; fcur = fblk; fblk = fpre;
        }
        double delta = (xtol + BRENT_RTOL * fabs(xcur)) / 2;
        double sbis = (xblk - xcur) / 2;
        if (fcur == 0.0 || fabs(sbis) < delta)
            return xcur;
        if (fabs(spre) > delta && fabs(fcur) < fabs(fpre)) {
            double stry;
            if (xpre == xblk) {
                stry = -fcur * (xcur - xpre) / (fcur - fpre);  /* secant */
            } else {  /* inverse quadratic */
                double dpre = (fpre - fcur) / (xpre - xcur);
                double dblk = (fblk - fcur) / (xblk - xcur);
                stry = -fcur * (fblk * dblk - fpre * dpre) /
                       (dblk * dpre * (fblk - fpre));
            }
            if (2 * fabs(stry) < fmin(fabs(spre), 3 * fabs(sbis) - delta)) {
                spre = scur;
                scur = stry;
            } else {
                spre = sbis;
                scur = sbis;
            }
        } else {
            spre = sbis;
            scur = sbis;
        }
        xpre = xcur;
        fpre = fcur;
        if (fabs(scur) > delta)
            xcur += scur;
        else
            xcur += (sbis > 0 ? delta : -delta);
        fcur = threshold_at_time(g, xcur);
    }
    return xcur;  /* not converged in BRENT_MAXITER: keep the last estimate */
}

/* the half-open rule on (t_before, t_after] in the event's direction
 * (0: either), as locomotor's crossing.crosses */
static int crossed(int direction, double g_before, double g_after)
{
    if (direction >= 0 && g_before < 0.0 && g_after >= 0.0)
        return 1;
    return direction <= 0 && g_before > 0.0 && g_after <= 0.0;
}

/* the earliest crossing so far in (*fired, *t_fired); ties keep the first
 * threshold, as the engine's candidates do */
static void keep_earliest(int e, double t_e, int *fired, double *t_fired)
{
    if (*fired < 0 || t_e < *t_fired) {
        *fired = e;
        *t_fired = t_e;
    }
}

#if CROSSING_RULE
/* ---- locomotor's crossing rule (locomotor/engine/crossing.py) ----------
 * Over each sub-interval a threshold is modelled by the cubic Hermite
 * interpolant of its values and rates; a step is searched on the dense
 * output when some sub-interval shows a sign change, a firing zero start,
 * a cubic with three roots, or a turn of the cubic towards zero that the
 * dense output at the turn does not clear by TURN_MARGIN times the cubic's
 * own error.  The functions are those of crossing.py, line for line. */
#define RATE_STEP (1.0 / 16777216.0)  /* 2^-24 of the step: rates along the flow */
#define TANGENT 1e-5
#define TURN_MARGIN 4.0
enum verdict { CLEAR, SUSPECT, TURN };

static int zero_start_fires(double ga, double da, double gb, double dt, int direction)
{
    if (ga != 0.0 || direction == 0)
        return 0;
    if (fabs(da) * dt > TANGENT * fabs(gb))
        return 0;
    return direction < 0 ? gb < 0.0 : gb > 0.0;
}

static double cubic(double ga, double da, double gb, double db, double dt, double s)
{
    double s2 = s * s, s3 = s2 * s;
    return (2.0 * s3 - 3.0 * s2 + 1.0) * ga + (s3 - 2.0 * s2 + s) * dt * da
           + (3.0 * s2 - 2.0 * s3) * gb + (s3 - s2) * dt * db;
}

static double curvature(double ga, double da, double gb, double db, double dt, double s)
{
    return (12.0 * s - 6.0) * ga + (6.0 * s - 4.0) * dt * da + (6.0 - 12.0 * s) * gb
           + (6.0 * s - 2.0) * dt * db;
}

/* where the cubic's derivative vanishes inside (0, 1), increasing; count */
static int critical_points(double ga, double da, double gb, double db, double dt,
                           double *s1, double *s2)
{
    double a2 = 6.0 * (ga - gb) + 3.0 * dt * (da + db);
    double a1 = 6.0 * (gb - ga) - dt * (4.0 * da + 2.0 * db);
    double a0 = dt * da;
    double r1 = -1.0, r2 = -1.0;
    double scale = fabs(a2) + fabs(a1) + fabs(a0);
    *s1 = *s2 = 0.0;
    if (scale == 0.0 || !isfinite(scale))
        return 0;
    if (fabs(a2) <= 1e-14 * scale) {
        if (a1 != 0.0)
            r1 = -a0 / a1;
    } else {
        double disc = a1 * a1 - 4.0 * a2 * a0;
        if (disc < 0.0)
            return 0;
        double q = -0.5 * (a1 + copysign(sqrt(disc), a1));
        if (q != 0.0) {
            r1 = q / a2;
            r2 = a0 / q;
        } else {
            r1 = 0.0;
        }
    }
    if (r2 < r1) {
        double swap = r1; r1 = r2; r2 = swap;
    }
    int n = 0;
    double roots[2] = {r1, r2};
    for (int r = 0; r < 2; r++) {
        if (0.0 < roots[r] && roots[r] < 1.0) {
            if (n == 0)
                *s1 = roots[r];
            else
                *s2 = roots[r];
            n++;
        }
    }
    return n;
}

static double side(double ga, double gb)
{
    if (ga >= 0.0 && gb >= 0.0)
        return ga > 0.0 || gb > 0.0 ? 1.0 : 0.0;
    if (ga <= 0.0 && gb <= 0.0)
        return -1.0;
    return 0.0;
}

static int monotone(double ga, double da, double gb, double db, double dt)
{
    double c0 = dt * da, c2 = dt * db;
    double cm = 3.0 * (gb - ga) - (c0 + c2);
    return (c0 > 0.0 && cm > 0.0 && c2 > 0.0) || (c0 < 0.0 && cm < 0.0 && c2 < 0.0);
}

/* which of the n critical points s1, s2 turns the cubic towards zero on
 * the side sgn, or -1 */
static double turn_toward_zero_among(double ga, double da, double gb, double db, double dt,
                                     double sgn, int n, double s1, double s2)
{
    for (int c = 0; c < n; c++) {
        double s = c == 0 ? s1 : s2;
        if (sgn * curvature(ga, da, gb, db, dt, s) > 0.0)
            return s;
    }
    return -1.0;
}

static enum verdict turns_may_hide(double ga, double da, double gb, double db, double dt)
{
    double sgn = side(ga, gb);
    double a2 = 6.0 * (ga - gb) + 3.0 * dt * (da + db);
    double a1 = 6.0 * (gb - ga) - dt * (4.0 * da + 2.0 * db);
    double d0 = dt * da, d1 = a2 + a1 + d0;
    if (sgn != 0.0 && sgn * d0 >= 0.0 && sgn * d1 < 0.0)
        return CLEAR;
    if (!(sgn != 0.0 && sgn * d0 <= 0.0 && sgn * d1 > 0.0)) {
        if (a2 == 0.0)
            return CLEAR;
        double s = -a1 / (2.0 * a2);
        if (!(0.0 < s && s < 1.0) || !((d0 - a1 * a1 / (4.0 * a2)) * d0 < 0.0))
            return CLEAR;
    }
    double s1, s2;
    int n = critical_points(ga, da, gb, db, dt, &s1, &s2);
    if (sgn == 0.0) {
        if (n < 2)
            return CLEAR;
        double g1 = cubic(ga, da, gb, db, dt, s1), g2 = cubic(ga, da, gb, db, dt, s2);
        if ((g1 > 0.0) == (gb > 0.0) && (g2 > 0.0) == (ga > 0.0) && g1 != 0.0 && g2 != 0.0)
            return SUSPECT;
        return CLEAR;
    }
    return turn_toward_zero_among(ga, da, gb, db, dt, sgn, n, s1, s2) >= 0.0 ? TURN : CLEAR;
}

static int may_hide_crossings(double ga, double da, double gb, double db, double dt)
{
    if (monotone(ga, da, gb, db, dt))
        return 0;
    return turns_may_hide(ga, da, gb, db, dt) != CLEAR;
}

static enum verdict rule(double ga, double da, double gb, double db, double dt,
                         int direction, int zero_start)
{
    if (crossed(direction, ga, gb))
        return SUSPECT;
    if (zero_start && zero_start_fires(ga, da, gb, dt, direction))
        return SUSPECT;
    if (monotone(ga, da, gb, db, dt))
        return CLEAR;
    return turns_may_hide(ga, da, gb, db, dt);
}

static double turn_toward_zero(double ga, double da, double gb, double db, double dt)
{
    double s1, s2;
    int n = critical_points(ga, da, gb, db, dt, &s1, &s2);
    return turn_toward_zero_among(ga, da, gb, db, dt, side(ga, gb), n, s1, s2);
}

static int turn_is_clear(double g_dense, double g_model, double sign)
{
    return sign * g_dense > TURN_MARGIN * fabs(g_dense - g_model);
}

/* kernel._refine_turn: the threshold's extremum towards zero in (a, b) by
 * golden-section search on the dense output; stops once it reaches zero. */
static double refine_turn(const threshold_on_dense *g, double a, double b, double sign,
                          double *g_out)
{
    const double inv_phi = 0.6180339887498949;
    double c = b - inv_phi * (b - a), d = a + inv_phi * (b - a);
    double fc = sign * threshold_at_time(g, c), fd = sign * threshold_at_time(g, d);
    for (int i = 0; i < 200; i++) {
        if (fc <= 0.0) {
            *g_out = sign * fc;
            return c;
        }
        if (fd <= 0.0) {
            *g_out = sign * fd;
            return d;
        }
        if (b - a <= 1e-13 * (1.0 + fabs(a)))
            break;
        if (fc < fd) {
            b = d; d = c; fd = fc;
            c = b - inv_phi * (b - a);
            fc = sign * threshold_at_time(g, c);
        } else {
            a = c; c = d; fc = fd;
            d = a + inv_phi * (b - a);
            fd = sign * threshold_at_time(g, d);
        }
    }
    *g_out = fc < fd ? sign * fc : sign * fd;
    return fc < fd ? c : d;
}
#endif

typedef struct {
    int accepted_steps, rejected_steps, rhs_evaluations;
} stride_stats;

/* The state at sample j of a step (theta = j / N_SAMPLES) on the cubic
 * Hermite interpolant of (y, f, y_new, f_new); the last sample is y_new. */
static inline void hermite_sample(int j, double h, const double *y, const double *f,
                                  const double *y_new, const double *f_new, double *sample)
{
    if (j == N_SAMPLES) {
        for (int i = 0; i < N_STATES; i++)
            sample[i] = y_new[i];
        return;
    }
    double th = (double)j / N_SAMPLES, t2 = th * th, t3 = t2 * th;
    double h00 = 2 * t3 - 3 * t2 + 1, h10 = (t3 - 2 * t2 + th) * h;
    double h01 = -2 * t3 + 3 * t2, h11 = (t3 - t2) * h;
    for (int i = 0; i < N_STATES; i++)
        sample[i] = h00 * y[i] + h10 * f[i] + h01 * y_new[i] + h11 * f_new[i];
}

/* scipy DOP853._dense_output_impl: the 3 extra stages and the interpolant */
static inline void build_dense(enum phase phase, const slip_context *ctx, double t, double h,
                               const double *y, const double *y_new,
                               double K[N_STAGES_EXTENDED][N_STATES], dense_output *dense,
                               stride_stats *stats)
{
    double stage[N_STATES];
    UNROLL for (int s = N_STAGES + 1; s < N_STAGES_EXTENDED; s++) {
        stage_state(y, h, A[s], s, K, stage);
        slip_rhs(phase, ctx, stage, K[s]);
    }
    stats->rhs_evaluations += N_STAGES_EXTENDED - N_STAGES - 1;
    dense->t_old = t;
    dense->h = h;
    UNROLL for (int i = 0; i < N_STATES; i++) {
        double f_old = K[0][i], f_new = K[N_STAGES][i];
        double delta_y = y_new[i] - y[i];
        dense->y_old[i] = y[i];
        dense->F[0][i] = delta_y;
        dense->F[1][i] = h * f_old - delta_y;
        dense->F[2][i] = 2 * delta_y - h * (f_new + f_old);
        UNROLL for (int r = 0; r < INTERPOLATOR_POWER - 3; r++) {
            double sum = 0.0;
            UNROLL for (int j = 0; j < N_STAGES_EXTENDED; j++)
                if (D[r][j] != 0.0)
                    sum += D[r][j] * K[j][i];
            dense->F[3 + r][i] = h * sum;
        }
    }
}

#if CROSSING_RULE
/* d/dt of the thresholds at x: a forward difference over rate_dt along the
 * flow f (kernel._rates_at) */
static void threshold_rates(enum phase phase, const slip_context *ctx, const double *x,
                            const double *f, double rate_dt, const double *g, double *rate)
{
    double xr[N_STATES];
    for (int i = 0; i < N_STATES; i++)
        xr[i] = x[i] + rate_dt * f[i];
    for (int e = 0; e < N_THRESHOLDS; e++)
        rate[e] = (slip_threshold(phase, e, ctx, xr) - g[e]) / rate_dt;
}

/* inside a step, central differences of the neighbouring samples
 * (kernel._interior_rates) */
static void interior_rates(double GS[N_SAMPLES + 1][N_THRESHOLDS],
                           double DS[N_SAMPLES + 1][N_THRESHOLDS], double h)
{
    double span = 2.0 * h / N_SAMPLES;
    for (int j = 1; j < N_SAMPLES; j++)
        for (int e = 0; e < N_THRESHOLDS; e++)
            DS[j][e] = (GS[j + 1][e] - GS[j - 1][e]) / span;
}

/* The crossings of threshold e in the j-th sub-interval (ta, tb] of a step
 * with its dense output built (kernel._crossings_in): the earliest into
 * (*fired, *t_fired) unless an earlier one is there already. */
static void crossings_in(const threshold_on_dense *g, double GS[N_SAMPLES + 1][N_THRESHOLDS],
                         double DS[N_SAMPLES + 1][N_THRESHOLDS], int j, double ta, double tb,
                         int zero_start, double xtol, int *fired, double *t_fired)
{
    int e = g->which, direction = threshold_direction[g->phase][e];
    double ga = GS[j - 1][e], da = DS[j - 1][e], gb = GS[j][e], db = DS[j][e];
    double dt = tb - ta;
    if (zero_start && j == 1 && zero_start_fires(ga, da, gb, dt, direction)) {
        keep_earliest(e, ta, fired, t_fired);
        return;
    }
    if (!may_hide_crossings(ga, da, gb, db, dt)) {
        if (crossed(direction, ga, gb))
            keep_earliest(e, brentq_threshold(g, ta, tb, ga, gb, xtol), fired, t_fired);
        return;
    }
    /* the pieces between the turns of the cubic, each searched on its own;
     * a turn towards zero that the dense output does not clear is refined
     * to the true extremum */
    double s1, s2;
    int n_turns = critical_points(ga, da, gb, db, dt, &s1, &s2);
    double tl = ta, gl = ga;
    for (int c = 0; c <= n_turns; c++) {
        double tr = tb, gr = gb;
        if (c < n_turns) {
            double s = c == 0 ? s1 : s2;
            tr = ta + s * dt;
            gr = threshold_at_time(g, tr);
            double sign = gr > 0.0 ? 1.0 : -1.0;
            if (gr != 0.0 && sign * curvature(ga, da, gb, db, dt, s) > 0.0 && !crossed(0, gl, gr)
                    && !turn_is_clear(gr, cubic(ga, da, gb, db, dt, s), sign)) {
                double t_next = c == 0 && n_turns == 2 ? ta + s2 * dt : tb, gm;
                double tm = refine_turn(g, tl, t_next, sign, &gm);
                if (sign * gm < sign * gr) {
                    tr = tm;
                    gr = gm;
                }
            }
        }
        if (crossed(direction, gl, gr))
            keep_earliest(e, brentq_threshold(g, tl, tr, gl, gr, xtol), fired, t_fired);
        tl = tr;
        gl = gr;
    }
}
#endif

/* Integrate one phase from (t, s) until one of its thresholds crosses.
 * On return t and s hold the event time and state; the return value is the
 * index of the threshold that fired, or -1 if the step size collapsed. */
static int integrate_phase(enum phase phase, const slip_context *ctx,
                           double *t_io, double *s_io, stride_stats *stats)
{
    double K[N_STAGES_EXTENDED][N_STATES];
    double t = *t_io, y[N_STATES], f[N_STATES];
    double y_new[N_STATES], stage[N_STATES], scale[N_STATES];
    double g_before[N_THRESHOLDS];
    dense_output dense;

    for (int i = 0; i < N_STATES; i++)
        y[i] = s_io[i];
    slip_rhs(phase, ctx, y, f);
    stats->rhs_evaluations++;
    double h_abs = select_initial_step(phase, ctx, y, f);
    stats->rhs_evaluations++;
    for (int e = 0; e < N_THRESHOLDS; e++)
        g_before[e] = slip_threshold(phase, e, ctx, y);
#if CROSSING_RULE
    /* the thresholds (GS) and their rates (DS) at a step's samples, row 0
     * its start: at the phase's entry, the rates along the flow */
    double GS[N_SAMPLES + 1][N_THRESHOLDS], DS[N_SAMPLES + 1][N_THRESHOLDS];
    int first_step = 1;
    for (int e = 0; e < N_THRESHOLDS; e++)
        GS[0][e] = g_before[e];
    threshold_rates(phase, ctx, y, f, RATE_STEP * h_abs, GS[0], DS[0]);
#endif

    for (;;) {
        /* ---- one accepted step (scipy RungeKutta._step_impl) ---- */
        double min_step = 10 * fabs(nextafter(t, INFINITY) - t);
        if (h_abs < min_step)
            h_abs = min_step;
        int step_rejected = 0;
        double h, t_new;
        for (;;) {
            if (h_abs < min_step)
                return -1;
            t_new = t + h_abs;
            h = t_new - t;  /* the step actually taken, as scipy recomputes it */
            h_abs = fabs(h);

            for (int i = 0; i < N_STATES; i++)
                K[0][i] = f[i];
            UNROLL for (int s = 1; s < N_STAGES; s++) {
                stage_state(y, h, A[s], s, K, stage);
                slip_rhs(phase, ctx, stage, K[s]);
            }
            UNROLL for (int i = 0; i < N_STATES; i++) {
                double sum = 0.0;
                UNROLL for (int j = 0; j < N_STAGES; j++)
                    if (B[j] != 0.0)
                        sum += K[j][i] * B[j];
                y_new[i] = y[i] + h * sum;
            }
            slip_rhs(phase, ctx, y_new, K[N_STAGES]);  /* FSAL */
            stats->rhs_evaluations += N_STAGES;

            for (int i = 0; i < N_STATES; i++)
                scale[i] = ATOL + fmax(fabs(y[i]), fabs(y_new[i])) * RTOL;
            double err = error_norm(K, h, scale, norm_size(phase));
            if (err < 1.0) {
                double factor = err == 0.0
                    ? MAX_FACTOR
                    : fmin(MAX_FACTOR, SAFETY * pow(err, ERROR_EXPONENT));
                if (step_rejected)
                    factor = fmin(1.0, factor);
                h_abs *= factor;
                break;
            }
            h_abs *= fmax(MIN_FACTOR, SAFETY * pow(err, ERROR_EXPONENT));
            step_rejected = 1;
            stats->rejected_steps++;
        }
        stats->accepted_steps++;

#if CROSSING_RULE
        /* ---- events by locomotor's crossing rule: the thresholds and their
         * rates at the sample points on the cubic Hermite interpolant of
         * (y, f, y_new, f_new), the rule on every sub-interval; a turn towards
         * zero is decided by the dense output at the turn, built on first
         * need; a step the rule suspects is searched on the dense output
         * (as locomotor's engine does) ---- */
        double dt = h / N_SAMPLES;
        for (int j = 1; j <= N_SAMPLES; j++) {
            double sample[N_STATES];
            hermite_sample(j, h, y, K[0], y_new, K[N_STAGES], sample);
            for (int e = 0; e < N_THRESHOLDS; e++)
                GS[j][e] = slip_threshold(phase, e, ctx, sample);
        }
        threshold_rates(phase, ctx, y_new, K[N_STAGES], RATE_STEP * h, GS[N_SAMPLES],
                        DS[N_SAMPLES]);
        interior_rates(GS, DS, h);
        int suspect = 0, dense_built = 0;
        for (int j = 1; j <= N_SAMPLES && !suspect; j++) {
            for (int e = 0; e < N_THRESHOLDS; e++) {
                double ga = GS[j - 1][e], da = DS[j - 1][e], gb = GS[j][e], db = DS[j][e];
                enum verdict v = rule(ga, da, gb, db, dt, threshold_direction[phase][e],
                                      first_step && j == 1);
                if (v == CLEAR)
                    continue;
                if (v == TURN) {
                    double s = turn_toward_zero(ga, da, gb, db, dt);
                    if (s >= 0.0) {
                        if (!dense_built) {
                            build_dense(phase, ctx, t, h, y, y_new, K, &dense, stats);
                            dense_built = 1;
                        }
                        threshold_on_dense g = {phase, ctx, &dense, e};
                        double g_turn = threshold_at_time(&g, t + h * (j - 1) / N_SAMPLES + s * dt);
                        if (turn_is_clear(g_turn, cubic(ga, da, gb, db, dt, s), side(ga, gb)))
                            continue;
                    }
                }
                suspect = 1;
                break;
            }
        }
        if (suspect) {
            if (!dense_built)
                build_dense(phase, ctx, t, h, y, y_new, K, &dense, stats);
            /* the inner samples again on the dense output (the end is y_new) */
            for (int j = 1; j < N_SAMPLES; j++) {
                double sample[N_STATES];
                dense_eval(&dense, (double)j / N_SAMPLES, sample);
                for (int e = 0; e < N_THRESHOLDS; e++)
                    GS[j][e] = slip_threshold(phase, e, ctx, sample);
            }
            interior_rates(GS, DS, h);
            double xtol = BRENT_XTOL_FACTOR * (1.0 + fabs(t));
            for (int j = 1; j <= N_SAMPLES; j++) {
                double ta = t + h * (j - 1) / N_SAMPLES;
                double tb = j == N_SAMPLES ? t_new : t + h * j / N_SAMPLES;
                int fired = -1;
                double t_fired = 0.0;
                for (int e = 0; e < N_THRESHOLDS; e++) {
                    threshold_on_dense g = {phase, ctx, &dense, e};
                    crossings_in(&g, GS, DS, j, ta, tb, first_step, xtol, &fired, &t_fired);
                }
                if (fired >= 0) {
                    dense_eval(&dense, (t_fired - t) / h, s_io);
                    *t_io = t_fired;
                    return fired;
                }
            }
        }
        for (int e = 0; e < N_THRESHOLDS; e++) {
            GS[0][e] = GS[N_SAMPLES][e];
            DS[0][e] = DS[N_SAMPLES][e];
        }
        first_step = 0;
        t = t_new;
        for (int i = 0; i < N_STATES; i++) {
            y[i] = y_new[i];
            f[i] = K[N_STAGES][i];
        }
#else
        /* ---- events, a cheap look first: the thresholds at the same sample
         * points on the cubic Hermite interpolant of (y, f, y_new, f_new);
         * only a step with a sign change there builds the dense output and
         * is scanned again on it (as locomotor's engine does) ---- */
        {
            double g_h[N_THRESHOLDS];
            int any_crossing = 0;
            for (int e = 0; e < N_THRESHOLDS; e++)
                g_h[e] = g_before[e];
            for (int j = 1; j <= N_SAMPLES; j++) {
                double sample[N_STATES];
                hermite_sample(j, h, y, K[0], y_new, K[N_STAGES], sample);
                for (int e = 0; e < N_THRESHOLDS; e++) {
                    double g = slip_threshold(phase, e, ctx, sample);
                    if (crossed(threshold_direction[phase][e], g_h[e], g))
                        any_crossing = 1;
                    g_h[e] = g;
                }
            }
            if (!any_crossing) {
                for (int e = 0; e < N_THRESHOLDS; e++)
                    g_before[e] = g_h[e];
                t = t_new;
                for (int i = 0; i < N_STATES; i++) {
                    y[i] = y_new[i];
                    f[i] = K[N_STAGES][i];
                }
                continue;
            }
        }

        /* ---- dense output (scipy DOP853._dense_output_impl) ---- */
        build_dense(phase, ctx, t, h, y, y_new, K, &dense, stats);

        /* ---- events: sample, then refine the first crossing ---- */
        for (int j = 1; j <= N_SAMPLES; j++) {
            double theta = (double)j / N_SAMPLES;
            double sample[N_STATES];
            dense_eval(&dense, theta, sample);
            double g_sample[N_THRESHOLDS];
            int fired = -1;
            double t_fired = 0.0;
            for (int e = 0; e < N_THRESHOLDS; e++) {
                g_sample[e] = slip_threshold(phase, e, ctx, sample);
                if (!crossed(threshold_direction[phase][e], g_before[e],
                             g_sample[e]))
                    continue;
                threshold_on_dense g = {phase, ctx, &dense, e};
                double t_a = t + (double)(j - 1) / N_SAMPLES * h;
                double t_b = t + theta * h;
                /* several in one subinterval: the earliest root wins */
                keep_earliest(e, brentq_threshold(&g, t_a, t_b, g_before[e], g_sample[e],
                                                  BRENT_XTOL_FACTOR * (1.0 + fabs(t))),
                              &fired, &t_fired);
            }
            if (fired >= 0) {
                dense_eval(&dense, (t_fired - t) / h, s_io);
                *t_io = t_fired;
                return fired;
            }
            for (int e = 0; e < N_THRESHOLDS; e++)
                g_before[e] = g_sample[e];
        }

        t = t_new;
        for (int i = 0; i < N_STATES; i++) {
            y[i] = y_new[i];
            f[i] = K[N_STAGES][i];
        }
#endif
    }
}

static double slip_stride_stats(double y0, double vx0, double *out4,
                                stride_stats *stats)
{
    const double touchdown_angle = TOUCHDOWN_ANGLE_DEG * (PI / 180.0);
    slip_context ctx = {0.0, sin(touchdown_angle), cos(touchdown_angle)};
    double t = 0.0;
    double s[N_STATES] = {0.0, y0, vx0, 0.0};

    if (integrate_phase(DESCENT, &ctx, &t, s, stats) != 0)
        goto failed;
    ctx.foot_x = s[STATE_X] + LEG_REST_LENGTH * ctx.cos_touchdown;
    if (integrate_phase(STANCE, &ctx, &t, s, stats) != 0)
        goto failed;
    if (integrate_phase(ASCENT, &ctx, &t, s, stats) != 0)
        goto failed;
    for (int i = 0; i < N_STATES; i++)
        out4[i] = s[i];
    return t;

failed:  /* fell, or the step size collapsed: no next apex */
    for (int i = 0; i < N_STATES; i++)
        out4[i] = NAN;
    return NAN;
}

/* One SLIP stride from the apex (x = 0, y0, vx0, vy = 0) to the next apex.
 * Writes the apex state (x, y, vx, vy) to out4 and the number of accepted
 * DOP853 steps (all three phases) to *nsteps; returns the stride duration,
 * or NaN (and NaN state) if the body fell or the step size collapsed. */
double slip_stride(double y0, double vx0, double *out4, int *nsteps)
{
    stride_stats stats = {0, 0, 0};
    double duration = slip_stride_stats(y0, vx0, out4, &stats);
    *nsteps = stats.accepted_steps;
    return duration;
}

static double seconds_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char **argv)
{
    long repetitions = argc > 1 ? atol(argv[1]) : 10000;
    double y0 = argc > 3 ? atof(argv[2]) : 1.0;
    double vx0 = argc > 3 ? atof(argv[3]) : 5.0;
    const int n_repeats = 7;  /* best of: the least disturbed run */
    if (repetitions < 1)
        repetitions = 1;

    /* volatile input and sink keep the compiler from hoisting the stride
     * out of the timing loop */
    volatile double y0_in = y0, sink = 0.0;
    double apex[N_STATES];
    int nsteps = 0;
    double best = INFINITY;
    for (int r = 0; r < n_repeats; r++) {
        double start = seconds_now();
        for (long i = 0; i < repetitions; i++) {
            sink = sink + slip_stride(y0_in, vx0, apex, &nsteps);
        }
        double elapsed = seconds_now() - start;
        if (elapsed < best)
            best = elapsed;
    }

    stride_stats stats = {0, 0, 0};
    double duration = slip_stride_stats(y0, vx0, apex, &stats);
    printf("us_per_stride %.6f\n", best / repetitions * 1e6);
    printf("repetitions %ld\n", repetitions);
    printf("apex_state %.17g %.17g %.17g %.17g\n", apex[0], apex[1], apex[2],
           apex[3]);
    printf("stride_time %.17g\n", duration);
    printf("steps %d\n", stats.accepted_steps);
    printf("rejected_steps %d\n", stats.rejected_steps);
    printf("rhs_evaluations %d\n", stats.rhs_evaluations);
    return isnan(duration) ? 1 : 0;
}
