/*
 * bonepose's compiled kernels in C: GOM's damped Newton iteration (several frames
 * at a time, one per vector lane) and SOM's QCP rigid fit (one frame at a time).
 *
 * The same algorithms, step for step and in the same order of operations, as
 * bonepose/methods/gom/kernel.py and bonepose/methods/som_kernel.py (Numba),
 * which document them. bonepose/methods/native/__init__.py builds this file
 * into a shared library (the C compiler, once per source and machine) and
 * calls it through ctypes, which releases the GIL for the call: threads solve
 * chunks side by side. No Python API is used, so the library loads in
 * milliseconds where Numba's first use costs a second.
 *
 * Models whose joints are all balls, of 3, 5 or 7 segments (the paper's leg, both legs, both legs with
 * feet), get copies of the normal equations and of the Cholesky solve compiled for their sizes (every
 * loop bound a constant, so the compiler unrolls them): the same operations in the same order, so the
 * same bits, 1.1-1.2x faster.
 *
 * The GOM part is compiled twice where the CPU is x86-64: for the baseline instruction set with frames
 * two at a time (BP_LANES 2, SSE2), and with AVX2 four at a time (BP_LANES 4, BP_VARIANT_ONLY: that
 * object holds bp_gom_solve_lanes4 only). bp_gom_solve_frames takes the second where the CPU has AVX2
 * (BP_WITH_AVX2 says it was built). Elsewhere it is compiled once, two at a time.
 *
 * Arrays are C-contiguous float64 (int64 for indices, one byte for booleans);
 * the shapes are those of the Numba kernels' arguments. Returns 0, or -1 when
 * scratch memory could not be had.
 */
#define _POSIX_C_SOURCE 200112L /* posix_memalign */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef int64_t i64;

#define INLINE static inline __attribute__((always_inline))
/* a joint's number of axes and its first column: 3 and 3 + 3 s where every joint is a ball (a constant the compiler unrolls) */
#define NA(s) (ball ? 3 : naxes[s])
#define COL(s) (ball ? 3 + 3 * (s) : col[s])

/* Rodrigues' formula into out (3, 3), with the series near zero as in so3.exp_so3. */
static void exp3(double w0, double w1, double w2, double *out) {
    double t2 = w0 * w0 + w1 * w1 + w2 * w2;
    double a, b;
    if (t2 < 1e-12) {
        a = 1.0 - t2 / 6.0;
        b = 0.5 - t2 / 24.0;
    } else {
        double t = sqrt(t2);
        a = sin(t) / t;
        b = (1.0 - cos(t)) / t2;
    }
    out[0] = 1.0 + b * (-w2 * w2 - w1 * w1);
    out[1] = -a * w2 + b * (w0 * w1);
    out[2] = a * w1 + b * (w0 * w2);
    out[3] = a * w2 + b * (w0 * w1);
    out[4] = 1.0 + b * (-w2 * w2 - w0 * w0);
    out[5] = -a * w0 + b * (w1 * w2);
    out[6] = -a * w1 + b * (w0 * w2);
    out[7] = a * w0 + b * (w1 * w2);
    out[8] = 1.0 + b * (-w1 * w1 - w0 * w0);
}

/*
 * ---- GOM: four frames at a time ------------------------------------------------
 *
 * The iteration runs on LN frames at once (2, or 4 with AVX2), one per lane of a vector of doubles
 * (GCC's vector extension). Each lane does exactly the scalar
 * kernel's operations in the same order, so each frame gets the same bits as Numba's one-frame kernel
 * (a test pins it); the lanes only give the CPU four independent chains of work where one frame's
 * sums and its Cholesky factor are a chain of dependent additions. Where the frames' paths differ, both
 * ways are computed and each lane keeps its own (vsel): a marker missing in some lanes adds exact
 * zeros there, which leaves every sum's bits as skipping it would; a Cholesky that fails in a lane is
 * redone for the lanes that need it. A lane whose frame is done takes the next frame, so a slow frame
 * holds up no other. Arrays of lanes are [..][LN], frame-major inside a vector.
 */
#ifndef BP_LANES
#define BP_LANES 2
#endif
#define LN BP_LANES
typedef double vd __attribute__((vector_size(8 * LN)));
typedef int64_t vl __attribute__((vector_size(8 * LN)));
#if LN == 4
#define VB(a) ((vd){(a), (a), (a), (a)})
#define LB(a) ((vl){(a), (a), (a), (a)})
#elif LN == 2
#define VB(a) ((vd){(a), (a)})
#define LB(a) ((vl){(a), (a)})
#else
#error "BP_LANES is 2 or 4"
#endif
#define FL for (int l = 0; l < LN; l++)

INLINE vd vsel(vl m, vd a, vd b) { return (vd)(((vl)a & m) | ((vl)b & ~m)); } /* m ? a : b, lane by lane */
INLINE vd vabs(vd a) { return (vd)((vl)a & LB(INT64_MAX)); }
INLINE vd vsqrt(vd a) {
    vd o;
    FL o[l] = sqrt(a[l]);
    return o;
}
INLINE int vany(vl m) {
    int a = 0;
    FL a |= m[l] != 0;
    return a;
}

/* The world pose of every segment from the relative rotations Rrel (S, 3, 3) and the root's position proot (3,). */
static void forward(i64 S, const vd *Rrel, const vd *proot, const i64 *parent, const double *jc, vd *Rw, vd *pw) {
    for (int i = 0; i < 3; i++) {
        pw[i] = proot[i];
        for (int j = 0; j < 3; j++) Rw[3 * i + j] = Rrel[3 * i + j];
    }
    for (i64 s = 1; s < S; s++) {
        i64 a = parent[s];
        const vd *Ra = Rw + 9 * a;
        for (int i = 0; i < 3; i++) pw[3 * s + i] = pw[3 * a + i] + Ra[3 * i] * jc[3 * s] + Ra[3 * i + 1] * jc[3 * s + 1] + Ra[3 * i + 2] * jc[3 * s + 2];
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                vd v = VB(0.0);
                for (int k = 0; k < 3; k++) v += Ra[3 * i + k] * Rrel[9 * s + 3 * k + j];
                Rw[9 * s + 3 * i + j] = v;
            }
    }
}

/* Model markers x, residuals r = x - y (0 where w = 0); the cost and its rounding size / eps. */
static void residuals(i64 M, const vd *Rw, const vd *pw, const i64 *seg_of, const double *local, const vd *y, const vd *w, vd *x, vd *r, vd *cost_out, vd *noise_out) {
    vd cost = VB(0.0), noise = VB(0.0);
    for (i64 k = 0; k < M; k++) {
        i64 s = seg_of[k];
        const vd *R = Rw + 9 * s;
        for (int i = 0; i < 3; i++) x[3 * k + i] = pw[3 * s + i] + R[3 * i] * local[3 * k] + R[3 * i + 1] * local[3 * k + 1] + R[3 * i + 2] * local[3 * k + 2];
        vl seen = w[k] > VB(0.0);
        vd c = VB(0.0), z = VB(0.0);
        for (int i = 0; i < 3; i++) {
            vd d = x[3 * k + i] - y[3 * k + i];
            r[3 * k + i] = vsel(seen, d, VB(0.0));
            c += d * d;
            z += vabs(d) * (vabs(x[3 * k + i]) + vabs(y[3 * k + i]));
        }
        cost += vsel(seen, w[k] * c, VB(0.0));
        noise += vsel(seen, w[k] * z, VB(0.0));
    }
    *cost_out = cost;
    *noise_out = noise;
}

/* T[:, :nb] = B (3, 3) times segment b's world axes Aw[b] (3, nb); T is (3, 3). */
INLINE void times_axes(const vd *B, const vd *Aw, i64 b, i64 nb, vd *T) {
    const vd *A = Aw + 9 * b;
    for (int i = 0; i < 3; i++)
        for (i64 kk = 0; kk < nb; kk++) T[3 * i + kk] = B[3 * i] * A[kk] + B[3 * i + 1] * A[3 + kk] + B[3 * i + 2] * A[6 + kk];
}

/* Segment a's world axis ka dotted with column kb of T. */
INLINE vd axis_dot(const vd *Aw, i64 a, i64 ka, const vd *T, i64 kb) {
    const vd *A = Aw + 9 * a;
    return A[ka] * T[kb] + A[3 + ka] * T[3 + kb] + A[6 + ka] * T[6 + kb];
}

typedef struct {
    vd *W, *m1, *M2, *qs, *ps, *Nm, *Aw;
} Moments;

/* The Gauss-Newton matrix H (P, P), the second-order part Hs of the Hessian and the gradient g (P,), from the moments of each subtree's markers.
   H and Hs must be zero where this leaves them (as solve_impl's scratch is). */
INLINE void normal_equations(int ball, i64 S, i64 M, i64 P, const vd *Rw, const vd *pw, const i64 *parent, const double *axes, const i64 *naxes, const i64 *col, const uint8_t *anc, const i64 *seg_of,
                             const vd *x, const vd *r, const vd *w, Moments *mo, vd *H, vd *Hs, vd *g) {
    vd *W = mo->W, *m1 = mo->m1, *M2 = mo->M2, *qs = mo->qs, *ps = mo->ps, *Nm = mo->Nm, *Aw = mo->Aw;
    vd B[9], T[9];
    memset(W, 0, sizeof(vd) * S);
    memset(m1, 0, sizeof(vd) * 3 * S);
    memset(qs, 0, sizeof(vd) * 3 * S);
    memset(ps, 0, sizeof(vd) * 3 * S);
    memset(M2, 0, sizeof(vd) * 9 * S);
    memset(Nm, 0, sizeof(vd) * 9 * S);
    for (i64 k = 0; k < M; k++) {
        vd wk = w[k];
        if (!vany(wk != VB(0.0))) continue; /* a lane where w = 0 adds exact zeros: the scalar kernel's skip */
        i64 s = seg_of[k];
        const vd *xk = x + 3 * k, *rk = r + 3 * k;
        W[s] += wk;
        vd x0 = wk * xk[0], x1 = wk * xk[1], x2 = wk * xk[2];
        m1[3 * s] += x0;
        m1[3 * s + 1] += x1;
        m1[3 * s + 2] += x2;
        for (int i = 0; i < 3; i++) {
            vd wxi = wk * xk[i];
            for (int j = 0; j < 3; j++) {
                M2[9 * s + 3 * i + j] += wxi * xk[j];
                Nm[9 * s + 3 * i + j] += wxi * rk[j];
            }
            qs[3 * s + i] += wk * rk[i];
        }
        ps[3 * s] += x1 * rk[2] - x2 * rk[1];
        ps[3 * s + 1] += x2 * rk[0] - x0 * rk[2];
        ps[3 * s + 2] += x0 * rk[1] - x1 * rk[0];
    }
    for (i64 s = S - 1; s > 0; s--) {
        i64 a = parent[s];
        W[a] += W[s];
        for (int i = 0; i < 3; i++) {
            m1[3 * a + i] += m1[3 * s + i];
            qs[3 * a + i] += qs[3 * s + i];
            ps[3 * a + i] += ps[3 * s + i];
            for (int j = 0; j < 3; j++) {
                M2[9 * a + 3 * i + j] += M2[9 * s + 3 * i + j];
                Nm[9 * a + 3 * i + j] += Nm[9 * s + 3 * i + j];
            }
        }
    }
    /* world axes of every joint: the parent's rotation times the joint's axes */
    for (i64 s = 0; s < S; s++) {
        i64 a = parent[s];
        for (i64 kk = 0; kk < NA(s); kk++)
            for (int i = 0; i < 3; i++) {
                if (a < 0) {
                    Aw[9 * s + 3 * i + kk] = VB(axes[9 * s + 3 * i + kk]);
                } else {
                    vd v = VB(0.0);
                    for (int j = 0; j < 3; j++) v += Rw[9 * a + 3 * i + j] * axes[9 * s + 3 * j + kk];
                    Aw[9 * s + 3 * i + kk] = v;
                }
            }
    }
    /* H's and Hs's blocks between segments that are not in one line are never written: zero from the start (solve_impl);
       every other entry of H and g is set below, and Hs's diagonal blocks are sums, so they start again from 0 */
    for (i64 a = 0; a < S; a++)
        for (i64 ka = 0; ka < NA(a); ka++)
            for (i64 kb = 0; kb < NA(a); kb++) Hs[P * (COL(a) + ka) + COL(a) + kb] = VB(0.0);
    for (int i = 0; i < 3; i++) {
        H[P * i + i] = W[0];
        g[i] = qs[i];
    }
    for (i64 a = 0; a < S; a++) {
        vd ca[3] = {pw[3 * a], pw[3 * a + 1], pw[3 * a + 2]};
        vd l0 = m1[3 * a] - W[a] * ca[0], l1 = m1[3 * a + 1] - W[a] * ca[1], l2 = m1[3 * a + 2] - W[a] * ca[2];
        /* p - c x q, for the gradient */
        const vd *qa = qs + 3 * a;
        vd v0 = ps[3 * a] - (ca[1] * qa[2] - ca[2] * qa[1]);
        vd v1 = ps[3 * a + 1] - (ca[2] * qa[0] - ca[0] * qa[2]);
        vd v2 = ps[3 * a + 2] - (ca[0] * qa[1] - ca[1] * qa[0]);
        for (i64 kk = 0; kk < NA(a); kk++) {
            vd e0 = Aw[9 * a + kk], e1 = Aw[9 * a + 3 + kk], e2 = Aw[9 * a + 6 + kk];
            i64 c = COL(a) + kk;
            /* translation-rotation block: -(lever x axis) */
            vd t0 = -(l1 * e2 - l2 * e1), t1 = -(l2 * e0 - l0 * e2), t2 = -(l0 * e1 - l1 * e0);
            H[c] = t0;
            H[P + c] = t1;
            H[2 * P + c] = t2;
            H[P * c] = t0;
            H[P * c + 1] = t1;
            H[P * c + 2] = t2;
            g[c] = e0 * v0 + e1 * v1 + e2 * v2;
        }
        for (i64 b = a; b < S; b++) {
            if (!anc[S * a + b]) continue;
            vd cb[3] = {pw[3 * b], pw[3 * b + 1], pw[3 * b + 2]};
            vd Wb = W[b];
            const vd *mb = m1 + 3 * b, *M2b = M2 + 9 * b, *Nb = Nm + 9 * b, *qb = qs + 3 * b;
            vd dot = (M2b[0] + M2b[4] + M2b[8]) - (mb[0] * cb[0] + mb[1] * cb[1] + mb[2] * cb[2]) - (ca[0] * mb[0] + ca[1] * mb[1] + ca[2] * mb[2]) + Wb * (ca[0] * cb[0] + ca[1] * cb[1] + ca[2] * cb[2]);
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) {
                    vd outer = M2b[3 * i + j] - mb[i] * ca[j] - cb[i] * mb[j] + Wb * cb[i] * ca[j];
                    B[3 * i + j] = (i == j ? dot : VB(0.0)) - outer;
                }
            /* T = B Aw_b ; H_ab = Aw_a^T T */
            times_axes(B, Aw, b, NA(b), T);
            for (i64 ka = 0; ka < NA(a); ka++)
                for (i64 kb = 0; kb < NA(b); kb++) {
                    vd v = axis_dot(Aw, a, ka, T, kb);
                    H[P * (COL(a) + ka) + COL(b) + kb] = v;
                    H[P * (COL(b) + kb) + COL(a) + ka] = v;
                }
            /* second order: G = N_b - c_b q_b^T - (tr N_b - c_b . q_b) I ; K = Aw_a^T G Aw_b */
            vd tr = Nb[0] + Nb[4] + Nb[8] - (cb[0] * qb[0] + cb[1] * qb[1] + cb[2] * qb[2]);
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) B[3 * i + j] = Nb[3 * i + j] - cb[i] * qb[j] - (i == j ? tr : VB(0.0));
            times_axes(B, Aw, b, NA(b), T);
            for (i64 ka = 0; ka < NA(a); ka++)
                for (i64 kb = 0; kb < NA(b); kb++) {
                    vd v = axis_dot(Aw, a, ka, T, kb);
                    if (a == b) {
                        Hs[P * (COL(a) + ka) + COL(b) + kb] += 0.5 * v;
                        Hs[P * (COL(b) + kb) + COL(a) + ka] += 0.5 * v;
                    } else {
                        Hs[P * (COL(a) + ka) + COL(b) + kb] = v;
                        Hs[P * (COL(b) + kb) + COL(a) + ka] = v;
                    }
                }
        }
    }
}

/* Solve A out = b for symmetric A (n, n) in each lane; the lanes where A is positive definite (elsewhere out is not a solution). */
INLINE vl cholesky_solve(i64 n, const vd *A, const vd *b, vd *L, vd *out, vd *inv) {
    vl ok = LB(-1);
    for (i64 j = 0; j < n; j++) {
        vd s = A[n * j + j];
        for (i64 k = 0; k < j; k++) s -= L[n * j + k] * L[n * j + k];
        ok &= s > VB(0.0);
        vd d = VB(1.0) / vsqrt(s);
        inv[j] = d;
        for (i64 i = j + 1; i < n; i++) {
            s = A[n * i + j];
            for (i64 k = 0; k < j; k++) s -= L[n * i + k] * L[n * j + k];
            L[n * i + j] = s * d;
        }
    }
    for (i64 i = 0; i < n; i++) {
        vd s = b[i];
        for (i64 k = 0; k < i; k++) s -= L[n * i + k] * out[k];
        out[i] = s * inv[i];
    }
    for (i64 i = n - 1; i >= 0; i--) {
        vd s = out[i];
        for (i64 k = i + 1; k < n; k++) s -= L[n * k + i] * out[k];
        out[i] = s * inv[i];
    }
    return ok;
}

/* The pose moved by the step delta (P,): the root by delta[:3], each joint by exp of its axes times its angles, on the left. */
static void retract(i64 S, const vd *Rrel, const vd *proot, const vd *delta, const double *axes, const i64 *naxes, const i64 *col, vd *Rout, vd *pout) {
    double e[9];
    vd E[9];
    for (int i = 0; i < 3; i++) pout[i] = proot[i] + delta[i];
    for (i64 s = 0; s < S; s++) {
        vd w0 = VB(0.0), w1 = VB(0.0), w2 = VB(0.0);
        for (i64 kk = 0; kk < naxes[s]; kk++) {
            vd d = delta[col[s] + kk];
            w0 += axes[9 * s + kk] * d;
            w1 += axes[9 * s + 3 + kk] * d;
            w2 += axes[9 * s + 6 + kk] * d;
        }
        FL {
            exp3(w0[l], w1[l], w2[l], e);
            for (int i = 0; i < 9; i++) E[i][l] = e[i];
        }
        const vd *Rs = Rrel + 9 * s;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) Rout[9 * s + 3 * i + j] = E[3 * i] * Rs[j] + E[3 * i + 1] * Rs[3 + j] + E[3 * i + 2] * Rs[6 + j];
    }
}

typedef void (*NormalEquations)(i64 S, i64 M, i64 P, const vd *Rw, const vd *pw, const i64 *parent, const double *axes, const i64 *naxes, const i64 *col, const uint8_t *anc, const i64 *seg_of,
                                const vd *x, const vd *r, const vd *w, Moments *mo, vd *H, vd *Hs, vd *g);
typedef vl (*CholeskySolve)(i64 n, const vd *A, const vd *b, vd *L, vd *out, vd *inv);

/* one copy of the normal equations and of the Cholesky solve per size: every loop bound a constant */
#define NE_COPY(name, BALL, SS, PP)                                                                                                                                                     \
    static void name(i64 S, i64 M, i64 P, const vd *Rw, const vd *pw, const i64 *parent, const double *axes, const i64 *naxes, const i64 *col, const uint8_t *anc, const i64 *seg_of,         \
                     const vd *x, const vd *r, const vd *w, Moments *mo, vd *H, vd *Hs, vd *g) {                                                                                            \
        (void)S;                                                                                                                                                                         \
        (void)P;                                                                                                                                                                         \
        normal_equations(BALL, SS, M, PP, Rw, pw, parent, axes, naxes, col, anc, seg_of, x, r, w, mo, H, Hs, g);                                                                          \
    }
NE_COPY(ne_ball3, 1, 3, 12)
NE_COPY(ne_ball5, 1, 5, 18)
NE_COPY(ne_ball7, 1, 7, 24)
NE_COPY(ne_any, 0, S, P)
#define CHOL_COPY(name, NN)                                                                 \
    static vl name(i64 n, const vd *A, const vd *b, vd *L, vd *out, vd *inv) {              \
        (void)n;                                                                            \
        return cholesky_solve(NN, A, b, L, out, inv);                                       \
    }
CHOL_COPY(chol12, 12)
CHOL_COPY(chol18, 18)
CHOL_COPY(chol24, 24)
CHOL_COPY(chol_any, n)

static double dmax2(double a, double b) { return b > a ? b : a; } /* Python's max(a, b) */
static double dmin2(double a, double b) { return b < a ? b : a; } /* Python's min(a, b) */

/* every lane's m ? a : b over n vectors, into a */
static void select_into(i64 n, vl m, vd *a, const vd *b) {
    for (i64 i = 0; i < n; i++) a[i] = vsel(m, b[i], a[i]);
}

/* A point's world poses (Rw (S, 3, 3), pw (S, 3)), model markers x and residuals r (M, 3): what the normal equations read. */
typedef struct {
    vd *Rw, *pw, *x, *r;
} World;

/* dst's lanes m take src's */
static void take_world(i64 S, i64 M, vl m, World *dst, const World *src) {
    select_into(9 * S, m, dst->Rw, src->Rw);
    select_into(3 * S, m, dst->pw, src->pw);
    select_into(3 * M, m, dst->x, src->x);
    select_into(3 * M, m, dst->r, src->r);
}

/*
 * LM for frames [0, N): R (N, S, 3, 3) and p (N, 3) hold the start and receive the solution;
 * converged (N,) bytes, iterations (N,), cost (N,) and initial_cost (N,) are written.
 * weights (N, M) must already be 0 where a marker is missing.
 */
static int solve_impl(NormalEquations normal_eq, CholeskySolve chol, i64 P, i64 N, i64 S, i64 M, const double *markers, const double *weights, double *R, double *p, const i64 *parent, const double *jc, const double *axes, const i64 *naxes, const i64 *col,
                        const uint8_t *anc, const i64 *seg_of, const double *local, i64 max_iter, double xtol, double gtol, double noise_eps, uint8_t *converged, i64 *iterations, double *cost_out,
                        double *init_out) {
    /* per lane: the frame's markers and weights; the kept point (Rf, pf), its world poses, model markers and residuals;
       the same of the candidate (n suffix); the moments, the normal equations and the step */
    i64 nv = 3 * M + M + 9 * S + 3 + 2 * (9 * S + 3 * S + 6 * M) + 9 * S + 3 + 37 * S + 4 * P * P + 5 * P;
    vd *buf = NULL;
    if (posix_memalign((void **)&buf, 64, sizeof(vd) * (size_t)nv) != 0) return -1;
    memset(buf, 0, sizeof(vd) * (size_t)nv);
    vd *q = buf;
#define TAKE(name, n) vd *name = q; q += (n)
    TAKE(y, 3 * M);
    TAKE(w, M);
    TAKE(Rf, 9 * S);
    TAKE(pf, 3);
    TAKE(Rw, 9 * S);
    TAKE(pw, 3 * S);
    TAKE(x, 3 * M);
    TAKE(r, 3 * M);
    TAKE(Rwn, 9 * S);
    TAKE(pwn, 3 * S);
    TAKE(xn, 3 * M);
    TAKE(rn, 3 * M);
    TAKE(Rn, 9 * S);
    TAKE(pn, 3);
    Moments mo;
    mo.W = q; q += S;
    mo.m1 = q; q += 3 * S;
    mo.M2 = q; q += 9 * S;
    mo.qs = q; q += 3 * S;
    mo.ps = q; q += 3 * S;
    mo.Nm = q; q += 9 * S;
    mo.Aw = q; q += 9 * S;
    TAKE(H, P * P);
    TAKE(Hs, P * P);
    TAKE(A, P * P);
    TAKE(Lc, P * P);
    TAKE(g, P);
    TAKE(delta, P);
    TAKE(delta2, P);
    TAKE(dinv, P);
    TAKE(damp, P);
#undef TAKE
    World kept = {Rw, pw, x, r}, cand = {Rwn, pwn, xn, rn};
    i64 frame[LN] = {0}, next = 0;
    double c[LN] = {0}, z[LN] = {0}, lam[LN];
    FL lam[l] = 1e-3;
    vl active = LB(0);
    vd cn, zn;
    /* a lane takes frames until it has one worth iterating, or none are left */
    vl load = LB(-1);
    for (;;) {
        if (vany(load)) {
            FL if (load[l]) {
                active[l] = 0;
                if (next >= N) continue;
                i64 n = frame[l] = next++;
                for (i64 i = 0; i < 3 * M; i++) y[i][l] = markers[3 * M * n + i];
                for (i64 i = 0; i < M; i++) w[i][l] = weights[M * n + i];
                for (i64 i = 0; i < 9 * S; i++) Rf[i][l] = R[9 * S * n + i];
                for (int i = 0; i < 3; i++) pf[i][l] = p[3 * n + i];
                active[l] = -1;
            }
            forward(S, Rf, pf, parent, jc, Rwn, pwn);
            residuals(M, Rwn, pwn, seg_of, local, y, w, xn, rn, &cn, &zn);
            take_world(S, M, load, &kept, &cand);
            vl again = LB(0);
            FL if (load[l] && active[l]) {
                i64 n = frame[l];
                int finite = 1;
                for (i64 i = 0; i < 9 * S; i++)
                    if (!isfinite(R[9 * S * n + i])) finite = 0;
                converged[n] = 0;
                iterations[n] = 0;
                c[l] = cn[l];
                z[l] = zn[l] * noise_eps;
                lam[l] = 1e-3;
                init_out[n] = cost_out[n] = c[l];
                if (!(finite && isfinite(c[l])) || max_iter <= 0) again[l] = -1; /* nothing to iterate: the start is the answer */
            }
            load = again;
            if (vany(load)) continue;
        }
        if (!vany(active)) break;
        normal_eq(S, M, P, Rw, pw, parent, axes, naxes, col, anc, seg_of, x, r, w, &mo, H, Hs, g);
        vd dmax = VB(0.0), lamv;
        FL lamv[l] = lam[l];
        for (i64 i = 0; i < P; i++) dmax = vsel(H[P * i + i] > dmax, H[P * i + i], dmax);
        for (i64 i = 0; i < P; i++) g[i] = -g[i];
        /* the Newton step where the damped full Hessian is positive definite, else Gauss-Newton */
        for (i64 i = 0; i < P; i++) damp[i] = lamv * (H[P * i + i] + 1e-9 * dmax + 1e-15);
        for (i64 i = 0; i < P; i++) {
            for (i64 j = 0; j < P; j++) A[P * i + j] = H[P * i + j] + Hs[P * i + j];
            A[P * i + i] += damp[i];
        }
        vl ok = chol(P, A, g, Lc, delta, dinv);
        vl failed = active & ~ok, lost = LB(0);
        if (vany(failed)) {
            for (i64 i = 0; i < P; i++) {
                for (i64 j = 0; j < P; j++) A[P * i + j] = H[P * i + j];
                A[P * i + i] += damp[i];
            }
            vl ok2 = chol(P, A, g, Lc, delta2, dinv);
            select_into(P, failed, delta, delta2);
            lost = failed & ~ok2; /* neither is positive definite: the frame stops where it is */
        }
        retract(S, Rf, pf, delta, axes, naxes, col, Rn, pn);
        forward(S, Rn, pn, parent, jc, Rwn, pwn);
        residuals(M, Rwn, pwn, seg_of, local, y, w, xn, rn, &cn, &zn);
        vd stepv = VB(0.0), gradv = VB(0.0);
        for (i64 i = 0; i < P; i++) { /* dmax2 lane by lane */
            vd d = vabs(delta[i]), e = vabs(g[i]);
            stepv = vsel(d > stepv, d, stepv);
            gradv = vsel(e > gradv, e, gradv);
        }
        vl accept = LB(0);
        FL if (active[l]) {
            i64 n = frame[l];
            if (lost[l]) {
                cost_out[n] = c[l];
                load[l] = -1;
                continue;
            }
            iterations[n] += 1;
            int acc = cn[l] <= c[l] + z[l];
            double step = stepv[l], grad = gradv[l];
            int done = step < xtol || grad <= gtol * dmax2(c[l], 1e-300) || c[l] == 0.0;
            if (acc) {
                accept[l] = -1;
                c[l] = cn[l];
                z[l] = zn[l] * noise_eps;
                lam[l] = dmax2(lam[l] / 100.0, 1e-12);
            } else {
                lam[l] = dmin2(lam[l] * 4.0, 1e12);
            }
            if (done) converged[n] = 1;
            if (done || iterations[n] >= max_iter) {
                cost_out[n] = c[l];
                load[l] = -1;
            }
        }
        select_into(9 * S, accept, Rf, Rn);
        select_into(3, accept, pf, pn);
        take_world(S, M, accept, &kept, &cand);
        FL if (load[l]) { /* the lane's frame is done: its pose out */
            i64 n = frame[l];
            for (i64 i = 0; i < 9 * S; i++) R[9 * S * n + i] = Rf[i][l];
            for (int i = 0; i < 3; i++) p[3 * n + i] = pf[i][l];
        }
    }
    free(buf);
    return 0;
}

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define SOLVE_LANES CAT(bp_gom_solve_lanes, LN)

/* GOM on frames [0, N), LN at a time (the arguments are bp_gom_solve_frames'). */
int SOLVE_LANES(i64 N, i64 S, i64 M, const double *markers, const double *weights, double *R, double *p, const i64 *parent, const double *jc, const double *axes, const i64 *naxes, const i64 *col,
                        const uint8_t *anc, const i64 *seg_of, const double *local, i64 max_iter, double xtol, double gtol, double noise_eps, uint8_t *converged, i64 *iterations, double *cost_out,
                        double *init_out) {
    i64 P = col[S - 1] + naxes[S - 1];
    int ball = 1;
    for (i64 s = 0; s < S; s++)
        if (naxes[s] != 3 || col[s] != 3 + 3 * s) ball = 0;
    NormalEquations ne = ne_any;
    CholeskySolve chol = chol_any;
    if (ball && S == 3) ne = ne_ball3, chol = chol12;
    if (ball && S == 5) ne = ne_ball5, chol = chol18;
    if (ball && S == 7) ne = ne_ball7, chol = chol24;
    return solve_impl(ne, chol, P, N, S, M, markers, weights, R, p, parent, jc, axes, naxes, col, anc, seg_of, local, max_iter, xtol, gtol, noise_eps, converged, iterations, cost_out, init_out);
}

#ifndef BP_VARIANT_ONLY

#ifdef BP_WITH_AVX2
int bp_gom_solve_lanes4(i64 N, i64 S, i64 M, const double *markers, const double *weights, double *R, double *p, const i64 *parent, const double *jc, const double *axes, const i64 *naxes, const i64 *col,
                        const uint8_t *anc, const i64 *seg_of, const double *local, i64 max_iter, double xtol, double gtol, double noise_eps, uint8_t *converged, i64 *iterations, double *cost_out,
                        double *init_out);
#endif

/* The frames solved at a time here: 4 where the AVX2 copy is built and the CPU has AVX2, else LN. */
int bp_gom_lanes(void) {
#ifdef BP_WITH_AVX2
    if (__builtin_cpu_supports("avx2")) return 4;
#endif
    return LN;
}

/*
 * GOM's damped Newton iteration on frames [0, N): see solve_impl. markers (N, M, 3), weights (N, M), R (N, S, 3, 3) and p (N, 3)
 * in and out; the model as the Numba kernel takes it; converged, iterations, cost_out and init_out (N,) out.
 */
int bp_gom_solve_frames(i64 N, i64 S, i64 M, const double *markers, const double *weights, double *R, double *p, const i64 *parent, const double *jc, const double *axes, const i64 *naxes, const i64 *col,
                        const uint8_t *anc, const i64 *seg_of, const double *local, i64 max_iter, double xtol, double gtol, double noise_eps, uint8_t *converged, i64 *iterations, double *cost_out,
                        double *init_out) {
#ifdef BP_WITH_AVX2
    if (bp_gom_lanes() == 4)
        return bp_gom_solve_lanes4(N, S, M, markers, weights, R, p, parent, jc, axes, naxes, col, anc, seg_of, local, max_iter, xtol, gtol, noise_eps, converged, iterations, cost_out, init_out);
#endif
    return SOLVE_LANES(N, S, M, markers, weights, R, p, parent, jc, axes, naxes, col, anc, seg_of, local, max_iter, xtol, gtol, noise_eps, converged, iterations, cost_out, init_out);
}

/* ---- SOM: QCP ---------------------------------------------------------------- */

static double det3(double a00, double a01, double a02, double a10, double a11, double a12, double a20, double a21, double a22) {
    return a00 * (a11 * a22 - a12 * a21) - a01 * (a10 * a22 - a12 * a20) + a02 * (a10 * a21 - a11 * a20);
}

/* Determinant of the 3x3 minor of the 4x4 A without row i and column j. */
static double minor4(const double *A, int i, int j) {
    int r0 = i == 0 ? 1 : 0, r1 = i <= 1 ? 2 : 1, r2 = i <= 2 ? 3 : 2;
    int k0 = j == 0 ? 1 : 0, k1 = j <= 1 ? 2 : 1, k2 = j <= 2 ? 3 : 2;
    return det3(A[4 * r0 + k0], A[4 * r0 + k1], A[4 * r0 + k2], A[4 * r1 + k0], A[4 * r1 + k1], A[4 * r1 + k2], A[4 * r2 + k0], A[4 * r2 + k1], A[4 * r2 + k2]);
}

/* Least-squares rigid fit y ≈ R x + v of one cluster of m markers; returns the residual, or NaN (degenerate). */
static double qcp(i64 m, const double *local, const double *y, double *R, double *v) {
    double S[9], K[16], A[16];
    double xb0 = 0.0, xb1 = 0.0, xb2 = 0.0, yb0 = 0.0, yb1 = 0.0, yb2 = 0.0;
    for (i64 k = 0; k < m; k++) {
        xb0 += local[3 * k];
        xb1 += local[3 * k + 1];
        xb2 += local[3 * k + 2];
        yb0 += y[3 * k];
        yb1 += y[3 * k + 1];
        yb2 += y[3 * k + 2];
    }
    double xb[3] = {xb0 / m, xb1 / m, xb2 / m}, yb[3] = {yb0 / m, yb1 / m, yb2 / m};
    for (int i = 0; i < 9; i++) S[i] = 0.0;
    double G = 0.0;
    for (i64 k = 0; k < m; k++)
        for (int i = 0; i < 3; i++) {
            double xi = local[3 * k + i] - xb[i];
            G += xi * xi;
            double yi = y[3 * k + i] - yb[i];
            G += yi * yi;
            for (int j = 0; j < 3; j++) S[3 * i + j] += xi * (y[3 * k + j] - yb[j]);
        }
    double Sxx = S[0], Sxy = S[1], Sxz = S[2], Syx = S[3], Syy = S[4], Syz = S[5], Szx = S[6], Szy = S[7], Szz = S[8];
    K[0] = Sxx + Syy + Szz;
    K[1] = Syz - Szy;
    K[2] = Szx - Sxz;
    K[3] = Sxy - Syx;
    K[5] = Sxx - Syy - Szz;
    K[6] = Sxy + Syx;
    K[7] = Szx + Sxz;
    K[10] = -Sxx + Syy - Szz;
    K[11] = Syz + Szy;
    K[15] = -Sxx - Syy + Szz;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < i; j++) K[4 * i + j] = K[4 * j + i];
    /* characteristic polynomial λ^4 + c2 λ^2 + c1 λ + c0 (K is traceless) */
    double c2 = 0.0;
    for (int i = 0; i < 9; i++) c2 += S[i] * S[i];
    c2 *= -2.0;
    double c1 = -8.0 * det3(Sxx, Sxy, Sxz, Syx, Syy, Syz, Szx, Szy, Szz);
    double c0 = 0.0;
    for (int j = 0; j < 4; j++) c0 += (j % 2 == 0 ? 1.0 : -1.0) * K[j] * minor4(K, 0, j);
    double lam = 0.5 * G;
    for (int it = 0; it < 50; it++) {
        double l2 = lam * lam;
        double f = (l2 + c2) * l2 + c1 * lam + c0;
        double df = 4.0 * l2 * lam + 2.0 * c2 * lam + c1;
        if (df == 0.0) break;
        double nw = lam - f / df;
        if (fabs(nw - lam) <= 1e-15 * fabs(nw)) {
            lam = nw;
            break;
        }
        lam = nw;
    }
    double e = G - 2.0 * lam;
    if (e < 0.0) e = 0.0;
    /* eigenvector: the largest column of adj(K − λI) */
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) A[4 * i + j] = K[4 * i + j] - (i == j ? lam : 0.0);
    double best = -1.0, q0 = 0.0, q1 = 0.0, q2 = 0.0, q3 = 0.0;
    for (int j = 0; j < 4; j++) { /* adj(A) is symmetric: its column j is the cofactors of row j */
        double sg = j % 2 == 0 ? 1.0 : -1.0;
        double a0 = minor4(A, j, 0) * sg, a1 = -minor4(A, j, 1) * sg, a2 = minor4(A, j, 2) * sg, a3 = -minor4(A, j, 3) * sg;
        double nrm = a0 * a0 + a1 * a1 + a2 * a2 + a3 * a3;
        if (nrm > best) {
            best = nrm;
            q0 = a0;
            q1 = a1;
            q2 = a2;
            q3 = a3;
        }
    }
    double scale = 0.5 * G;
    double floor_ = 1e-9 * scale * scale * scale;
    if (!(best > floor_ * floor_)) {
        for (int i = 0; i < 3; i++) v[i] = NAN;
        for (int i = 0; i < 9; i++) R[i] = NAN;
        return NAN;
    }
    double n = sqrt(best);
    q0 /= n;
    q1 /= n;
    q2 /= n;
    q3 /= n;
    R[0] = q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3;
    R[1] = 2.0 * (q1 * q2 - q0 * q3);
    R[2] = 2.0 * (q1 * q3 + q0 * q2);
    R[3] = 2.0 * (q1 * q2 + q0 * q3);
    R[4] = q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3;
    R[5] = 2.0 * (q2 * q3 - q0 * q1);
    R[6] = 2.0 * (q1 * q3 - q0 * q2);
    R[7] = 2.0 * (q2 * q3 + q0 * q1);
    R[8] = q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3;
    for (int i = 0; i < 3; i++) v[i] = yb[i] - (R[3 * i] * xb[0] + R[3 * i + 1] * xb[1] + R[3 * i + 2] * xb[2]);
    return e;
}

/* SOM of every segment in every frame: markers (N, M, 3), local (M, 3); R (N, S, 3, 3), p (N, S, 3), e (N, S) written. */
int bp_som_segment_fits(i64 N, i64 S, i64 M, const double *markers, const double *local, const i64 *first, const i64 *count, double *R, double *p, double *e) {
    for (i64 n = 0; n < N; n++)
        for (i64 s = 0; s < S; s++) {
            i64 a = first[s];
            e[S * n + s] = qcp(count[s], local + 3 * a, markers + 3 * (M * n + a), R + 9 * (S * n + s), p + 3 * (S * n + s));
        }
    return 0;
}

/* The source's version, so that a stale library is never loaded for a newer source. */
int bp_abi_version(void) { return 2; }

#endif /* BP_VARIANT_ONLY */
