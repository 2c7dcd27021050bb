/*
 * C reference of auvtrack's closed-loop step (src/auvtrack/sim/kernel.py `_batch_loop_for`), for benchmarks.
 *
 * The same step as the compiled kernel, written once more in plain C99 so that `python -m benchmarks` can
 * compare the kernel with what a C compiler makes of the same arithmetic: pursuit guidance -> PID / fuzzy
 * adaptive PID / FLC loops (table-driven fuzzy path: bilinear interpolation in the bank's lookup tables) ->
 * actuators (saturation, first-order lag, rate limit, stern-plane map) -> `n_sub` classical RK4 steps of the
 * 5-DOF model (paper-notes section 1) with the wave disturbance, plus the kernel's metric accumulators.
 *
 * The operations are in the kernel's order so that the trajectories agree to rounding (tests/test_c_reference.py);
 * compile with -ffp-contract=off (numba does not fuse multiply-adds without fastmath either).
 * Not supported (cl_run_batch returns a negative code): DFFL loops and the exact fuzzy path.
 * The packed layouts come from the package (layout.h, generated); cl_layout() reports the sizes so that the
 * caller can check them.
 */
#include <math.h>
#include <stdint.h>

/* The packed layouts and codes, generated from the package's declarations (auvtrack.layout) at compile time by
 * benchmarks/bench_c_reference.py: vehicle parameters P_*, actuators A_*, waves D_*, loop parameters C_* and
 * state S_*, loops L_*, references R_*, guidance G_*, accumulators A_*, and the CT_*, AW_*, PATH_*, GUIDE_*,
 * PLANE_* codes. */
#include "layout.h"
#define MAX_SPEED 50.0
#define MAX_RATE 20.0
#define PI 3.141592653589793

typedef struct {
    const double *tables;  /* (S, gt, gt) */
    const double *in_range; /* (S, 2, 2) */
    int64_t gt;
} bank_t;

static inline double fmin_(double a, double b) { return a < b ? a : b; }
static inline double fmax_(double a, double b) { return a > b ? a : b; }
static inline double clamp(double x, double lo, double hi) { return fmin_(fmax_(x, lo), hi); }
static inline double wrap_angle(double a) { return a - 2.0 * PI * ceil((a - PI) / (2.0 * PI)); }

/* lateral position f(x) of the reference path (auvtrack.guidance.paths.path_offset) */
static inline double path_offset(const double *g, double x) {
    int kind = (int)g[G_PATH_KIND];
    if (kind == PATH_NONE) return 0.0;
    if (kind == PATH_LINE) return g[G_PATH_Y0];
    double phase = fmax_(x - g[G_PATH_X0], 0.0) / g[G_PATH_WL];
    if (kind == PATH_SINUSOID) return g[G_PATH_Y0] + g[G_PATH_AMP] * sin(2.0 * PI * phase);
    double frac = phase - floor(phase);
    return frac >= 0.5 ? g[G_PATH_Y0] + g[G_PATH_AMP] : g[G_PATH_Y0];
}

static inline void model_rhs(const double *s, double tau_u, double tau_q, double tau_r, const double *p,
                             double *out) {
    double theta = s[3], psi = s[4];
    double u = s[5], v = s[6], w = s[7], q = s[8], r = s[9];
    double ct = cos(theta), st = sin(theta);
    double cp = cos(psi), sp = sin(psi);
    double m11 = p[P_M11], m22 = p[P_M22], m33 = p[P_M33], m55 = p[P_M55], m66 = p[P_M66];
    double d11 = p[P_XU] + p[P_XUU] * fabs(u);
    double d22 = p[P_YV] + p[P_YVV] * fabs(v);
    double d33 = p[P_ZW] + p[P_ZWW] * fabs(w);
    double d55 = p[P_MQ] + p[P_MQQ] * fabs(q);
    double d66 = p[P_NR] + p[P_NRR] * fabs(r);
    out[0] = u * cp * ct - v * sp + w * cp * st;
    out[1] = u * sp * ct + v * cp + w * sp * st;
    out[2] = -u * st + w * ct;
    out[3] = q;
    out[4] = r / ct;
    out[5] = (m22 * v * r - m33 * w * q - d11 * u + tau_u) / m11;
    out[6] = (-m11 * u * r - d22 * v) / m22;
    out[7] = (m11 * u * q - d33 * w) / m33;
    out[8] = ((m33 - m11) * u * w - d55 * q - p[P_GMLB] * st + tau_q) / m55;
    out[9] = ((m11 - m22) * u * v - d66 * r + tau_r) / m66;
}

static inline void rhs(double t, const double *s, double tau_u, double tau_q, double tau_r, const double *p,
                       const double *d, double t0, double *out) {
    model_rhs(s, tau_u, tau_q, tau_r, p, out);
    if (d[D_WAVE_ON] == 0.0 || t0 < 0.0 || s[0] < d[D_X_MIN] || s[0] > d[D_X_MAX]) return;
    double w = 2.0 * PI * d[D_FREQ] * (t - t0);
    out[5] += d[D_AU] * sin(w + d[D_PHASE_U]);
    out[6] += d[D_AV] * sin(w + d[D_PHASE_V]);
}

static inline void rk4_step(double t, double *s, double h, double tau_u, double tau_q, double tau_r,
                            const double *p, const double *d, double t0) {
    double k1[10], k2[10], k3[10], k4[10], tmp[10];
    int i;
    rhs(t, s, tau_u, tau_q, tau_r, p, d, t0, k1);
    for (i = 0; i < 10; i++) tmp[i] = s[i] + 0.5 * h * k1[i];
    rhs(t + 0.5 * h, tmp, tau_u, tau_q, tau_r, p, d, t0, k2);
    for (i = 0; i < 10; i++) tmp[i] = s[i] + 0.5 * h * k2[i];
    rhs(t + 0.5 * h, tmp, tau_u, tau_q, tau_r, p, d, t0, k3);
    for (i = 0; i < 10; i++) tmp[i] = s[i] + h * k3[i];
    rhs(t + h, tmp, tau_u, tau_q, tau_r, p, d, t0, k4);
    for (i = 0; i < 10; i++) s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

/* bilinear interpolation in system s's lookup table (fuzzy/compiled.py eval_table) */
static inline double eval_table(const bank_t *b, int s, double e, double ec) {
    const double *tab = b->tables + (int64_t)s * b->gt * b->gt;
    const double *rg = b->in_range + 4 * s;
    int64_t n = b->gt;
    double e0 = rg[0], e1 = rg[1], c0 = rg[2], c1 = rg[3];
    double fe = (clamp(e, e0, e1) - e0) / (e1 - e0) * (double)(n - 1);
    double fc = (clamp(ec, c0, c1) - c0) / (c1 - c0) * (double)(n - 1);
    int64_t i = (int64_t)fe, j = (int64_t)fc;
    if (i > n - 2) i = n - 2;
    if (j > n - 2) j = n - 2;
    double te = fe - (double)i, tc = fc - (double)j;
    const double *r0 = tab + i * n, *r1 = r0 + n;
    return (1.0 - te) * ((1.0 - tc) * r0[j] + tc * r0[j + 1]) + te * ((1.0 - tc) * r1[j] + tc * r1[j + 1]);
}

static inline double front_end(const double *cp, double *cs, double e, double y, double ts) {
    if (cs[S_INIT] == 0.0) {
        cs[S_EPREV] = e; cs[S_YPREV] = y; cs[S_EC] = 0.0; cs[S_DY] = 0.0;
        cs[S_I] = cp[C_SIGN] * cp[C_U0]; cs[S_UPREV] = cp[C_SIGN] * cp[C_U0]; /* bumpless trimmed start */
        cs[S_INIT] = 1.0;
    }
    double tf = cp[C_TF];
    double a = tf / (tf + ts);
    double b = 1.0 / (tf + ts);
    double de = e - cs[S_EPREV];
    double dy = y - cs[S_YPREV];
    if (cp[C_ANGLE] != 0.0) { de = wrap_angle(de); dy = wrap_angle(dy); }
    cs[S_EC] = a * cs[S_EC] + b * de;
    cs[S_DY] = a * cs[S_DY] + b * dy;
    cs[S_EPREV] = e; cs[S_YPREV] = y; cs[S_E] = e;
    return cs[S_EC];
}

static inline double loop_command(const double *cp, double *cs, const bank_t *b, double e, double y, double ts) {
    double ec = front_end(cp, cs, e, y, ts);
    double v;
    if (cp[C_TYPE] == CT_FLC) {
        double f = eval_table(b, (int)cp[C_FZ0], cp[C_KE] * e, cp[C_KEC] * ec);
        v = cp[C_KU] * f;
        if (cp[C_FLC_INC] != 0.0) v = cs[S_UPREV] + ts * v;
        cs[S_KP] = 0.0; cs[S_KI] = 0.0; cs[S_KD] = 0.0;
    } else {
        double kp = cp[C_KP], ki = cp[C_KI], kd = cp[C_KD];
        if (cp[C_TYPE] == CT_FAPID) {
            double en = cp[C_KE] * e, ecn = cp[C_KEC] * ec;
            kp = clamp(kp + cp[C_DKP] * eval_table(b, (int)cp[C_FZ0], en, ecn), cp[C_KP_LO], cp[C_KP_HI]);
            ki = clamp(ki + cp[C_DKI] * eval_table(b, (int)cp[C_FZ1], en, ecn), cp[C_KI_LO], cp[C_KI_HI]);
            kd = clamp(kd + cp[C_DKD] * eval_table(b, (int)cp[C_FZ2], en, ecn), cp[C_KD_LO], cp[C_KD_HI]);
        }
        cs[S_KP] = kp; cs[S_KI] = ki; cs[S_KD] = kd;
        double rate = cp[C_DMEAS] != 0.0 ? -cs[S_DY] : ec;
        v = kp * e + cs[S_I] + kd * rate;
    }
    cs[S_V] = v;
    return clamp(cp[C_SIGN] * v, cp[C_LO], cp[C_HI]);
}

static inline void loop_update(const double *cp, double *cs, double u_sat, double ts) {
    double u_pid = cp[C_SIGN] * u_sat;
    cs[S_UPREV] = u_pid;
    if (cp[C_TYPE] == CT_FLC) return;
    double v = cs[S_V];
    double inc = cs[S_KI] * cs[S_E];
    double aw = cp[C_AW];
    if (aw == AW_CONDITIONAL) {
        if ((v > u_pid && inc > 0.0) || (v < u_pid && inc < 0.0)) inc = 0.0;
        cs[S_I] += ts * inc;
    } else if (aw == AW_BACK_CALCULATION) {
        double kt = cp[C_KT];
        if (kt <= 0.0) kt = cs[S_KP] > 0.0 ? cs[S_KI] / cs[S_KP] : 0.0;
        cs[S_I] += ts * (inc + kt * (u_pid - v));
    } else {
        cs[S_I] += ts * inc;
    }
}

static inline double plane_gain(const double *a, double u) {
    if (a[A_PLANE_MAP] == PLANE_CONSTANT) return a[A_PLANE_K];
    return a[A_PLANE_K] * u * fabs(u);
}

static inline double move(double actual, double target, double lag, double rate, double ts) {
    double step = target - actual;
    if (lag > 0.0) step *= 1.0 - exp(-ts / lag);
    double lim = rate * ts;
    return actual + clamp(step, -lim, lim);
}

static inline double abs_interval_integral(double a, double b, double h) {
    if (a * b >= 0.0) return 0.5 * h * (fabs(a) + fabs(b));
    return h * (a * a + b * b) / (2.0 * fabs(a - b));
}

static inline int diverged(const double *s) {
    for (int i = 0; i < 10; i++)
        if (!isfinite(s[i])) return 1;
    return fabs(s[5]) > MAX_SPEED || fabs(s[3]) > 85.0 * (PI / 180.0) || fabs(s[8]) > MAX_RATE ||
           fabs(s[9]) > MAX_RATE;
}

static int simulate_one(const double *x0, const double *p, const double *a, const double *ctl, const bank_t *b,
                        const double *ref, const double *d, const double *g, double ts, int n_sub, int64_t n_steps,
                        int64_t rec_every, int64_t n_rec, double *rec_s, double *acc, double *final) {
    double s[10], act[3] = {0.0, 0.0, 0.0}, ach[3];
    double cs[N_LOOPS][N_CS] = {{0.0}};
    const double *cpl[N_LOOPS];
    double h = ts / n_sub, psi_ref;
    int i, lp;
    for (lp = 0; lp < N_LOOPS; lp++) {
        cpl[lp] = ctl + lp * N_CP;
        double typ = cpl[lp][C_TYPE];
        if (typ == CT_DFFL) return -1;
        if ((typ == CT_FAPID || typ == CT_FLC) && cpl[lp][C_TABLE] == 0.0) return -2;
    }
    for (i = 0; i < 10; i++) s[i] = x0[i];
    for (i = 0; i < N_ACC; i++) acc[i] = 0.0;
    psi_ref = s[4];
    act[0] = a[A_INIT_U]; act[1] = a[A_INIT_D]; act[2] = a[A_INIT_R];
    double wave_t0 = d[D_PHASE_REF] != 0.0 ? -1.0 : 0.0;
    double prev_u = act[0], prev_q = plane_gain(a, s[5]) * act[1], prev_r = act[2];
    double prev_es = 0.0, prev_ed = 0.0, prev_ep = 0.0, prev_eh = 0.0;
    int64_t late_from = n_steps - (int64_t)((double)n_steps * 0.25); /* the late window: kernel.LATE_FRACTION */
    for (int64_t k = 0; k < n_steps; k++) {
        double t = (double)k * ts;
        const double *r = ref + k * N_REF;
        double theta_ref;
        /* guidance */
        if (g[G_MODE] == GUIDE_PURSUIT) {
            double dx = r[R_X] - s[0], dy = r[R_Y] - s[1];
            if (!(dx * dx + dy * dy < g[G_MIN_DIST] * g[G_MIN_DIST])) psi_ref = atan2(dy, dx);
        } else {
            psi_ref = r[R_PSI];
        }
        /* depth outer loop -> pitch reference */
        double e_depth = r[R_Z] - s[2];
        if (cpl[L_DEPTH][C_TYPE] != CT_OFF)
            theta_ref = loop_command(cpl[L_DEPTH], cs[L_DEPTH], b, e_depth, s[2], ts);
        else
            theta_ref = r[R_THETA];
        double e_speed = r[R_U] - s[5];
        double e_pitch = theta_ref - s[3];
        double e_head = wrap_angle(psi_ref - s[4]);
        double cmd_u = 0.0, cmd_q = 0.0, cmd_r = 0.0;
        if (cpl[L_SPEED][C_TYPE] != CT_OFF) cmd_u = loop_command(cpl[L_SPEED], cs[L_SPEED], b, e_speed, s[5], ts);
        if (cpl[L_PITCH][C_TYPE] != CT_OFF) cmd_q = loop_command(cpl[L_PITCH], cs[L_PITCH], b, e_pitch, s[3], ts);
        if (cpl[L_HEADING][C_TYPE] != CT_OFF)
            cmd_r = loop_command(cpl[L_HEADING], cs[L_HEADING], b, e_head, s[4], ts);
        /* actuators */
        double tu = clamp(cmd_u, -a[A_TAUU_MAX], a[A_TAUU_MAX]);
        double tr = clamp(cmd_r, -a[A_TAUR_MAX], a[A_TAUR_MAX]);
        double gq = plane_gain(a, s[5]);
        double dmax = a[A_DELTA_MAX], d_target;
        if (fabs(gq) > 1e-9)
            d_target = clamp(cmd_q / gq, -dmax, dmax);
        else
            d_target = cmd_q > 0 ? dmax : (cmd_q < 0 ? -dmax : 0.0);
        ach[0] = tu; ach[1] = gq * d_target; ach[2] = tr;
        act[0] = move(act[0], tu, a[A_LAG_U], a[A_RATE_U], ts);
        act[1] = move(act[1], d_target, a[A_LAG_D], a[A_RATE_D], ts);
        act[2] = move(act[2], tr, a[A_LAG_R], a[A_RATE_R], ts);
        double tau_u = act[0], tau_q = gq * act[1], tau_r = act[2];
        /* anti-windup with what the actuators could apply */
        if (cpl[L_SPEED][C_TYPE] != CT_OFF) loop_update(cpl[L_SPEED], cs[L_SPEED], ach[0], ts);
        if (cpl[L_PITCH][C_TYPE] != CT_OFF) loop_update(cpl[L_PITCH], cs[L_PITCH], ach[1], ts);
        if (cpl[L_HEADING][C_TYPE] != CT_OFF) loop_update(cpl[L_HEADING], cs[L_HEADING], ach[2], ts);
        if (cpl[L_DEPTH][C_TYPE] != CT_OFF) loop_update(cpl[L_DEPTH], cs[L_DEPTH], theta_ref, ts);
        /* metrics */
        acc[A_SSE + 0] += e_speed * e_speed;
        acc[A_SSE + 1] += e_depth * e_depth;
        acc[A_SSE + 2] += e_pitch * e_pitch;
        acc[A_SSE + 3] += e_head * e_head;
        if (k > 0) { /* exact integral of the linear interpolant between samples (auvtrack.integrals) */
            acc[A_IAE + 0] += abs_interval_integral(prev_es, e_speed, ts);
            acc[A_IAE + 1] += abs_interval_integral(prev_ed, e_depth, ts);
            acc[A_IAE + 2] += abs_interval_integral(prev_ep, e_pitch, ts);
            acc[A_IAE + 3] += abs_interval_integral(prev_eh, e_head, ts);
        }
        prev_es = e_speed; prev_ed = e_depth; prev_ep = e_pitch; prev_eh = e_head;
        acc[A_EFFORT + 0] += fabs(tau_u) * ts;
        acc[A_EFFORT + 1] += fabs(tau_q) * ts;
        acc[A_EFFORT + 2] += fabs(tau_r) * ts;
        acc[A_TV + 0] += fabs(tau_u - prev_u);
        acc[A_TV + 1] += fabs(tau_q - prev_q);
        acc[A_TV + 2] += fabs(tau_r - prev_r);
        prev_u = tau_u; prev_q = tau_q; prev_r = tau_r;
        if (fabs(ach[0]) >= a[A_TAUU_MAX]) acc[A_SAT + 0] += 1.0;
        if (fabs(ach[1]) >= fabs(plane_gain(a, s[5])) * a[A_DELTA_MAX] * (1.0 - 1e-12) && cmd_q != 0.0)
            acc[A_SAT + 1] += 1.0;
        if (fabs(ach[2]) >= a[A_TAUR_MAX]) acc[A_SAT + 2] += 1.0;
        double px = r[R_X] - s[0], py = r[R_Y] - s[1];
        double pos2 = px * px + py * py;
        acc[A_POS_SSE] += pos2;
        acc[A_POS_MAX] = fmax_(acc[A_POS_MAX], sqrt(pos2));
        acc[A_LAT_SSE] += py * py;
        double xt2 = 0.0;
        if ((int)g[G_PATH_KIND] != PATH_NONE) {
            double xt = s[1] - path_offset(g, s[0]);
            xt2 = xt * xt;
            acc[A_XT_SSE] += xt2;
            acc[A_SSE_3D] += xt2 + e_depth * e_depth;
        }
        acc[A_STEPS] += 1.0;
        if (k >= late_from) {
            acc[A_LATE_STEPS] += 1.0;
            acc[A_LATE_SSE_HEADING] += e_head * e_head;
            acc[A_LATE_SSE_TRACK] += xt2 + e_depth * e_depth;
        }
        if (n_rec > 0 && k % rec_every == 0 && k / rec_every < n_rec)
            for (i = 0; i < 10; i++) rec_s[(k / rec_every) * 10 + i] = s[i];
        /* integrate over the sample with the inputs held */
        if (wave_t0 < 0.0 && d[D_WAVE_ON] != 0.0 && d[D_X_MIN] <= s[0] && s[0] <= d[D_X_MAX]) wave_t0 = t;
        for (int j = 0; j < n_sub; j++) {
            rk4_step(t, s, h, tau_u, tau_q, tau_r, p, d, wave_t0);
            t += h;
        }
        if (diverged(s)) {
            acc[A_DIVERGED] = 1.0;
            acc[A_DIV_STEP] = (double)(k + 1);
            for (int64_t row = k / rec_every + 1; row < n_rec; row++)
                for (i = 0; i < 10; i++) rec_s[row * 10 + i] = NAN;
            break;
        }
    }
    for (i = 0; i < 10; i++) final[i] = s[i];
    return 0;
}

/* Sizes of the packed layouts this file assumes: N_PARAMS, N_ACT, N_DIST, N_CP, N_CS, N_REF, N_GUID, N_ACC. */
void cl_layout(int64_t *out) {
    out[0] = N_PARAMS; out[1] = N_ACT; out[2] = N_DIST; out[3] = N_CP;
    out[4] = N_CS; out[5] = N_REF; out[6] = N_GUID; out[7] = N_ACC;
}

/*
 * Run n scenarios one after the other (single thread). Arrays are C-contiguous float64 (ref_idx int64):
 * x0 (n,10), vp (n,N_PARAMS), act (n,N_ACT), ctl (n,4,N_CP), tables (S,gt,gt), in_range (S,2,2),
 * refs (R,ref_len,N_REF), ref_idx (n,), dist (n,N_DIST), guid (n,N_GUID), rec_s (n,n_rec,10) (n_rec may be 0),
 * acc (n,N_ACC), final (n,10). Returns 0, or a negative code for an unsupported loop (-1 DFFL, -2 exact fuzzy).
 */
int cl_run_batch(int64_t n, const double *x0, const double *vp, const double *act, const double *ctl,
                 const double *tables, int64_t gt, const double *in_range, const double *refs, int64_t ref_len,
                 const int64_t *ref_idx, const double *dist, const double *guid, double ts, int64_t n_sub,
                 int64_t n_steps, int64_t rec_every, int64_t n_rec, double *rec_s, double *acc, double *final) {
    bank_t b = {tables, in_range, gt};
    for (int64_t i = 0; i < n; i++) {
        int rc = simulate_one(x0 + 10 * i, vp + N_PARAMS * i, act + N_ACT * i, ctl + N_LOOPS * N_CP * i, &b,
                              refs + ref_idx[i] * ref_len * N_REF, dist + N_DIST * i, guid + N_GUID * i, ts,
                              (int)n_sub, n_steps, rec_every, n_rec, rec_s + n_rec * 10 * i, acc + N_ACC * i,
                              final + 10 * i);
        if (rc != 0) return rc;
    }
    return 0;
}
