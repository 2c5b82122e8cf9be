/* P2 of benchmarks/PROBLEMS.md in C, without Python: the cart-pole stabilised from 0.2 rad off
 * upright by the MPC exported by examples/c_export/cartpole_export.py (library "cartpole"),
 * 100 closed-loop steps of 0.05 s against the plant simulated by the generated RK4 model
 * function (10 substeps per period). Prints the closed-loop cost
 * sum_{k<100} (x_k - x_ref)' Q (x_k - x_ref) + R u_k^2, Q = diag(1, 10, 0.1, 0.1), R = 0.01,
 * the final error ||x_100 - x_ref||, the fallback steps, the QP solves and those answered by
 * the structured solver's warm start (the previous step's active set), and the median / max
 * step time after the first step (s).
 *
 * Build: cc -O2 -I<export folder> main.c <export folder>/cartpole*.c -lm -o p2_loop */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "cartpole.h"

#define PI 3.14159265358979323846

#define STEPS 100

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int by_value(const void *a, const void *b) {
    double d = *(const double *)a - *(const double *)b;
    return (d > 0) - (d < 0);
}

int main(void) {
    const double x_ref[CARTPOLE_NX] = {0.0, PI, 0.0, 0.0};
    const double q[CARTPOLE_NX] = {1.0, 10.0, 0.1, 0.1};
    const double r = 0.01;
    double x[CARTPOLE_NX] = {0.0, PI - 0.2, 0.0, 0.0}, x_next[CARTPOLE_NX];
    double ref[(CARTPOLE_N + 1) * CARTPOLE_NR], u[CARTPOLE_NU];
    double cost = 0.0, err = 0.0, step_s[STEPS], t0;
    int k, i, flag, fallbacks = 0;

    for (k = 0; k <= CARTPOLE_N; ++k)          /* the reference, constant over the horizon */
        for (i = 0; i < CARTPOLE_NR; ++i) ref[k * CARTPOLE_NR + i] = x_ref[i];
    if (cartpole_init()) return 2;
    for (k = 0; k < STEPS; ++k) {
        t0 = now();
        flag = cartpole_step(x, ref, u);
        step_s[k] = now() - t0;
        if (flag < 0) { fprintf(stderr, "step %d: error %d\n", k, flag); return 3; }
        fallbacks += flag;
        for (i = 0; i < CARTPOLE_NX; ++i) cost += q[i] * (x[i] - x_ref[i]) * (x[i] - x_ref[i]);
        cost += r * u[0] * u[0];
        if (cartpole_simulate(x, u, x_next)) return 4;
        for (i = 0; i < CARTPOLE_NX; ++i) x[i] = x_next[i];
    }
    for (i = 0; i < CARTPOLE_NX; ++i) err += (x[i] - x_ref[i]) * (x[i] - x_ref[i]);
    printf("closed_loop_cost %.17g\n", cost);
    printf("final_error %.17g\n", sqrt(err));
    printf("fallbacks %d\n", fallbacks);
    printf("qp_solves %ld\n", cartpole_qp_solves());
    printf("qp_warm_solves %ld\n", cartpole_qp_warm_solves());
    qsort(step_s + 1, STEPS - 1, sizeof(double), by_value);   /* after the first (cold) step */
    printf("step_median_s %.9g\n", step_s[STEPS / 2]);
    printf("step_max_s %.9g\n", step_s[STEPS - 1]);
    return 0;
}
