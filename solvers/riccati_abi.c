/* The entry points of solvers/riccati_ipm.c (appended to it by solvers/riccati_c.py):
 * CasADi's external ABI and the two front-ends, RQ_STAGE and RQ_CONIC. */
/* ------------------------------------------------------------------ CasADi's external ABI */
static const char *rq_names_in[] = RQ_NAMES_IN;
static const char *rq_names_out[] = RQ_NAMES_OUT;
static const casadi_int rq_sizes_in[] = RQ_SIZES_IN;
static const casadi_int rq_sizes_out[] = RQ_SIZES_OUT;
static casadi_int rq_sp[3];

#define RQ_N_IN ((casadi_int)(sizeof rq_sizes_in / sizeof rq_sizes_in[0]))
#define RQ_N_OUT ((casadi_int)(sizeof rq_sizes_out / sizeof rq_sizes_out[0]))

casadi_int RQ_FN(_n_in)(void) { return RQ_N_IN; }
casadi_int RQ_FN(_n_out)(void) { return RQ_N_OUT; }
const char *RQ_FN(_name_in)(casadi_int i) { return i >= 0 && i < RQ_N_IN ? rq_names_in[i] : 0; }
const char *RQ_FN(_name_out)(casadi_int i) {
    return i >= 0 && i < RQ_N_OUT ? rq_names_out[i] : 0;
}

/* Dense column vectors {rows, 1, 1} (not reentrant: CasADi copies the pattern at once). */
const casadi_int *RQ_FN(_sparsity_in)(casadi_int i) {
    if (i < 0 || i >= RQ_N_IN) return 0;
    rq_sp[0] = rq_sizes_in[i]; rq_sp[1] = 1; rq_sp[2] = 1;
    return rq_sp;
}
const casadi_int *RQ_FN(_sparsity_out)(casadi_int i) {
    if (i < 0 || i >= RQ_N_OUT) return 0;
    rq_sp[0] = rq_sizes_out[i]; rq_sp[1] = 1; rq_sp[2] = 1;
    return rq_sp;
}

int RQ_FN(_work)(casadi_int *sz_arg, casadi_int *sz_res, casadi_int *sz_iw, casadi_int *sz_w) {
    if (sz_arg) *sz_arg = RQ_N_IN;
    if (sz_res) *sz_res = RQ_N_OUT;
    if (sz_iw) *sz_iw = 0;
    if (sz_w) *sz_w = (casadi_int)(sizeof(rq_memory) / sizeof(double)) + 1;
    return 0;
}

int RQ_FN(_checkout)(void) { return 0; }
void RQ_FN(_release)(int mem) { (void)mem; }
void RQ_FN(_incref)(void) {}
void RQ_FN(_decref)(void) {}

#ifdef RQ_STAGE
/* Entry j of input i (0 for a null input: CasADi passes NULL for structural zeros). */
static double rq_in(const casadi_real **arg, int i, int j) { return arg[i] ? arg[i][j] : 0.0; }

static void rq_copy_in(const casadi_real **arg, int i, double *dst, int n) {
    int j;
    for (j = 0; j < n; ++j) dst[j] = rq_in(arg, i, j);
}

/* Inputs: H g HN gN A B c x0 lb ub lbN ubN C lg ug CN lgN ugN (RiccatiQP.solve's arrays,
 * column-major stage blocks) and lam0 (NT: the warm start's multiplier guess, rows > 0 guessed
 * active); outputs: W (NW N) XN (NX) pi (NX (N+1)) lam (NT) stats (5). */
int RQ_NAME(const casadi_real **arg, casadi_real **res, casadi_int *iw, casadi_real *w, int mem) {
    rq_memory *m = (rq_memory *)w;
    rq_problem *pb = &m->pb;
    double lb[NW], ub[NW], lg[RQ_NG + 1], ug[RQ_NG + 1], lgN[RQ_NGN + 1], ugN[RQ_NGN + 1];
    int k, i;
    (void)iw; (void)mem;
    rq_copy_in(arg, 0, pb->H, NW * NW * RQ_N);
    rq_copy_in(arg, 1, pb->g, NW * RQ_N);
    rq_copy_in(arg, 2, pb->HN, NX * NX);
    rq_copy_in(arg, 3, pb->gN, NX);
    rq_copy_in(arg, 4, pb->A, NX * NX * RQ_N);
    rq_copy_in(arg, 5, pb->B, NX * NU * RQ_N);
    rq_copy_in(arg, 6, pb->c, NX * RQ_N);
    rq_copy_in(arg, 7, pb->x0, NX);
    rq_copy_in(arg, 12, pb->C, RQ_NG * NW * RQ_N);
    rq_copy_in(arg, 15, pb->CN, RQ_NGN * NX);
    for (k = 0; k < RQ_N; ++k) {
        for (i = 0; i < NW; ++i) { lb[i] = rq_in(arg, 8, NW * k + i); ub[i] = rq_in(arg, 9, NW * k + i); }
        for (i = 0; i < RQ_NG; ++i) {
            lg[i] = rq_in(arg, 13, RQ_NG * k + i); ug[i] = rq_in(arg, 14, RQ_NG * k + i);
        }
        rq_stage_h(pb->h + NI * k, lb, ub, lg, ug, NW, RQ_NG);
    }
    for (i = 0; i < NX; ++i) { lb[i] = rq_in(arg, 10, i); ub[i] = rq_in(arg, 11, i); }
    for (i = 0; i < RQ_NGN; ++i) { lgN[i] = rq_in(arg, 16, i); ugN[i] = rq_in(arg, 17, i); }
    rq_stage_h(pb->h + NI * RQ_N, lb, ub, lgN, ugN, NX, RQ_NGN);
    rq_copy_in(arg, 18, m->guess, NT);
    rq_solve(m);
    if (res[0]) memcpy(res[0], m->best.W, sizeof m->best.W);
    if (res[1]) memcpy(res[1], m->best.XN, sizeof m->best.XN);
    if (res[2]) memcpy(res[2], m->best.pi, sizeof m->best.pi);
    if (res[3]) memcpy(res[3], m->best.lam, sizeof m->best.lam);
    if (res[4]) rq_stats(m, res[4]);
    return 0;
}
#endif

#ifdef RQ_CONIC
/* Inputs: casadi.conic's h (RQ_NH nonzeros), g (RQ_NZ), a (RQ_NAZ nonzeros), lba, uba (RQ_NA),
 * lbx, ubx, lam_x0 (RQ_NZ), lam_a0 (RQ_NA) of the sparse MPC QP (lam_x0, lam_a0: the warm
 * start's guess in CasADi's conventions, > 0 an upper bound, < 0 a lower bound active);
 * outputs: x, lam_a, lam_x in CasADi's conventions (H x + g + A^T lam_a + lam_x = 0) and
 * stats (5). The maps (-1: a structural zero) put the
 * nonzeros into the stage form, as ocp.mpc.structured.StructuredQP.stage_data does. */
static double rq_at(const casadi_real *v, int idx) { return idx < 0 || !v ? 0.0 : v[idx]; }

/* The warm start's guess in the stage rows [ub; -lb; ug; -lg] from CasADi's signed
 * multipliers lam_x (of the variables), lam_a (of the rows): +v on the upper row, -v on the
 * lower one (the fixed x_0 and the gap rows have no inequality rows). */
static void rq_conic_guess(double *guess, const casadi_real *lam_x, const casadi_real *lam_a) {
    int k, i;
    for (k = 0; k <= RQ_N; ++k) {
        int n = k < RQ_N ? NW : NX, ng = k < RQ_N ? RQ_NG : RQ_NGN;
        double *gq = guess + NI * k;
        for (i = 0; i < n; ++i) {
            int z = i < NX ? RQ_XI[NX * k + i] : RQ_UI[NU * k + i - NX];
            double v = k == 0 && i < NX ? 0.0 : rq_at(lam_x, z);
            gq[i] = v;
            gq[n + i] = -v;
        }
        for (i = 0; i < ng; ++i) {
            int r = RQ_LIN[RQ_NGL * k + i];
            double v = r < 0 ? 0.0 : rq_at(lam_a, r);
            gq[2 * n + i] = v;
            gq[2 * n + ng + i] = -v;
        }
    }
}

static void rq_conic_in(rq_memory *m, const casadi_real **arg) {
    rq_problem *pb = &m->pb;
    const casadi_real *h = arg[0], *g = arg[1], *a = arg[2], *lba = arg[3], *uba = arg[4];
    const casadi_real *lbx = arg[5], *ubx = arg[6];
    double lb[NW], ub[NW], lg[RQ_NGL], ug[RQ_NGL];
    int k, i, j;
    rq_conic_guess(m->guess, arg[7], arg[8]);
    for (k = 0; k < RQ_N; ++k) {
        const int *wk_x = RQ_XI + NX * k, *wk_u = RQ_UI + NU * k;
        double *D = m->D + NX * k;
        for (i = 0; i < NW * NW; ++i) pb->H[NW * NW * k + i] = rq_at(h, RQ_HMAP[NW * NW * k + i]);
        for (i = 0; i < NW; ++i) {
            int z = i < NX ? wk_x[i] : wk_u[i - NX];
            pb->g[NW * k + i] = rq_at(g, z);
            lb[i] = k == 0 && i < NX ? -INFINITY : rq_at(lbx, z);
            ub[i] = k == 0 && i < NX ? INFINITY : rq_at(ubx, z);
        }
        for (i = 0; i < NX; ++i) {
            D[i] = rq_at(a, RQ_DMAP[NX * k + i]);
            pb->c[NX * k + i] = rq_at(lba, RQ_GAP[NX * k + i]) / D[i];
        }
        for (j = 0; j < NX; ++j)
            for (i = 0; i < NX; ++i)
                pb->A[NX * NX * k + i + NX * j] = -rq_at(a, RQ_AMAP[NX * NX * k + i + NX * j]) / D[i];
        for (j = 0; j < NU; ++j)
            for (i = 0; i < NX; ++i)
                pb->B[NX * NU * k + i + NX * j] = -rq_at(a, RQ_BMAP[NX * NU * k + i + NX * j]) / D[i];
        for (i = 0; i < RQ_NG * NW; ++i) pb->C[RQ_NG * NW * k + i] = rq_at(a, RQ_CMAP[RQ_NG * NW * k + i]);
        for (i = 0; i < RQ_NG; ++i) {
            int r = RQ_LIN[RQ_NGL * k + i];
            lg[i] = r < 0 ? -INFINITY : rq_at(lba, r);
            ug[i] = r < 0 ? INFINITY : rq_at(uba, r);
        }
        rq_stage_h(pb->h + NI * k, lb, ub, lg, ug, NW, RQ_NG);
    }
    for (i = 0; i < NX; ++i) {
        int z = RQ_XI[NX * RQ_N + i];
        pb->x0[i] = rq_at(lbx, RQ_XI[i]);
        pb->gN[i] = rq_at(g, z);
        lb[i] = rq_at(lbx, z);
        ub[i] = rq_at(ubx, z);
    }
    for (i = 0; i < NX * NX; ++i) pb->HN[i] = rq_at(h, RQ_HNMAP[i]);
    for (i = 0; i < RQ_NGN * NX; ++i) pb->CN[i] = rq_at(a, RQ_CNMAP[i]);
    for (i = 0; i < RQ_NGN; ++i) {
        int r = RQ_LIN[RQ_NGL * RQ_N + i];
        lg[i] = rq_at(lba, r);
        ug[i] = rq_at(uba, r);
    }
    rq_stage_h(pb->h + NI * RQ_N, lb, ub, lg, ug, NX, RQ_NGN);
}

/* The answer in the sparse QP's variables and CasADi's multiplier conventions. */
static void rq_conic_out(const rq_memory *m, casadi_real *x, casadi_real *lam_a,
                         casadi_real *lam_x) {
    const rq_point *b = &m->best;
    int k, i;
    if (x) memset(x, 0, sizeof(double) * RQ_NZ);
    if (lam_x) memset(lam_x, 0, sizeof(double) * RQ_NZ);
    if (lam_a) memset(lam_a, 0, sizeof(double) * RQ_NA);
    for (k = 0; k <= RQ_N; ++k) {
        int n = k < RQ_N ? NW : NX, ng = k < RQ_N ? RQ_NG : RQ_NGN;
        const double *lam = b->lam + NI * k;
        for (i = 0; i < n; ++i) {
            int z = i < NX ? RQ_XI[NX * k + i] : RQ_UI[NU * k + i - NX];
            if (x) x[z] = k < RQ_N ? b->W[NW * k + i] : b->XN[i];
            if (lam_x && (k > 0 || i >= NX)) lam_x[z] = lam[i] - lam[n + i];
        }
        if (lam_a) {
            for (i = 0; i < ng; ++i) {
                int r = RQ_LIN[RQ_NGL * k + i];
                if (r >= 0) lam_a[r] = lam[2 * n + i] - lam[2 * n + ng + i];
            }
            if (k < RQ_N)
                for (i = 0; i < NX; ++i)
                    lam_a[RQ_GAP[NX * k + i]] = -b->pi[NX * (k + 1) + i] / m->D[NX * k + i];
        }
    }
    if (lam_x) for (i = 0; i < NX; ++i) lam_x[RQ_XI[i]] = -b->pi[i];
}

int RQ_NAME(const casadi_real **arg, casadi_real **res, casadi_int *iw, casadi_real *w, int mem) {
    rq_memory *m = (rq_memory *)w;
    (void)iw; (void)mem;
    rq_conic_in(m, arg);
    rq_solve(m);
    rq_conic_out(m, res[0], res[1], res[2]);
    if (res[3]) rq_stats(m, res[3]);
    return 0;
}
#endif
