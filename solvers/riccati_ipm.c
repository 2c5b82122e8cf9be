/* The structured QP solver of solvers/riccati.py in C (ocp-toolbox's own code): a primal-dual
 * interior point method (Mehrotra predictor-corrector, wide neighbourhood of the central path,
 * the best iterate kept, a final Newton step on the active set) whose Newton systems are solved
 * by a Riccati recursion over the stages. It is RiccatiQP._interior_point step for step, so
 * both give the same numbers to rounding.
 *
 * solvers/riccati_c.py prepends the sizes (RQ_N, RQ_NX, RQ_NU, RQ_NG, RQ_NGN), the settings
 * (RQ_TOL, RQ_MAX_ITER), the function name RQ_NAME and one front-end: RQ_STAGE (the stage
 * arrays of RiccatiQP.solve in) or RQ_CONIC (the sparse MPC QP of ocp.mpc.structured in
 * casadi.conic's buffers, with its index maps RQ_XI, RQ_UI, ...). Matrices are column-major,
 * stage by stage: M_k[i + rows * j]. The entry points have CasADi's external ABI
 * (name(arg, res, iw, w, mem), name_work, name_sparsity_in, ...): casadi.external loads the
 * library and generated code (MPC.export_c) calls it alike. All memory is the caller's w. */
#define RQ_BIG 1e19
#define RQ_FRACTION 0.995
#define RQ_KEEP_MU 1e-2
#define RQ_STALL 6
#define RQ_GAMMA 1e-3
#define RQ_POLISH_SLACK 1e-10
#define RQ_GUESS 1e-6
#define RQ_REFINE 1
#define RQ_CAT2(a, b) a##b
#define RQ_CAT(a, b) RQ_CAT2(a, b)
#define RQ_FN(suffix) RQ_CAT(RQ_NAME, suffix)

typedef struct {            /* the QP in stage form */
    double H[NW * NW * RQ_N], g[NW * RQ_N], A[NX * NX * RQ_N], B[NX * NU * RQ_N];
    double c[NX * RQ_N], x0[NX], HN[NX * NX], gN[NX];
    double C[RQ_NG * NW * RQ_N + 1], CN[RQ_NGN * NX + 1];
    double h[NT];           /* [ub; -lb; ug; -lg] per stage, then the terminal stage */
    unsigned char mask[NT]; /* finite rows (|h| < RQ_BIG) */
    int act[NT + 1];        /* the finite rows in order: the loops over rows visit these only */
    int stage_act[RQ_N + 2];   /* stage k's finite rows: act[stage_act[k] .. stage_act[k+1]) */
    double ABT[NW * NX * RQ_N];   /* [A_k B_k]^T */
    double scale;
    int n_act;
} rq_problem;

typedef struct {            /* an iterate */
    double W[NW * RQ_N], XN[NX], lam[NT], t[NT], pi[NX * (RQ_N + 1)];
} rq_point;

typedef struct {            /* a Newton direction (pi: the new multipliers) */
    double dW[NW * RQ_N], dXN[NX], dl[NT], dt[NT], pi[NX * (RQ_N + 1)];
} rq_step;

typedef struct {            /* the Riccati factors and stage scratch */
    double P[NX * NX * (RQ_N + 1)], p[NX * (RQ_N + 1)];
    double K[NU * NX * RQ_N], k[NU * RQ_N], L[NU * NU * RQ_N], Fux[NU * NX * RQ_N];
    double d[NX * RQ_N], rt[NT], rc[NT], gw[NT], sig[NT], inv_t[NT], grad0[NW * RQ_N + NX];
    double Ht[NW * NW], PAB[NX * NW], f[NW], tmp[NX];
} rq_work;

typedef struct {
    rq_problem pb;
    rq_point cur, best, trial;
    rq_step st;
    rq_work wk;
    double D[NX * RQ_N];    /* RQ_CONIC: the diagonal of the gap rows' next-state entries */
    double guess[NT];       /* the warm start's multipliers: row q guessed active if > 0 */
    unsigned char active[NT];   /* the warm start's active set */
    int iterations, warm, warm_solves;
    double residual;
} rq_memory;

/* ------------------------------------------------------------------ stage helpers */
static const double *rq_x(const rq_point *z, int k) { return k < RQ_N ? z->W + NW * k : z->XN; }

/* G w of every stage into out (NT). */
static void rq_gw_all(const rq_problem *pb, const double *W, const double *XN, double *out) {
    int k;
    for (k = 0; k < RQ_N; ++k)
        rq_gx(W + NW * k, pb->C + RQ_NG * NW * k, NW, RQ_NG, out + NI * k);
    rq_gx(XN, pb->CN, NX, RQ_NGN, out + NI * RQ_N);
}

/* d_k = A_k x_k + B_k u_k + c_k - x_{k+1} of the iterate z. */
static void rq_gaps(const rq_problem *pb, const rq_point *z, double *d) {
    int k, i;
    for (k = 0; k < RQ_N; ++k) {
        double *dk = d + NX * k;
        const double *xn = rq_x(z, k + 1);
        rq_mv(pb->A + NX * NX * k, z->W + NW * k, NX, NX, dk, 0);
        rq_mv(pb->B + NX * NU * k, z->W + NW * k + NX, NX, NU, dk, 1);
        for (i = 0; i < NX; ++i) dk[i] += pb->c[NX * k + i] - xn[i];
    }
}

/* ------------------------------------------------------------------ the Newton step */
/* At the iterate z: the gaps d, G w, the slack residuals rt = h - G w - t (finite rows) and
 * grad0 = H w + g of every stage (the terminal stage last): what the residual and both
 * Newton directions of an iteration share. */
static void rq_prepare(const rq_problem *pb, const rq_point *z, rq_work *wk) {
    int k, q, a;
    rq_gaps(pb, z, wk->d);
    rq_gw_all(pb, z->W, z->XN, wk->gw);
    for (a = 0; a < pb->n_act; ++a) {  /* the other rows' entries stay 0 (rq_solve) */
        q = pb->act[a];
        wk->rt[q] = pb->h[q] - wk->gw[q] - z->t[q];
        wk->inv_t[q] = 1.0 / z->t[q];    /* one division per row */
    }
    for (k = 0; k < RQ_N; ++k) {
        rq_mv(pb->H + NW * NW * k, z->W + NW * k, NW, NW, wk->grad0 + NW * k, 0);
        for (q = 0; q < NW; ++q) wk->grad0[NW * k + q] += pb->g[NW * k + q];
    }
    rq_mv(pb->HN, z->XN, NX, NX, wk->grad0 + NW * RQ_N, 0);
    for (q = 0; q < NX; ++q) wk->grad0[NW * RQ_N + q] += pb->gN[q];
}

/* The transposes [A_k B_k]^T (NW x NX) of every stage, once per solve (the products of the
 * factorisation are then column updates, which the compiler vectorises). */
static void rq_transpose_dynamics(rq_problem *pb) {
    int k, i, a;
    for (k = 0; k < RQ_N; ++k)
        for (a = 0; a < NX; ++a)
            for (i = 0; i < NW; ++i)
                pb->ABT[NW * NX * k + i + NW * a] = i < NX ? pb->A[NX * NX * k + a + NX * i]
                                                           : pb->B[NX * NU * k + a + NX * (i - NX)];
}

/* The Riccati factorisation of the Newton matrix at z (it depends on lam / t only, so the
 * predictor and the corrector share it): backwards from P_N, with F = Ht + [A B]^T P_{k+1}
 * [A B] (lower triangle), the factor L_k of Fuu, K_k = -Fuu^-1 Fux and
 * P_k = Fxx + Fux^T K_k. -1 when a stage's Fuu is not positive definite. */
RQ_HOT static int rq_factor(const rq_problem *pb, const rq_point *z, rq_work *wk) {
    int k, i, j, a, q;
    for (q = 0; q < pb->n_act; ++q) wk->sig[pb->act[q]] = z->lam[pb->act[q]] * wk->inv_t[pb->act[q]];
    rq_hess(pb->HN, pb->CN, wk->sig + NI * RQ_N, NX, RQ_NGN, wk->P + NX * NX * RQ_N);
    for (k = RQ_N - 1; k >= 0; --k) {
        const double *A = pb->A + NX * NX * k, *B = pb->B + NX * NU * k;
        const double *ABT = pb->ABT + NW * NX * k, *Pn = wk->P + NX * NX * (k + 1);
        double *P = wk->P + NX * NX * k, *K = wk->K + NU * NX * k, *L = wk->L + NU * NU * k;
        double *Fux = wk->Fux + NU * NX * k, *F = wk->Ht, *PAB = wk->PAB;
        rq_hess(pb->H + NW * NW * k, pb->C + RQ_NG * NW * k, wk->sig + NI * k, NW, RQ_NG, F);
        rq_pab(Pn, A, B, PAB);
        rq_f_update(ABT, PAB, F);           /* F = Ht + [A B]^T P_{k+1} [A B], lower */
        for (j = 0; j < NU; ++j)            /* Fuu (lower), Fux */
            for (i = j; i < NU; ++i) L[i + NU * j] = F[NX + i + NW * (NX + j)];
        for (j = 0; j < NX; ++j)
            for (i = 0; i < NU; ++i) Fux[i + NU * j] = F[NX + i + NW * j];
        if (rq_chol(L, NU)) return -1;
        for (j = 0; j < NU * NX; ++j) K[j] = -Fux[j];
        rq_chol_solve_columns(L, K);        /* K = -Fuu^-1 Fux */
        rq_schur(F, Fux, K, P);
    }
    return 0;
}

/* gh = grad0 + G^T (lam + (rc - lam rt) / t) of stage k, with rc = smu - t lam - corr
 * (finite rows) stored; n entries, ng rows (the other rows' rc stay 0: rq_solve). */
static void rq_stage_gradient(const rq_problem *pb, const rq_point *z, rq_work *wk,
                              const double *grad0, const double *C, int n, int ng, int k,
                              double smu, const double *corr, double *gh) {
    int i, a, ni = 2 * n + 2 * ng;
    double v[NIMAX];
    for (i = 0; i < ni; ++i) v[i] = 0.0;
    for (a = pb->stage_act[k]; a < pb->stage_act[k + 1]; ++a) {
        int q = pb->act[a];
        double lam = z->lam[q], t = z->t[q];
        double rc = smu - t * lam - (corr ? corr[q] : 0.0);
        wk->rc[q] = rc;
        v[q - NI * k] = lam + (rc - lam * wk->rt[q]) * wk->inv_t[q];
    }
    memcpy(gh, grad0, sizeof(double) * n);
    rq_gtv(v, C, n, ng, gh);
}

/* The Newton direction at z (rq_prepare and rq_factor done there) for the complementarity
 * target smu and corrector corr (NULL: 0) into st: the Riccati vector pass backwards, the
 * rollout from dx_0 = x0 - x_0, then the slack and multiplier steps. */
static void rq_direction(const rq_problem *pb, const rq_point *z, rq_work *wk, rq_step *st,
                         double smu, const double *corr) {
    int k, i, j;
    double dx[NX], gdw[NIMAX];
    rq_stage_gradient(pb, z, wk, wk->grad0 + NW * RQ_N, pb->CN, NX, RQ_NGN, RQ_N, smu,
                      corr, wk->p + NX * RQ_N);
    for (k = RQ_N - 1; k >= 0; --k) {
        const double *Fux = wk->Fux + NU * NX * k;
        double *p = wk->p + NX * k, *kk = wk->k + NU * k, *f = wk->f;
        rq_stage_gradient(pb, z, wk, wk->grad0 + NW * k, pb->C + RQ_NG * NW * k, NW, RQ_NG,
                          k, smu, corr, f);
        rq_mv(wk->P + NX * NX * (k + 1), wk->d + NX * k, NX, NX, wk->tmp, 0);
        for (i = 0; i < NX; ++i) wk->tmp[i] += wk->p[NX * (k + 1) + i];
        rq_mv(pb->ABT + NW * NX * k, wk->tmp, NW, NX, f, 1);   /* f += [A B]^T tmp */
        for (i = 0; i < NU; ++i) kk[i] = -f[NX + i];
        rq_chol_solve(wk->L + NU * NU * k, kk, NU);
        for (i = 0; i < NX; ++i) {
            double s = f[i];
            for (j = 0; j < NU; ++j) s += Fux[j + NU * i] * kk[j];
            p[i] = s;
        }
    }
    for (i = 0; i < NX; ++i) dx[i] = pb->x0[i] - z->W[i];
    for (k = 0; k <= RQ_N; ++k) {
        double *pik = st->pi + NX * k, *dw = k < RQ_N ? st->dW + NW * k : st->dXN;
        rq_mv(wk->P + NX * NX * k, dx, NX, NX, pik, 0);
        for (i = 0; i < NX; ++i) pik[i] += wk->p[NX * k + i];
        memcpy(dw, dx, sizeof dx);
        if (k == RQ_N) break;
        rq_mv(wk->K + NU * NX * k, dx, NU, NX, dw + NX, 0);
        for (i = 0; i < NU; ++i) dw[NX + i] += wk->k[NU * k + i];
        rq_mv(pb->A + NX * NX * k, dw, NX, NX, dx, 0);
        rq_mv(pb->B + NX * NU * k, dw + NX, NX, NU, dx, 1);
        for (i = 0; i < NX; ++i) dx[i] += wk->d[NX * k + i];
    }
    for (k = 0; k <= RQ_N; ++k) {       /* slack and multiplier steps (finite rows; the */
        int n = k < RQ_N ? NW : NX, ng = k < RQ_N ? RQ_NG : RQ_NGN, a;   /* others stay 0) */
        if (pb->stage_act[k] == pb->stage_act[k + 1]) continue;
        rq_gx(k < RQ_N ? st->dW + NW * k : st->dXN, k < RQ_N ? pb->C + RQ_NG * NW * k : pb->CN,
              n, ng, gdw);
        for (a = pb->stage_act[k]; a < pb->stage_act[k + 1]; ++a) {
            int q = pb->act[a];
            i = q - NI * k;
            st->dt[q] = wk->rt[q] - gdw[i];
            st->dl[q] = (z->lam[q] * gdw[i] + wk->rc[q] - z->lam[q] * wk->rt[q]) * wk->inv_t[q];
        }
    }
}

/* rq_prepare, rq_factor and rq_direction at z; -1 when the factorisation fails. */
static int rq_newton(const rq_problem *pb, const rq_point *z, rq_work *wk, rq_step *st,
                     double smu, const double *corr) {
    rq_prepare(pb, z, wk);
    if (rq_factor(pb, z, wk)) return -1;
    rq_direction(pb, z, wk, st, smu, corr);
    return 0;
}

/* max |stationarity|, |dynamics|, |x_0 - x0|, |h - G w - t| at z (rq_prepare done there;
 * NaN propagates). */
static double rq_residual(const rq_problem *pb, const rq_point *z, rq_work *wk) {
    int k, i;
    double m = 0.0, grad[NW], v[NIMAX];
    for (k = 0; k <= RQ_N; ++k) {
        int n = k < RQ_N ? NW : NX, ng = k < RQ_N ? RQ_NG : RQ_NGN, ni = 2 * n + 2 * ng;
        int o = NI * k;
        memcpy(grad, wk->grad0 + NW * k, sizeof(double) * n);
        for (i = 0; i < ni; ++i) v[i] = 0.0;
        for (i = pb->stage_act[k]; i < pb->stage_act[k + 1]; ++i)
            v[pb->act[i] - o] = z->lam[pb->act[i]];
        rq_gtv(v, k < RQ_N ? pb->C + RQ_NG * NW * k : pb->CN, n, ng, grad);
        if (k < RQ_N) {
            rq_mv(pb->ABT + NW * NX * k, z->pi + NX * (k + 1), NW, NX, grad, 1);
        }
        for (i = 0; i < NX; ++i) grad[i] -= z->pi[NX * k + i];
        m = rq_absmax(grad, n, m);
        m = rq_absmax(wk->rt + o, ni, m);
        if (k < RQ_N) m = rq_absmax(wk->d + NX * k, NX, m);
    }
    for (i = 0; i < NX; ++i) v[i] = pb->x0[i] - z->W[i];
    return rq_absmax(v, NX, m);
}


/* ------------------------------------------------------------------ the interior point */
static double rq_mu(const rq_problem *pb, const double *t, const double *lam) {
    int q;
    double s = 0.0;
    if (!pb->n_act) return 0.0;
    for (q = 0; q < pb->n_act; ++q) s += t[pb->act[q]] * lam[pb->act[q]];
    return s / pb->n_act;
}

/* The largest step in (0, 1] keeping t and lam positive, times fraction. */
static double rq_step_length(const rq_problem *pb, const double *t, const double *dt,
                             const double *lam, const double *dl, double fraction) {
    int a;
    double rt = INFINITY, rl = INFINITY, alpha = 1.0;
    for (a = 0; a < pb->n_act; ++a) {  /* -v/dv < r <=> -v > r dv for dv < 0: few divisions */
        int q = pb->act[a];     /* (the other rows do not move: dt = dl = 0) */
        if (dt[q] < 0 && -t[q] > rt * dt[q]) rt = -t[q] / dt[q];
        if (dl[q] < 0 && -lam[q] > rl * dl[q]) rl = -lam[q] / dl[q];
    }
    if (rt < INFINITY && fraction * rt < alpha) alpha = fraction * rt;
    if (rl < INFINITY && fraction * rl < alpha) alpha = fraction * rl;
    return alpha;
}

/* alpha shortened (by 0.8, at most 30 times) until t lam >= RQ_GAMMA mean(t lam). */
static double rq_neighbourhood(const rq_problem *pb, const double *t, const double *dt,
                               const double *lam, const double *dl, double alpha) {
    int it, a;
    if (!pb->n_act) return alpha;
    for (it = 0; it < 30; ++it) {
        double lo = INFINITY, sum = 0.0;
        for (a = 0; a < pb->n_act; ++a) {
            int q = pb->act[a];
            double prod = (t[q] + alpha * dt[q]) * (lam[q] + alpha * dl[q]);
            sum += prod;
            if (prod < lo) lo = prod;
        }
        if (lo >= RQ_GAMMA * (sum / pb->n_act)) break;
        alpha *= 0.8;
    }
    return alpha;
}

/* One Newton step at z on the rows flagged in active held as equalities (z->lam, z->t set by
 * rq_active_start), refined RQ_REFINE times (the step from the new point with the same
 * factors: the first step's rounding, ~eps lam / RQ_POLISH_SLACK in the multipliers, is
 * proportional to the step, the refinement's to its small remainder); z becomes the point,
 * with lam the active rows' new multipliers (0 elsewhere) and t the slacks h - G w of the
 * finite rows (1 elsewhere), both unclipped.
 * -1 when the factorisation fails. */
static int rq_active_step(rq_memory *m, rq_point *z, const unsigned char *active) {
    rq_problem *pb = &m->pb;
    int q, i, r;
    if (rq_newton(pb, z, &m->wk, &m->st, 0.0, NULL)) return -1;
    for (r = 0; r <= RQ_REFINE; ++r) {
        if (r) {    /* iterative refinement: the same system (factors) at the new point */
            rq_prepare(pb, z, &m->wk);
            rq_direction(pb, z, &m->wk, &m->st, 0.0, NULL);
        }
        for (i = 0; i < NW * RQ_N; ++i) z->W[i] += m->st.dW[i];
        for (i = 0; i < NX; ++i) z->XN[i] += m->st.dXN[i];
        memcpy(z->pi, m->st.pi, sizeof z->pi);
    }
    rq_gw_all(pb, z->W, z->XN, m->wk.gw);
    for (q = 0; q < NT; ++q) {
        z->lam[q] = active[q] ? z->lam[q] + m->st.dl[q] : 0.0;
        z->t[q] = pb->mask[q] ? pb->h[q] - m->wk.gw[q] : 1.0;
    }
    return 0;
}

/* The active rows of z held as equalities: multiplier max(lam[q], scale) (a barrier weight
 * lam / RQ_POLISH_SLACK ~ 1e10 scale), slack RQ_POLISH_SLACK; the others dropped (multiplier
 * 0, slack 1: they add nothing to the Newton step). */
static void rq_active_start(const rq_problem *pb, rq_point *z, const double *lam,
                            const unsigned char *active) {
    int q;
    for (q = 0; q < NT; ++q) {
        z->lam[q] = active[q] ? (lam[q] > pb->scale ? lam[q] : pb->scale) : 0.0;
        z->t[q] = active[q] ? RQ_POLISH_SLACK : 1.0;
    }
}

/* The interior point's stopping measure at z after rq_active_step, with multipliers and
 * slacks clipped at 0 in z: max(KKT residual / scale, mean t lam); INFINITY when a multiplier
 * or a slack is below -tol scale or not finite (the KKT conditions fail). */
static double rq_active_residual(rq_memory *m, rq_point *z) {
    rq_problem *pb = &m->pb;
    int q;
    double tol = RQ_TOL * pb->scale, mu = 0.0, res;
    for (q = 0; q < NT; ++q) {
        if (!isfinite(z->lam[q]) || !isfinite(z->t[q]) || z->lam[q] < -tol ||
            (pb->mask[q] && z->t[q] < -tol)) return INFINITY;
        z->lam[q] = z->lam[q] > 0.0 ? z->lam[q] : 0.0;
        z->t[q] = pb->mask[q] ? (z->t[q] > 0.0 ? z->t[q] : 0.0) : 1.0;
    }
    rq_prepare(pb, z, &m->wk);
    res = rq_residual(pb, z, &m->wk) / pb->scale;
    for (q = 0; q < pb->n_act; ++q) mu += z->t[pb->act[q]] * z->lam[pb->act[q]];
    mu /= pb->n_act > 0 ? pb->n_act : 1;
    res = res > mu || res != res ? res : mu;
    return res == res ? res : INFINITY;
}

/* One Newton step on the active set of m->best (see RiccatiQP._polish); kept in m->best
 * when its multipliers keep their signs, every row holds and the residual is no worse. */
static void rq_polish(rq_memory *m) {
    rq_problem *pb = &m->pb;
    rq_point *b = &m->best, *z = &m->trial;
    int q, any = 0;
    double res;
    *z = *b;
    for (q = 0; q < NT; ++q) {
        m->active[q] = pb->mask[q] && b->lam[q] > b->t[q];
        any |= m->active[q];
    }
    rq_active_start(pb, z, b->lam, m->active);
    if (!any || rq_active_step(m, z, m->active)) return;
    res = rq_active_residual(m, z);
    if (!(res <= (m->residual > RQ_TOL ? m->residual : RQ_TOL))) return;
    *b = *z;
    m->residual = res;
}

/* The warm start (see RiccatiQP._warm): the equality-constrained QP on the guessed active set
 * (rows with guess > RQ_GUESS scale) from w = 0, then up to RQ_WARM_STEPS - 1 active-set
 * corrections (the row with the most negative multiplier below -tol dropped and the row
 * violated most, by more than tol, added; found on the unclipped point, before
 * rq_active_residual clips it); 1 with the answer in m->best when a step passes the interior
 * point's stopping test (rq_active_residual <= RQ_TOL), else 0 (the interior point runs
 * cold). */
static int rq_warm(rq_memory *m) {
    rq_problem *pb = &m->pb;
    rq_point *z = &m->trial;
    int q, s, drop, add;
    double tol = RQ_TOL * pb->scale, res;
    memset(z, 0, sizeof *z);
    for (q = 0; q < NT; ++q) m->active[q] = pb->mask[q] && m->guess[q] > RQ_GUESS * pb->scale;
    rq_active_start(pb, z, m->guess, m->active);
    for (s = 0; s < RQ_WARM_STEPS; ++s) {
        ++m->warm_solves;
        if (rq_active_step(m, z, m->active)) return 0;
        drop = add = -1;    /* the next active set, from the unclipped point */
        for (q = 0; q < pb->n_act; ++q) {
            int r = pb->act[q];
            if (m->active[r] && z->lam[r] < -tol && (drop < 0 || z->lam[r] < z->lam[drop]))
                drop = r;
            if (!m->active[r] && z->t[r] < -tol && (add < 0 || z->t[r] < z->t[add])) add = r;
        }
        res = rq_active_residual(m, z);
        if (res <= RQ_TOL) {
            m->best = *z;
            m->residual = res;
            return 1;
        }
        if (drop < 0 && add < 0) return 0;
        if (drop >= 0) m->active[drop] = 0;
        if (add >= 0) m->active[add] = 1;
        rq_active_start(pb, z, z->lam, m->active);
    }
    return 0;
}

/* Finish the problem's setup (mask, scale) and solve; the answer is m->best. */
static void rq_solve(rq_memory *m) {
    rq_problem *pb = &m->pb;
    rq_point *z = &m->cur;
    rq_step *st = &m->st;
    int q, i, it, best_it = 0;
    double big = 0.0;
    pb->n_act = 0;
    for (q = 0; q < NT; ++q) {
        if (q % NI == 0 && q / NI <= RQ_N) pb->stage_act[q / NI] = pb->n_act;
        pb->mask[q] = fabs(pb->h[q]) < RQ_BIG;
        if (pb->mask[q]) pb->act[pb->n_act++] = q;
        if (pb->mask[q] && fabs(pb->h[q]) > big) big = fabs(pb->h[q]);
    }
    pb->stage_act[RQ_N + 1] = pb->n_act;
    memset(m->wk.rt, 0, sizeof m->wk.rt);      /* the entries of the rows that do not exist: */
    memset(m->wk.inv_t, 0, sizeof m->wk.inv_t);    /* never written in the iterations */
    memset(m->wk.rc, 0, sizeof m->wk.rc);
    memset(m->wk.sig, 0, sizeof m->wk.sig);
    memset(st->dt, 0, sizeof st->dt);
    memset(st->dl, 0, sizeof st->dl);
    big = rq_absmax(pb->g, NW * RQ_N, big);
    big = rq_absmax(pb->gN, NX, big);
    pb->scale = 1.0 + big;
    rq_transpose_dynamics(pb);
    m->iterations = m->warm = m->warm_solves = 0;
    if (RQ_WARM_STEPS > 0 && rq_warm(m)) {
        m->warm = 1;
        return;
    }
    memset(z, 0, sizeof *z);
    rq_gw_all(pb, z->W, z->XN, m->wk.gw);
    for (q = 0; q < NT; ++q) {
        double s = pb->h[q] - m->wk.gw[q];
        z->t[q] = pb->mask[q] ? (s > 1.0 ? s : 1.0) : 1.0;
        z->lam[q] = pb->mask[q] ? 1.0 : 0.0;
    }
    m->residual = INFINITY;
    m->best = *z;
    for (it = 0; it <= RQ_MAX_ITER; ++it) {
        double mu = rq_mu(pb, z->t, z->lam), res, residual, a_aff, mu_aff, sigma, target, alpha;
        double corr[NT];
        rq_prepare(pb, z, &m->wk);
        if (rq_factor(pb, z, &m->wk)) break;
        rq_direction(pb, z, &m->wk, st, 0.0, NULL);     /* the affine (predictor) step */
        res = rq_residual(pb, z, &m->wk) / pb->scale;
        residual = res > mu || res != res ? res : mu;
        if (residual < m->residual) { m->residual = residual; best_it = it; m->best = *z; }
        if (residual <= RQ_TOL || it == RQ_MAX_ITER || it - best_it > RQ_STALL) break;
        a_aff = rq_step_length(pb, z->t, st->dt, z->lam, st->dl, 1.0);
        mu_aff = 0.0;
        if (pb->n_act) {
            for (i = 0; i < pb->n_act; ++i) {
                q = pb->act[i];
                mu_aff += (z->t[q] + a_aff * st->dt[q]) * (z->lam[q] + a_aff * st->dl[q]);
            }
            mu_aff /= pb->n_act;
        }
        sigma = mu > 0 ? pow(mu_aff / mu, 3) : 0.0;
        target = sigma * mu > RQ_KEEP_MU * res ? sigma * mu : RQ_KEEP_MU * res;
        for (i = 0; i < pb->n_act; ++i) corr[pb->act[i]] = st->dt[pb->act[i]] * st->dl[pb->act[i]];
        rq_direction(pb, z, &m->wk, st, target, corr);  /* the corrector, same factors */
        alpha = rq_neighbourhood(pb, z->t, st->dt, z->lam, st->dl,
                                 rq_step_length(pb, z->t, st->dt, z->lam, st->dl, RQ_FRACTION));
        for (i = 0; i < NW * RQ_N; ++i) z->W[i] += alpha * st->dW[i];
        for (i = 0; i < NX; ++i) z->XN[i] += alpha * st->dXN[i];
        for (i = 0; i < pb->n_act; ++i) {   /* the other rows do not move */
            q = pb->act[i];
            z->t[q] += alpha * st->dt[q];
            z->lam[q] += alpha * st->dl[q];
        }
        for (i = 0; i < NX * (RQ_N + 1); ++i) z->pi[i] += alpha * (st->pi[i] - z->pi[i]);
    }
    m->iterations = it > RQ_MAX_ITER ? RQ_MAX_ITER : it;
    rq_polish(m);
}

/* h of one stage from its bounds: [ub; -lb; ug; -lg]. */
static void rq_stage_h(double *h, const double *lb, const double *ub, const double *lg,
                       const double *ug, int n, int ng) {
    int i;
    for (i = 0; i < n; ++i) { h[i] = ub[i]; h[n + i] = -lb[i]; }
    for (i = 0; i < ng; ++i) { h[2 * n + i] = ug[i]; h[2 * n + ng + i] = -lg[i]; }
}

static void rq_stats(const rq_memory *m, double *stats) {
    stats[0] = m->iterations;
    stats[1] = m->residual <= RQ_TOL;
    stats[2] = m->residual;
    stats[3] = m->warm;
    stats[4] = m->warm_solves;
}
