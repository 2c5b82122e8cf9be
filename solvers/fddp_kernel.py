"""The linear-quadratic passes of ``solvers.fddp``: the backward (Riccati) pass and the model
pass, in C (compiled once by ``solvers.jit.compile_library``, cached on disk, loaded with
ctypes) with a numpy implementation of the same arithmetic where no C compiler is found.

Data, for N stages with nx states and nu controls (nz = nx + nu), all float64 and C-contiguous,
each stage's matrix a column-major block (the layout of a CasADi Function mapped over the
stages with ``vec``'d outputs):

* ``A`` (N, nx nx), ``B`` (N, nx nu): the dynamics' Jacobians ∂F/∂x, ∂F/∂u of stage k;
* ``H`` (N, nz nz), ``g`` (N, nz): the stage cost's Hessian model and gradient in z = (x, u);
* ``HN`` (nx nx,), ``gN`` (nx,): the terminal cost's;
* ``gap`` (N+1, nx): the defects f_0 = x̄_0 - x_0, f_{k+1} = F(x_k, u_k) - x_{k+1}.

The backward pass (with the regularisation ρ on Q_uu's and V_xx's diagonals):

    V_N = H_N + ρI,  v_N = g_N + V_N f_N
    Q_xx = H_xx + AᵀV A,  Q_ux = H_ux + BᵀV A,  Q_uu = H_uu + BᵀV B + ρI
    Q_x = g_x + Aᵀv,  Q_u = g_u + Bᵀv                 (V, v: of stage k + 1)
    k = Q_uu⁻¹ Q_u,  K = Q_uu⁻¹ Q_ux                   (Cholesky; not positive definite: fail)
    V_k = Q_xx - Q_uxᵀ K + ρI (symmetrised),  v_k = Q_x - Kᵀ Q_u + V_k f_k

gives the feed-forward k (N, nu), the gains K (N, nu nx: nu x nx column-major) and V, v. The
model pass follows the linear model of the step, δx_0 = f_0, δu_k = -k_k - K_k δx_k,
δx_{k+1} = A δx_k + B δu_k + f_{k+1}, and returns d1 = Σ gᵀδz + g_Nᵀδx_N and
d2 = Σ δzᵀ H δz + δx_Nᵀ H_N δx_N (the model's cost change for the step fraction α is
α d1 + ½ α² d2: every δ is linear in α), and the reduced gradient ∂J/∂u_k (N, nu) of the cost
with the defects held (λ_N = g_N, ∂J/∂u_k = g_u + Bᵀλ_{k+1}, λ_k = g_x + Aᵀλ_{k+1}): on a
trajectory without defects, the gradient of the cost of the controls' rollout.
"""

from __future__ import annotations

import ctypes

import numpy as np

from solvers import jit

__all__ = ["KERNEL", "FDDPKernelUnavailableWarning", "backward", "model", "SOURCE"]

SOURCE = r"""
#include <math.h>
#include <stddef.h>

/* lower Cholesky factor of the n x n column-major matrix a, in place; 0: done, 1: not PD */
static int chol(int n, double *a) {
    int i, j, k;
    for (j = 0; j < n; ++j) {
        double d = a[j + j * n];
        for (k = 0; k < j; ++k) d -= a[j + k * n] * a[j + k * n];
        if (!(d > 0.0) || !isfinite(d)) return 1;
        d = sqrt(d);
        a[j + j * n] = d;
        for (i = j + 1; i < n; ++i) {
            double s = a[i + j * n];
            for (k = 0; k < j; ++k) s -= a[i + k * n] * a[j + k * n];
            a[i + j * n] = s / d;
        }
    }
    return 0;
}

/* b := (L L^T)^-1 b for the factor L of chol */
static void chol_solve(int n, const double *L, double *b) {
    int i, k;
    for (i = 0; i < n; ++i) {
        double s = b[i];
        for (k = 0; k < i; ++k) s -= L[i + k * n] * b[k];
        b[i] = s / L[i + i * n];
    }
    for (i = n - 1; i >= 0; --i) {
        double s = b[i];
        for (k = i + 1; k < n; ++k) s -= L[k + i * n] * b[k];
        b[i] = s / L[i + i * n];
    }
}

/* work: 2 nx nx + 2 nx nu + 2 nu nu + nu nx + nx doubles. 0: done, k + 1: Q_uu of stage k is
   not positive definite */
int fddp_backward(int N, int nx, int nu, const double *A, const double *B, const double *H,
                  const double *g, const double *HN, const double *gN, const double *gap,
                  double reg, double *kff, double *K, double *Vx, double *Vxx, double *work) {
    int nz = nx + nu, st, i, j, l;
    double *VA = work, *VB = VA + nx * nx, *Qxx = VB + nx * nu, *Qux = Qxx + nx * nx;
    double *Quu = Qux + nu * nx, *BtV = Quu + nu * nu, *col = BtV + nu * nx;
    double *V = Vxx + (size_t)N * nx * nx, *v = Vx + (size_t)N * nx;
    const double *f = gap + (size_t)N * nx;
    for (i = 0; i < nx * nx; ++i) V[i] = HN[i];
    for (i = 0; i < nx; ++i) V[i + i * nx] += reg;
    for (i = 0; i < nx; ++i) {
        double s = gN[i];
        for (j = 0; j < nx; ++j) s += V[i + j * nx] * f[j];
        v[i] = s;
    }
    for (st = N - 1; st >= 0; --st) {
        const double *a = A + (size_t)st * nx * nx, *b = B + (size_t)st * nx * nu;
        const double *h = H + (size_t)st * nz * nz, *gz = g + (size_t)st * nz;
        const double *Vn = Vxx + (size_t)(st + 1) * nx * nx, *vn = Vx + (size_t)(st + 1) * nx;
        double *kk = kff + (size_t)st * nu, *KK = K + (size_t)st * nu * nx;
        double *Vk = Vxx + (size_t)st * nx * nx, *vk = Vx + (size_t)st * nx;
        const double *fk = gap + (size_t)st * nx;
        for (j = 0; j < nx; ++j)               /* VA = V A, VB = V B */
            for (i = 0; i < nx; ++i) {
                double s = 0.0;
                for (l = 0; l < nx; ++l) s += Vn[i + l * nx] * a[l + j * nx];
                VA[i + j * nx] = s;
            }
        for (j = 0; j < nu; ++j)
            for (i = 0; i < nx; ++i) {
                double s = 0.0;
                for (l = 0; l < nx; ++l) s += Vn[i + l * nx] * b[l + j * nx];
                VB[i + j * nx] = s;
            }
        for (j = 0; j < nx; ++j)               /* Qxx = Hxx + A^T V A, Qux = Hux + B^T V A */
            for (i = 0; i < nx; ++i) {
                double s = h[i + j * nz];
                for (l = 0; l < nx; ++l) s += a[l + i * nx] * VA[l + j * nx];
                Qxx[i + j * nx] = s;
            }
        for (j = 0; j < nx; ++j)
            for (i = 0; i < nu; ++i) {
                double s = h[nx + i + j * nz];
                for (l = 0; l < nx; ++l) s += b[l + i * nx] * VA[l + j * nx];
                Qux[i + j * nu] = s;
            }
        for (j = 0; j < nu; ++j)               /* Quu = Huu + B^T V B + reg I */
            for (i = 0; i < nu; ++i) {
                double s = h[nx + i + (nx + j) * nz];
                for (l = 0; l < nx; ++l) s += b[l + i * nx] * VB[l + j * nx];
                Quu[i + j * nu] = s + (i == j ? reg : 0.0);
            }
        for (i = 0; i < nu; ++i) {             /* Qu, then k = Quu^-1 Qu */
            double s = gz[nx + i];
            for (l = 0; l < nx; ++l) s += b[l + i * nx] * vn[l];
            kk[i] = s;
        }
        for (i = 0; i < nx; ++i) {             /* Qx into vk */
            double s = gz[i];
            for (l = 0; l < nx; ++l) s += a[l + i * nx] * vn[l];
            vk[i] = s;
        }
        for (i = 0; i < nu * nu; ++i) BtV[i] = Quu[i];
        if (chol(nu, BtV)) return st + 1;
        for (i = 0; i < nu; ++i) col[i] = kk[i];
        chol_solve(nu, BtV, kk);
        for (j = 0; j < nx; ++j) {
            for (i = 0; i < nu; ++i) KK[i + j * nu] = Qux[i + j * nu];
            chol_solve(nu, BtV, KK + (size_t)j * nu);
        }
        for (j = 0; j < nx; ++j) {             /* v = Qx - K^T Qu */
            double s = 0.0;
            for (l = 0; l < nu; ++l) s += KK[l + j * nu] * col[l];
            vk[j] -= s;
        }
        for (j = 0; j < nx; ++j)               /* V = Qxx - Qux^T K, symmetrised, + reg I */
            for (i = 0; i <= j; ++i) {
                double s1 = Qxx[i + j * nx], s2 = Qxx[j + i * nx];
                for (l = 0; l < nu; ++l) {
                    s1 -= Qux[l + i * nu] * KK[l + j * nu];
                    s2 -= Qux[l + j * nu] * KK[l + i * nu];
                }
                s1 = 0.5 * (s1 + s2) + (i == j ? reg : 0.0);
                Vk[i + j * nx] = s1;
                Vk[j + i * nx] = s1;
            }
        for (i = 0; i < nx; ++i) {             /* v += V f_k */
            double s = 0.0;
            for (j = 0; j < nx; ++j) s += Vk[i + j * nx] * fk[j];
            vk[i] += s;
        }
        for (i = 0; i < nx; ++i) if (!isfinite(vk[i])) return st + 1;
    }
    return 0;
}

/* out: d1, d2; grad_u (N nu); work: 3 nx + nu doubles */
void fddp_model(int N, int nx, int nu, const double *A, const double *B, const double *H,
                const double *g, const double *HN, const double *gN, const double *gap,
                const double *kff, const double *K, double *out, double *grad_u,
                double *work) {
    int nz = nx + nu, st, i, j;
    double *xi = work, *xn = xi + nx, *lam = xn + nx, *du = lam + nx, d1 = 0.0, d2 = 0.0;
    for (i = 0; i < nx; ++i) xi[i] = gap[i];
    for (st = 0; st < N; ++st) {
        const double *a = A + (size_t)st * nx * nx, *b = B + (size_t)st * nx * nu;
        const double *h = H + (size_t)st * nz * nz, *gz = g + (size_t)st * nz;
        const double *kk = kff + (size_t)st * nu, *KK = K + (size_t)st * nu * nx;
        const double *fn = gap + (size_t)(st + 1) * nx;
        for (i = 0; i < nu; ++i) {
            double s = -kk[i];
            for (j = 0; j < nx; ++j) s -= KK[i + j * nu] * xi[j];
            du[i] = s;
        }
        for (j = 0; j < nz; ++j) {
            double zj = j < nx ? xi[j] : du[j - nx], s = 0.0;
            d1 += gz[j] * zj;
            for (i = 0; i < nz; ++i) s += h[i + j * nz] * (i < nx ? xi[i] : du[i - nx]);
            d2 += zj * s;
        }
        for (i = 0; i < nx; ++i) {
            double s = fn[i];
            for (j = 0; j < nx; ++j) s += a[i + j * nx] * xi[j];
            for (j = 0; j < nu; ++j) s += b[i + j * nx] * du[j];
            xn[i] = s;
        }
        for (i = 0; i < nx; ++i) xi[i] = xn[i];
    }
    for (j = 0; j < nx; ++j) {
        double s = 0.0;
        d1 += gN[j] * xi[j];
        for (i = 0; i < nx; ++i) s += HN[i + j * nx] * xi[i];
        d2 += xi[j] * s;
    }
    out[0] = d1;
    out[1] = d2;
    for (i = 0; i < nx; ++i) lam[i] = gN[i];
    for (st = N - 1; st >= 0; --st) {
        const double *a = A + (size_t)st * nx * nx, *b = B + (size_t)st * nx * nu;
        const double *gz = g + (size_t)st * nz;
        for (i = 0; i < nu; ++i) {
            double s = gz[nx + i];
            for (j = 0; j < nx; ++j) s += b[j + i * nx] * lam[j];
            grad_u[(size_t)st * nu + i] = s;
        }
        for (i = 0; i < nx; ++i) {
            double s = gz[i];
            for (j = 0; j < nx; ++j) s += a[j + i * nx] * lam[j];
            xn[i] = s;
        }
        for (i = 0; i < nx; ++i) lam[i] = xn[i];
    }
}
"""

_FLAGS = ("-O1",)


class FDDPKernelUnavailableWarning(UserWarning):
    """The C passes did not compile; ``solvers.fddp`` runs the numpy passes."""


def _bind(lib: ctypes.CDLL) -> ctypes.CDLL:
    ptr, i, d = ctypes.c_void_p, ctypes.c_int, ctypes.c_double
    lib.fddp_backward.argtypes = [i, i, i, ptr, ptr, ptr, ptr, ptr, ptr, ptr, d, ptr, ptr,
                                  ptr, ptr, ptr]
    lib.fddp_backward.restype = ctypes.c_int
    lib.fddp_model.argtypes = [i, i, i, ptr, ptr, ptr, ptr, ptr, ptr, ptr, ptr, ptr, ptr,
                               ptr, ptr]
    lib.fddp_model.restype = None
    return lib


KERNEL = jit.CKernel(SOURCE, "fddp_passes", _FLAGS, _bind, FDDPKernelUnavailableWarning,
                     "the FDDP passes' C kernel", "numpy")


def _blocks(arr: np.ndarray, rows: int, cols: int) -> np.ndarray:
    """(N, rows cols) column-major blocks as (N, rows, cols) matrices (a view)."""
    return arr.reshape(arr.shape[0], cols, rows).transpose(0, 2, 1)


def backward(A: np.ndarray, B: np.ndarray, H: np.ndarray, g: np.ndarray, HN: np.ndarray,
             gN: np.ndarray, gap: np.ndarray, reg: float, kff: np.ndarray, K: np.ndarray,
             Vx: np.ndarray, Vxx: np.ndarray, use_c: bool = True) -> int:
    """The backward pass of the module docstring into ``kff`` (N, nu), ``K`` (N, nu nx),
    ``Vx`` (N+1, nx), ``Vxx`` (N+1, nx nx); returns 0, or k + 1 where stage k's Q_uu (with
    ``reg``) is not positive definite (the outputs are then incomplete). ``use_c``: the C
    kernel when it is available, else numpy."""
    N, nx = gap.shape[0] - 1, gap.shape[1]
    nu = kff.shape[1]
    lib = KERNEL.library() if use_c else None
    if lib is not None:
        work = np.empty(2 * nx * nx + 2 * nx * nu + 2 * nu * nu + nu * nx + nx)
        return int(lib.fddp_backward(N, nx, nu, *(jit.address(a) for a in (
            A, B, H, g, HN, gN, gap)), float(reg), *(jit.address(a) for a in (
                kff, K, Vx, Vxx, work))))
    return _backward_numpy(A, B, H, g, HN, gN, gap, reg, kff, K, Vx, Vxx)


def _backward_numpy(A: np.ndarray, B: np.ndarray, H: np.ndarray, g: np.ndarray,
                    HN: np.ndarray, gN: np.ndarray, gap: np.ndarray, reg: float,
                    kff: np.ndarray, K: np.ndarray, Vx: np.ndarray, Vxx: np.ndarray) -> int:
    N, nx = gap.shape[0] - 1, gap.shape[1]
    nu = kff.shape[1]
    As, Bs, Hs = _blocks(A, nx, nx), _blocks(B, nx, nu), _blocks(H, nx + nu, nx + nu)
    Ks, Vs = _blocks(K, nu, nx), _blocks(Vxx, nx, nx)
    eye_x, eye_u = reg * np.eye(nx), reg * np.eye(nu)
    V = HN.reshape(nx, nx).T + eye_x
    v = gN + V @ gap[N]
    Vs[N], Vx[N] = V, v
    for k in range(N - 1, -1, -1):
        a, b, h = As[k], Bs[k], Hs[k]
        VA, VB = V @ a, V @ b
        Qxx = h[:nx, :nx] + a.T @ VA
        Qux = h[nx:, :nx] + b.T @ VA
        Quu = h[nx:, nx:] + b.T @ VB + eye_u
        Qx, Qu = g[k, :nx] + a.T @ v, g[k, nx:] + b.T @ v
        try:
            L = np.linalg.cholesky(Quu)
        except np.linalg.LinAlgError:
            return k + 1
        sol = _chol_solve(L, np.column_stack([Qu, Qux]))
        kff[k], Ks[k] = sol[:, 0], sol[:, 1:]
        V = Qxx - Qux.T @ sol[:, 1:]
        V = 0.5 * (V + V.T) + eye_x
        v = Qx - sol[:, 1:].T @ Qu + V @ gap[k]
        if not np.isfinite(v).all():
            return k + 1
        Vs[k], Vx[k] = V, v
    return 0


def _chol_solve(L: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """(L Lᵀ)⁻¹ rhs for the lower factor L."""
    y = np.linalg.solve(L, rhs)
    return np.linalg.solve(L.T, y)


def model(A: np.ndarray, B: np.ndarray, H: np.ndarray, g: np.ndarray, HN: np.ndarray,
          gN: np.ndarray, gap: np.ndarray, kff: np.ndarray, K: np.ndarray,
          grad_u: np.ndarray, use_c: bool = True) -> tuple[float, float]:
    """The model pass of the module docstring: (d1, d2), the reduced gradient written into
    ``grad_u`` (N, nu)."""
    N, nx = gap.shape[0] - 1, gap.shape[1]
    nu = kff.shape[1]
    lib = KERNEL.library() if use_c else None
    if lib is not None:
        out, work = np.zeros(2), np.empty(3 * nx + nu)
        lib.fddp_model(N, nx, nu, *(jit.address(a) for a in (
            A, B, H, g, HN, gN, gap, kff, K, out, grad_u, work)))
        return float(out[0]), float(out[1])
    As, Bs, Hs, Ks = (_blocks(A, nx, nx), _blocks(B, nx, nu), _blocks(H, nx + nu, nx + nu),
                      _blocks(K, nu, nx))
    xi, d1, d2 = gap[0].copy(), 0.0, 0.0
    for k in range(N):
        du = -kff[k] - Ks[k] @ xi
        z = np.concatenate([xi, du])
        d1 += float(g[k] @ z)
        d2 += float(z @ Hs[k] @ z)
        xi = As[k] @ xi + Bs[k] @ du + gap[k + 1]
    HNm = HN.reshape(nx, nx).T
    d1 += float(gN @ xi)
    d2 += float(xi @ HNm @ xi)
    lam = gN.copy()
    for k in range(N - 1, -1, -1):
        grad_u[k] = g[k, nx:] + Bs[k].T @ lam
        lam = g[k, :nx] + As[k].T @ lam
    return d1, d2
