/* bench_levitation.c - the levitated H-drive demo (examples/levitation) in simulated seconds
 * per wall second: RK4 at dt 1e-4 (80 Hz bearings, 200 Hz servo) over the whole default
 * profile, each of the three feed-forward cases, without recording; and what one stage
 * costs: forward dynamics (ABA) and the controller (one or two RNEA calls). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <mbd_sim.h>

#include "levitation/levitation.h"
#include "timing.h"

static void profile_reference(void *ctx, double t, double *q, double *qd, double *qdd)
{
    hdrive_profile_eval(ctx, t, q, qd, qdd);
}

typedef struct stage_ctx {
    const mbd_model *m;
    mbd_data *d;
    lev_controller *c;
    const hdrive_profile *prof;
    double q[64][HDRIVE_NQ], qd[64][HDRIVE_NQ], t[64];
} stage_ctx;

static volatile double sink;

static void time_aba(void *ctx, int k)
{
    stage_ctx *s = ctx;
    double tau[HDRIVE_NQ] = {0}, qdd[HDRIVE_NQ];
    tau[2] = 49.2;
    mbd_forward_dynamics(s->m, s->d, s->q[k], s->qd[k], tau, NULL, 0, qdd);
    sink = qdd[0];
}

static void time_control(void *ctx, int k)
{
    stage_ctx *s = ctx;
    double tau[HDRIVE_NQ] = {0};
    mbd_load l;
    int nl = 0;
    lev_control(s->c, s->t[k], s->q[k], s->qd[k], tau, &l, &nl);
    sink = tau[0];
}

int main(void)
{
    hdrive_params p;
    hdrive_default_params(&p);
    hdrive_profile prof;
    hdrive_profile_default(&prof);
    lev_settings s;
    lev_settings_default(&s);
    const double T = hdrive_profile_duration(&prof);
    FILE *csv = bench_csv_open("levitation.csv");
    if (csv)
        fprintf(csv, "case,simulated_s,dt,steps,wall_s,sim_s_per_wall_s,ns_per_step\n");
    printf("levitated H-drive: %.4g s profile, RK4 dt %g (%ld steps), best of 5 runs\n", T,
           s.dt, lround(T / s.dt));
    printf("  %-9s %10s %14s %12s\n", "case", "wall [s]", "sim s / wall s", "ns / step");
    int rc = 0;
    /* the cases up to the perturbed model's: the identified model's feed-forward costs the
       same per step */
    for (int which = 0; which <= LEV_CASE_FF_MODEL; which++) {
        mbd_model *plant = NULL, *ff = NULL;
        hdrive_params pe = p;
        if (which == LEV_CASE_FF_MODEL)
            lev_perturb_params(&p, s.model_error, s.error_seed, &pe);
        if (hdrive_build_model(&p, &plant) < 0 ||
            (which != LEV_CASE_NO_FF && hdrive_build_model(&pe, &ff) < 0)) {
            printf("model: %s\n", mbd_last_message());
            return 1;
        }
        double q0[HDRIVE_NQ], qd0[HDRIVE_NQ], qdes[HDRIVE_NQ];
        hdrive_profile_eval(&prof, 0.0, q0, qd0, NULL);
        lev_hdrive_design_pose(&prof, qdes);
        lev_controller c;
        if (lev_controller_init(&c, plant, ff, &s, q0, qdes, profile_reference, &prof) < 0) {
            printf("controller: %s\n", mbd_last_message());
            return 1;
        }
        mbd_sim_options o = mbd_sim_default_options();
        o.integrator = MBD_INTEGRATOR_RK4;
        o.dt = s.dt;
        o.control = lev_control;
        o.user = &c;
        mbd_sim *sim = mbd_sim_create(plant, &o);
        if (!sim) {
            printf("sim: %s\n", mbd_last_message());
            return 1;
        }
        double best = INFINITY, peak = 0.0;
        long steps = 0;
        for (int rep = 0; rep < 5; rep++) {
            double t = 0.0, q[HDRIVE_NQ], qd[HDRIVE_NQ];
            memcpy(q, q0, sizeof q);
            memcpy(qd, qd0, sizeof qd);
            long before;
            mbd_sim_stats(sim, &before, NULL, NULL);
            const double t0 = bench_now_ns();
            const int st = mbd_sim_run(sim, &t, T, q, qd);
            const double t1 = bench_now_ns();
            long after;
            mbd_sim_stats(sim, &after, NULL, NULL);
            steps = after - before;
            if (st != MBD_OK) {
                printf("run failed: %s\n", mbd_last_message());
                rc = 1;
            }
            best = fmin(best, t1 - t0);
            peak = fabs(q[HDRIVE_THETA]);
        }
        const double wall = best * 1e-9;
        printf("  %-9s %10.4f %14.2f %12.0f   (final |theta_p| %.3g rad)\n",
               lev_case_name((lev_case)which), wall, T / wall, best / (double)steps, peak);
        if (csv)
            fprintf(csv, "%s,%.6g,%g,%ld,%.6f,%.4f,%.1f\n", lev_case_name((lev_case)which), T,
                    s.dt, steps, wall, T / wall, best / (double)steps);

        /* one stage's parts, on states spread over the profile */
        if (which == LEV_CASE_FF_EXACT) {
            static stage_ctx sc;
            sc.m = plant;
            sc.d = mbd_data_create(plant);
            sc.c = &c;
            sc.prof = &prof;
            for (int k = 0; k < 64; k++) {
                sc.t[k] = T * k / 63.0;
                hdrive_profile_eval(&prof, sc.t[k], sc.q[k], sc.qd[k], NULL);
                sc.q[k][HDRIVE_THETA] += 1e-5;   /* a platform off its pose, like in flight */
            }
            const bench_result a = bench_run(time_aba, &sc, 64, 20.0, 11);
            const bench_result b = bench_run(time_control, &sc, 64, 20.0, 11);
            printf("  per stage: forward dynamics (ABA) %.0f ns, controller with feed-forward "
                   "(2 RNEA + profile) %.0f ns; 4 stages per step\n",
                   a.median_ns, b.median_ns);
            mbd_data_free(sc.d);
        }
        mbd_sim_free(sim);
        lev_controller_free(&c);
        mbd_model_free(ff);
        mbd_model_free(plant);
    }
    if (csv && bench_csv_close(csv, "levitation.csv") == 0)
        printf("results written to levitation.csv in the bench build folder\n");
    return rc;
}
