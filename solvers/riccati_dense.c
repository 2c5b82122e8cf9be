/* The dense kernels of the structured QP solver (ocp-toolbox's own code), first of the C files
 * that solvers/riccati_c.py concatenates after its generated prelude (the sizes RQ_N, RQ_NX,
 * RQ_NU, RQ_NG, RQ_NGN): the shared definitions, the stage products, the small Cholesky
 * factorisations and solves, and the factorisation's matrix products. Matrices column-major.
 * riccati_ipm.c (the interior point) and riccati_abi.c (the entry points) follow. */
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("O3", "unroll-loops")   /* measured: 1.4x -O2 (small fixed-size loops) */
#endif
#include <math.h>
#include <string.h>

#ifndef casadi_real
#define casadi_real double
#endif
#ifndef casadi_int
#define casadi_int long long int
#endif

#define NX RQ_NX
#define NU RQ_NU
#define NW (RQ_NX + RQ_NU)
#define NI (2 * NW + 2 * RQ_NG)
#define NIN (2 * RQ_NX + 2 * RQ_NGN)
#define NT (RQ_N * NI + NIN)
#define NIMAX (NI > NIN ? NI : NIN)
#if defined(__STDC_VERSION__) && __STDC_VERSION__ >= 199901L
#define RQ_RESTRICT restrict
#else
#define RQ_RESTRICT
#endif
/* The hot kernels built twice, for AVX2 and for the baseline ISA, the CPU's choice made once at
 * load time (GCC's function multiversioning through an ifunc: GCC 8 or later, x86-64 Linux with
 * glibc only; elsewhere the baseline alone). No FMA in the AVX2 clone (no contraction), and no
 * reduction is vectorised (no -ffast-math): both clones give the same numbers, bit for bit.
 * Define RQ_NO_CLONES to build the baseline alone. */
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 8 && defined(__x86_64__) && \
    defined(__ELF__) && defined(__linux__) && defined(__GLIBC__) && !defined(RQ_NO_CLONES)
#define RQ_HOT __attribute__((target_clones("avx2", "default")))
#else
#define RQ_HOT
#endif

/* ------------------------------------------------------------------ small helpers */
/* y = G x for one stage's rows [x; -x; C x; -C x] (n entries of x, ng rows of C). */
static void rq_gx(const double *x, const double *C, int n, int ng, double *y) {
    int i, j;
    for (i = 0; i < n; ++i) { y[i] = x[i]; y[n + i] = -x[i]; }
    for (i = 0; i < ng; ++i) {
        double s = 0.0;
        for (j = 0; j < n; ++j) s += C[i + ng * j] * x[j];
        y[2 * n + i] = s;
        y[2 * n + ng + i] = -s;
    }
}

/* y += G^T v for one stage. */
static void rq_gtv(const double *v, const double *C, int n, int ng, double *y) {
    int i, j;
    for (i = 0; i < n; ++i) y[i] += v[i] - v[n + i];
    for (i = 0; i < ng; ++i) {
        double s = v[2 * n + i] - v[2 * n + ng + i];
        if (s != 0.0)
            for (j = 0; j < n; ++j) y[j] += C[i + ng * j] * s;
    }
}

/* y = M x (y += M x when add); M rows x cols. */
static void rq_mv(const double *RQ_RESTRICT M, const double *RQ_RESTRICT x, int rows, int cols,
                  double *RQ_RESTRICT y, int add) {
    int i, j;
    if (!add) for (i = 0; i < rows; ++i) y[i] = 0.0;
    for (j = 0; j < cols; ++j) {
        double xj = x[j];
        for (i = 0; i < rows; ++i) y[i] += M[i + rows * j] * xj;
    }
}

/* out = H + G^T diag(sig) G of one stage (n entries, ng rows). */
static void rq_hess(const double *H, const double *C, const double *sig, int n, int ng,
                    double *out) {
    int i, a, b;
    memcpy(out, H, sizeof(double) * n * n);
    for (i = 0; i < n; ++i) out[i + n * i] += sig[i] + sig[n + i];
    for (i = 0; i < ng; ++i) {
        double s = sig[2 * n + i] + sig[2 * n + ng + i];
        if (s == 0.0) continue;
        for (b = 0; b < n; ++b) {
            double cb = C[i + ng * b] * s;
            if (cb != 0.0)
                for (a = 0; a < n; ++a) out[a + n * b] += C[i + ng * a] * cb;
        }
    }
}

/* Cholesky factor (lower) of the n x n M in place, its diagonal stored inverted (the
 * solves multiply); -1 unless positive definite. */
static int rq_chol(double *M, int n) {
    int i, j, c;
    for (j = 0; j < n; ++j) {
        double s = M[j + n * j], inv;
        for (c = 0; c < j; ++c) s -= M[j + n * c] * M[j + n * c];
        if (!(s > 0.0)) return -1;
        inv = 1.0 / sqrt(s);
        M[j + n * j] = inv;
        for (i = j + 1; i < n; ++i) {
            double v = M[i + n * j];
            for (c = 0; c < j; ++c) v -= M[i + n * c] * M[j + n * c];
            M[i + n * j] = v * inv;
        }
    }
    return 0;
}

/* x = (L L^T)^-1 x for the factor of rq_chol (n x n, inverted diagonal). */
static void rq_chol_solve(const double *L, double *x, int n) {
    int i, c;
    for (i = 0; i < n; ++i) {
        double s = x[i];
        for (c = 0; c < i; ++c) s -= L[i + n * c] * x[c];
        x[i] = s * L[i + n * i];
    }
    for (i = n - 1; i >= 0; --i) {
        double s = x[i];
        for (c = i + 1; c < n; ++c) s -= L[c + n * i] * x[c];
        x[i] = s * L[i + n * i];
    }
}

/* X = (L L^T)^-1 X for the NU x NX matrix X (column-major) and the factor L of rq_chol: each
 * column's operations in rq_chol_solve's order (the same numbers), the columns interleaved
 * (independent chains instead of one chain of dependent multiply-adds per column). */
static void rq_chol_solve_columns(const double *RQ_RESTRICT L, double *RQ_RESTRICT X) {
    int i, c, j;
    for (i = 0; i < NU; ++i) {
        double s[NX];
        for (j = 0; j < NX; ++j) s[j] = X[i + NU * j];
        for (c = 0; c < i; ++c) {
            double l = L[i + NU * c];
            for (j = 0; j < NX; ++j) s[j] -= l * X[c + NU * j];
        }
        for (j = 0; j < NX; ++j) X[i + NU * j] = s[j] * L[i + NU * i];
    }
    for (i = NU - 1; i >= 0; --i) {
        double s[NX];
        for (j = 0; j < NX; ++j) s[j] = X[i + NU * j];
        for (c = i + 1; c < NU; ++c) {
            double l = L[c + NU * i];
            for (j = 0; j < NX; ++j) s[j] -= l * X[c + NU * j];
        }
        for (j = 0; j < NX; ++j) X[i + NU * j] = s[j] * L[i + NU * i];
    }
}

/* PAB = P_{k+1} [A B] (NX x NW): column updates of constant length (vectorised). */
RQ_HOT static void rq_pab(const double *RQ_RESTRICT Pn, const double *RQ_RESTRICT A,
                   const double *RQ_RESTRICT B, double *RQ_RESTRICT PAB) {
    int i, j, a;
    for (j = 0; j < NW; ++j) {
        const double *col = j < NX ? A + NX * j : B + NX * (j - NX);
        double acc[NX];
        for (i = 0; i < NX; ++i) acc[i] = 0.0;
        for (a = 0; a < NX; ++a) {
            double v = col[a];
            for (i = 0; i < NX; ++i) acc[i] += Pn[i + NX * a] * v;
        }
        for (i = 0; i < NX; ++i) PAB[i + NX * j] = acc[i];
    }
}

/* F += [A B]^T PAB (NW x NW) where read (the lower triangle): the x columns whole (loops of
 * constant length vectorise: measured cheaper than their lower part alone, and than a block
 * split of them), of the u columns their u rows only (B^T P B; the rest is above the
 * diagonal). */
RQ_HOT static void rq_f_update(const double *RQ_RESTRICT ABT, const double *RQ_RESTRICT PAB,
                               double *RQ_RESTRICT F) {
    int i, j, a;
    for (j = 0; j < NX; ++j) {
        double acc[NW];
        for (i = 0; i < NW; ++i) acc[i] = F[i + NW * j];
        for (a = 0; a < NX; ++a) {
            double v = PAB[a + NX * j];
            for (i = 0; i < NW; ++i) acc[i] += ABT[i + NW * a] * v;
        }
        for (i = 0; i < NW; ++i) F[i + NW * j] = acc[i];
    }
    for (j = NX; j < NW; ++j) {
        double acc[NU];
        for (i = 0; i < NU; ++i) acc[i] = F[NX + i + NW * j];
        for (a = 0; a < NX; ++a) {
            double v = PAB[a + NX * j];
            for (i = 0; i < NU; ++i) acc[i] += ABT[NX + i + NW * a] * v;
        }
        for (i = 0; i < NU; ++i) F[NX + i + NW * j] = acc[i];
    }
}

/* P = Fxx + Fux^T K (NX x NX): whole columns of constant length (vectorised; each entry's
 * sum in the order a = 0, 1, ...), the lower triangle kept and mirrored (exactly symmetric). */
RQ_HOT static void rq_schur(const double *RQ_RESTRICT F, const double *RQ_RESTRICT Fux,
                            const double *RQ_RESTRICT K, double *RQ_RESTRICT P) {
    int i, j, a;
    double FuxT[NX * NU];
    for (a = 0; a < NU; ++a)
        for (i = 0; i < NX; ++i) FuxT[i + NX * a] = Fux[a + NU * i];
    for (j = 0; j < NX; ++j) {
        double acc[NX];
        for (i = 0; i < NX; ++i) acc[i] = F[i + NW * j];
        for (a = 0; a < NU; ++a) {
            double v = K[a + NU * j];
            for (i = 0; i < NX; ++i) acc[i] += FuxT[i + NX * a] * v;
        }
        for (i = 0; i < NX; ++i) P[i + NX * j] = acc[i];
    }
    for (j = 0; j < NX; ++j)
        for (i = j + 1; i < NX; ++i) P[j + NX * i] = P[i + NX * j];
}

/* max(m, max |v_i|), NaN when an entry is NaN. Four independent running maxima (a max is
 * exact in any order: the same result without one chain of dependent compares). */
static double rq_absmax(const double *v, int n, double m) {
    int i, nan = 0;
    double r[4];
    r[0] = r[1] = r[2] = r[3] = m;
    for (i = 0; i + 4 <= n; i += 4) {
        int l;
        for (l = 0; l < 4; ++l) {
            double a = fabs(v[i + l]);
            nan |= a != a;
            r[l] = a > r[l] ? a : r[l];
        }
    }
    for (; i < n; ++i) {
        double a = fabs(v[i]);
        nan |= a != a;
        r[0] = a > r[0] ? a : r[0];
    }
    r[0] = r[1] > r[0] ? r[1] : r[0];
    r[2] = r[3] > r[2] ? r[3] : r[2];
    m = r[2] > r[0] ? r[2] : r[0];
    return nan ? NAN : m;
}
