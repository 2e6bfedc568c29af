/* OpenSim IK's kernel in C: the same iteration, operation for operation, as bonepose/osim/kernel.py's Numba
 * kernel (which stays as the fallback), loaded through ctypes by bonepose.osim.native. See kernel.py for the
 * algorithm; the comments here say only where the C differs in form. Built with -ffp-contract=off, so every
 * operation rounds as in the Numba kernel. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define BP_IK_ABI 1

typedef struct {
    int64_t nj, na, nb, nm, nc, nf, nq, nt;
    const int64_t *j_parent, *j_child, *j_ax0, *ax_rot, *ax_coord, *ax_fun;
    const int64_t *f_kind, *f_off, *f_n, *b_joint, *m_body, *c_dep, *c_ind, *c_fun;
    const int64_t *free_, *free_of, *task_k;
    const double *j_pR, *j_pp, *j_cR, *j_cp, *ax_dir, *f_scale, *fp, *m_loc, *c_scale;
    const double *w, *qfix, *lo, *hi, *task_w, *task_v;
} Model;

typedef struct {
    double *q, *dq_dep, *d2q_dep, *BR, *Bp, *AXW, *JO, *av, *adv, *ad2, *XM;
    int64_t *ecol, *eax, *ejnt, *mcol;
    double *echain, *echain2, *evec, *mvec;
} Scratch;

int bp_ik_abi_version(void) { return BP_IK_ABI; }

static void fval(const Model *m, int64_t fid, double u, double *v, double *dv, double *d2) {
    int64_t k = m->f_kind[fid], o = m->f_off[fid], n = m->f_n[fid];
    double s = m->f_scale[fid];
    const double *fp = m->fp;
    if (k == 0) { *v = s * fp[o]; *dv = 0.0; *d2 = 0.0; return; }
    if (k == 1) { *v = s * (fp[o] * u + fp[o + 1]); *dv = s * fp[o]; *d2 = 0.0; return; }
    if (k == 4) {
        double p = 0.0, dp = 0.0, d2p = 0.0;
        for (int64_t i = 0; i < n; i++) {
            d2p = d2p * u + 2.0 * dp;
            dp = dp * u + p;
            p = p * u + fp[o + i];
        }
        *v = s * p; *dv = s * dp; *d2 = s * d2p;
        return;
    }
    int64_t xs = o, ys = o + n;
    if (k == 3) {
        int64_t i = 0;
        while (i < n - 2 && u >= fp[xs + i + 1]) i++;
        double slope = (fp[ys + i + 1] - fp[ys + i]) / (fp[xs + i + 1] - fp[xs + i]);
        *v = s * (fp[ys + i] + slope * (u - fp[xs + i])); *dv = s * slope; *d2 = 0.0;
        return;
    }
    int64_t bs = o + 2 * n, cs = o + 3 * n, ds = o + 4 * n;
    if (u < fp[xs]) { *v = s * (fp[ys] + (u - fp[xs]) * fp[bs]); *dv = s * fp[bs]; *d2 = 0.0; return; }
    if (u > fp[xs + n - 1]) {
        *v = s * (fp[ys + n - 1] + (u - fp[xs + n - 1]) * fp[bs + n - 1]); *dv = s * fp[bs + n - 1]; *d2 = 0.0;
        return;
    }
    int64_t lo = 0, hi = n - 1;
    while (hi - lo > 1) {
        int64_t mid = (lo + hi) / 2;
        if (fp[xs + mid] <= u) lo = mid; else hi = mid;
    }
    double t = u - fp[xs + lo], b = fp[bs + lo], c = fp[cs + lo], d = fp[ds + lo];
    *v = s * (fp[ys + lo] + t * (b + t * (c + t * d)));
    *dv = s * (b + t * (2.0 * c + 3.0 * t * d));
    *d2 = s * (2.0 * c + 6.0 * t * d);
}

static void rot(const double *axis, double ang, double *out) {
    double c = cos(ang), s = sin(ang), x = axis[0], y = axis[1], z = axis[2], t = 1.0 - c;
    out[0] = c + t * x * x; out[1] = t * x * y - s * z; out[2] = t * x * z + s * y;
    out[3] = t * x * y + s * z; out[4] = c + t * y * y; out[5] = t * y * z - s * x;
    out[6] = t * x * z - s * y; out[7] = t * y * z + s * x; out[8] = c + t * z * z;
}

static void matmul(const double *A, const double *B, double *out) {
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            out[3 * i + k] = A[3 * i] * B[k] + A[3 * i + 1] * B[3 + k] + A[3 * i + 2] * B[6 + k];
}

/* The dependent coordinate k's free column and its chain factors (col < 0: none). */
static int64_t through_coupler(const Model *m, const Scratch *sc, int64_t k, double *chain, double *chain2) {
    int64_t col = -1;
    for (int64_t c = 0; c < m->nc; c++)
        if (m->c_dep[c] == k && m->free_of[m->c_ind[c]] >= 0) {
            col = m->free_of[m->c_ind[c]];
            *chain = sc->dq_dep[k];
            *chain2 = sc->d2q_dep[k];
        }
    return col;
}

static double evaluate(const Model *m, Scratch *sc, const double *x, int want_jac, const double *obs, double *H,
                       double *H2, double *g, double *S_out) {
    const int64_t nq = m->nq, nf = m->nf;
    double *q = sc->q, *BR = sc->BR, *Bp = sc->Bp, *AXW = sc->AXW, *JO = sc->JO, *XM = sc->XM;
    double tmp[9], tmp2[9], RM[9];
    for (int64_t k = 0; k < nq; k++) { q[k] = m->qfix[k]; sc->dq_dep[k] = 0.0; sc->d2q_dep[k] = 0.0; }
    for (int64_t i = 0; i < nf; i++) q[m->free_[i]] = x[i];
    for (int64_t c = 0; c < m->nc; c++) {
        double v, dv, d2;
        fval(m, m->c_fun[c], q[m->c_ind[c]], &v, &dv, &d2);
        q[m->c_dep[c]] = m->c_scale[c] * v;
        sc->dq_dep[m->c_dep[c]] = m->c_scale[c] * dv;
        sc->d2q_dep[m->c_dep[c]] = m->c_scale[c] * d2;
    }
    for (int64_t j = 0; j < m->nj; j++) {
        int64_t pb = m->j_parent[j], cb = m->j_child[j];
        const double *pR = m->j_pR + 9 * j, *pp = m->j_pp + 3 * j;
        if (pb < 0) {
            for (int a = 0; a < 9; a++) tmp[a] = pR[a];
            for (int a = 0; a < 3; a++) JO[3 * j + a] = pp[a];
        } else {
            const double *R = BR + 9 * pb;
            matmul(R, pR, tmp);
            for (int a = 0; a < 3; a++)
                JO[3 * j + a] = Bp[3 * pb + a] + R[3 * a] * pp[0] + R[3 * a + 1] * pp[1] + R[3 * a + 2] * pp[2];
        }
        for (int a = 0; a < 9; a++) RM[a] = tmp[a];
        for (int64_t ax = m->j_ax0[j]; ax < m->j_ax0[j + 1]; ax++) {
            int64_t k = m->ax_coord[ax];
            double u = k >= 0 ? q[k] : 0.0, v, dv, d2;
            fval(m, m->ax_fun[ax], u, &v, &dv, &d2);
            sc->av[ax] = v; sc->adv[ax] = dv; sc->ad2[ax] = d2;
            const double *d = m->ax_dir + 3 * ax;
            if (m->ax_rot[ax] == 1) {
                for (int a = 0; a < 3; a++) AXW[3 * ax + a] = RM[3 * a] * d[0] + RM[3 * a + 1] * d[1] + RM[3 * a + 2] * d[2];
                rot(d, v, tmp2);
                matmul(RM, tmp2, BR + 9 * cb);
                for (int a = 0; a < 9; a++) RM[a] = BR[9 * cb + a];
            } else {
                for (int a = 0; a < 3; a++) {
                    AXW[3 * ax + a] = tmp[3 * a] * d[0] + tmp[3 * a + 1] * d[1] + tmp[3 * a + 2] * d[2];
                    JO[3 * j + a] += v * AXW[3 * ax + a];
                }
            }
        }
        const double *cR = m->j_cR + 9 * j, *cp = m->j_cp + 3 * j;
        double *Rc = BR + 9 * cb;
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++)
                Rc[3 * a + b] = RM[3 * a] * cR[3 * b] + RM[3 * a + 1] * cR[3 * b + 1] + RM[3 * a + 2] * cR[3 * b + 2];
        for (int a = 0; a < 3; a++)
            Bp[3 * cb + a] = JO[3 * j + a] - (Rc[3 * a] * cp[0] + Rc[3 * a + 1] * cp[1] + Rc[3 * a + 2] * cp[2]);
    }
    if (want_jac) {
        memset(g, 0, (size_t)nf * sizeof(double));
        memset(H, 0, (size_t)(nf * nf) * sizeof(double));
        memset(H2, 0, (size_t)(nf * nf) * sizeof(double));
    }
    double cost = 0.0, S = 0.0;
    for (int64_t mk = 0; mk < m->nm; mk++) {
        int64_t b = m->m_body[mk];
        const double *R = BR + 9 * b, *loc = m->m_loc + 3 * mk, *o = obs + 3 * mk;
        double *xm = XM + 3 * mk;
        for (int a = 0; a < 3; a++)
            xm[a] = Bp[3 * b + a] + R[3 * a] * loc[0] + R[3 * a + 1] * loc[1] + R[3 * a + 2] * loc[2];
        if (!(isfinite(o[0]) && isfinite(o[1]) && isfinite(o[2])) || m->w[mk] <= 0) continue;
        double r0 = xm[0] - o[0], r1 = xm[1] - o[1], r2 = xm[2] - o[2];
        cost += 0.5 * m->w[mk] * (r0 * r0 + r1 * r1 + r2 * r2);
        S += m->w[mk];
        if (!want_jac) continue;
        int64_t ne = 0;
        int64_t j = m->b_joint[b];
        while (j >= 0) {
            for (int64_t ax = m->j_ax0[j]; ax < m->j_ax0[j + 1]; ax++) {
                int64_t k = m->ax_coord[ax];
                if (k < 0) continue;
                int64_t col = m->free_of[k];
                double chain = 1.0, chain2 = 0.0;
                if (col < 0) {
                    col = through_coupler(m, sc, k, &chain, &chain2);
                    if (col < 0) continue;
                }
                double fac = sc->adv[ax] * chain;
                if (fac == 0.0 && sc->ad2[ax] == 0.0 && chain2 == 0.0) continue;
                double *ev = sc->evec + 3 * ne;
                const double *u = AXW + 3 * ax;
                if (m->ax_rot[ax] == 1) {
                    double e0 = xm[0] - JO[3 * j], e1 = xm[1] - JO[3 * j + 1], e2 = xm[2] - JO[3 * j + 2];
                    ev[0] = u[1] * e2 - u[2] * e1;
                    ev[1] = u[2] * e0 - u[0] * e2;
                    ev[2] = u[0] * e1 - u[1] * e0;
                } else {
                    ev[0] = u[0]; ev[1] = u[1]; ev[2] = u[2];
                }
                sc->ecol[ne] = col;
                sc->eax[ne] = ax;
                sc->ejnt[ne] = j;
                sc->echain[ne] = fac;
                sc->echain2[ne] = sc->ad2[ax] * chain * chain + sc->adv[ax] * chain2;
                ne++;
            }
            int64_t pb = m->j_parent[j];
            j = pb >= 0 ? m->b_joint[pb] : -1;
        }
        double wm = m->w[mk];
        int64_t nmg = 0;  /* Gauss-Newton: each coordinate's entries summed into its column first */
        for (int64_t e = 0; e < ne; e++) {
            int64_t slot = -1;
            for (int64_t t = 0; t < nmg; t++)
                if (sc->mcol[t] == sc->ecol[e]) { slot = t; break; }
            if (slot < 0) {
                slot = nmg++;
                sc->mcol[slot] = sc->ecol[e];
                sc->mvec[3 * slot] = 0.0; sc->mvec[3 * slot + 1] = 0.0; sc->mvec[3 * slot + 2] = 0.0;
            }
            const double *ee = sc->evec + 3 * e;
            double fe = sc->echain[e];
            sc->mvec[3 * slot] += fe * ee[0];
            sc->mvec[3 * slot + 1] += fe * ee[1];
            sc->mvec[3 * slot + 2] += fe * ee[2];
        }
        for (int64_t a = 0; a < nmg; a++) {
            int64_t ca = sc->mcol[a];
            const double *va = sc->mvec + 3 * a;
            g[ca] += wm * (va[0] * r0 + va[1] * r1 + va[2] * r2);
            for (int64_t b2 = a; b2 < nmg; b2++) {
                const double *vb = sc->mvec + 3 * b2;
                double hv = wm * (va[0] * vb[0] + va[1] * vb[1] + va[2] * vb[2]);
                H[ca * nf + sc->mcol[b2]] += hv;
                if (b2 != a) H[sc->mcol[b2] * nf + ca] += hv;
            }
        }
        for (int64_t e = 0; e < ne; e++) {
            int64_t ce = sc->ecol[e];
            double fe = sc->echain[e];
            const double *ee = sc->evec + 3 * e;
            double rv = ee[0] * r0 + ee[1] * r1 + ee[2] * r2;
            H2[ce * nf + ce] += wm * sc->echain2[e] * rv;
            int64_t axe = sc->eax[e];
            if (m->ax_rot[axe] == 0) continue;
            double ue0 = AXW[3 * axe], ue1 = AXW[3 * axe + 1], ue2 = AXW[3 * axe + 2];
            for (int64_t f = 0; f < ne; f++) {
                int64_t af = sc->eax[f];
                int same = sc->ejnt[f] == sc->ejnt[e];
                if (f != e && ((same && af < axe) || (!same && f > e))) continue;
                const double *ef = sc->evec + 3 * f;
                double s0, s1, s2;
                if (m->ax_rot[af] == 1) {
                    s0 = ue1 * ef[2] - ue2 * ef[1];
                    s1 = ue2 * ef[0] - ue0 * ef[2];
                    s2 = ue0 * ef[1] - ue1 * ef[0];
                } else if (same) {
                    continue;
                } else {
                    const double *uf = AXW + 3 * af;
                    s0 = ue1 * uf[2] - ue2 * uf[1];
                    s1 = ue2 * uf[0] - ue0 * uf[2];
                    s2 = ue0 * uf[1] - ue1 * uf[0];
                }
                double c2 = wm * fe * sc->echain[f] * (s0 * r0 + s1 * r1 + s2 * r2);
                H2[ce * nf + sc->ecol[f]] += c2;
                if (f != e) H2[sc->ecol[f] * nf + ce] += c2;
            }
        }
    }
    for (int64_t t = 0; t < m->nt; t++) {
        int64_t k = m->task_k[t];
        double dv = q[k] - m->task_v[t];
        cost += 0.5 * S * m->task_w[t] * dv * dv;
        if (!want_jac) continue;
        int64_t col = m->free_of[k];
        double fac = 1.0, chain2 = 0.0;
        if (col < 0) {
            fac = 0.0;
            col = through_coupler(m, sc, k, &fac, &chain2);
            if (col < 0) continue;
        }
        H[col * nf + col] += S * m->task_w[t] * fac * fac;
        g[col] += S * m->task_w[t] * fac * dv;
        if (m->free_of[k] < 0) H2[col * nf + col] += S * m->task_w[t] * dv * sc->d2q_dep[k];
    }
    *S_out = S;
    return cost;
}

static int cholesky_solve(double *A, const double *b, double *out, int64_t n) {
    for (int64_t i = 0; i < n; i++)
        for (int64_t k = 0; k <= i; k++) {
            double s = A[i * n + k];
            for (int64_t p = 0; p < k; p++) s -= A[i * n + p] * A[k * n + p];
            if (i == k) {
                if (!(s > 0.0)) return 0;
                A[i * n + i] = sqrt(s);
            } else {
                A[i * n + k] = s / A[k * n + k];
            }
        }
    for (int64_t i = 0; i < n; i++) {
        double s = b[i];
        for (int64_t p = 0; p < i; p++) s -= A[i * n + p] * out[p];
        out[i] = s / A[i * n + i];
    }
    for (int64_t i = n - 1; i >= 0; i--) {
        double s = out[i];
        for (int64_t p = i + 1; p < n; p++) s -= A[p * n + i] * out[p];
        out[i] = s / A[i * n + i];
    }
    return 1;
}

int bp_ik_track(const Model *m, int64_t n_frames, const double *obs, const double *x0, int64_t max_iter,
                double step_tol, double mu0, double mu_down, double newton_step, double jump, double cost_noise,
                double *out_x, double *out_xm, int64_t *out_iter, int64_t *out_conv) {
    const int64_t nf = m->nf, nq = m->nq, na = m->na, nm = m->nm;
    Scratch sc;
    size_t nd = (size_t)(3 * nq + 9 * m->nb + 3 * m->nb + 3 * na + 3 * m->nj + 3 * na + 3 * nm + 2 * na + 6 * na);
    size_t nmat = (size_t)(nf * nf);
    double *pool = malloc(sizeof(double) * (nd + 6 * nmat + 8 * (size_t)nf + 1));
    int64_t *ipool = malloc(sizeof(int64_t) * (size_t)(4 * na + 1));
    char *held = malloc((size_t)nf + 1);
    if (!pool || !ipool || !held) { free(pool); free(ipool); free(held); return -1; }
    double *p = pool;
    sc.q = p; p += nq; sc.dq_dep = p; p += nq; sc.d2q_dep = p; p += nq;
    sc.BR = p; p += 9 * m->nb; sc.Bp = p; p += 3 * m->nb; sc.AXW = p; p += 3 * na; sc.JO = p; p += 3 * m->nj;
    sc.av = p; p += na; sc.adv = p; p += na; sc.ad2 = p; p += na; sc.XM = p; p += 3 * nm;
    sc.echain = p; p += na; sc.echain2 = p; p += na; sc.evec = p; p += 3 * na; sc.mvec = p; p += 3 * na;
    double *H = p; p += nmat; double *H2 = p; p += nmat; double *Hn = p; p += nmat; double *H2n = p; p += nmat;
    double *A = p; p += nmat; p += nmat;
    double *g = p; p += nf; double *gn = p; p += nf; double *rhs = p; p += nf; double *step = p; p += nf;
    double *x = p; p += nf; double *xn = p; p += nf; double *xdef = p; p += nf; double *xbest = p; p += nf;
    sc.ecol = ipool; sc.eax = ipool + na; sc.ejnt = ipool + 2 * na; sc.mcol = ipool + 3 * na;
    double *xstart = malloc(sizeof(double) * (size_t)(2 * nf + 1));
    if (!xstart) { free(pool); free(ipool); free(held); return -1; }
    double *xprev = xstart + nf;
    for (int64_t i = 0; i < nf; i++) {
        double v = x0[i];
        v = v < m->lo[i] ? m->lo[i] : v;
        v = v > m->hi[i] ? m->hi[i] : v;
        x[i] = v;
        xdef[i] = v;
    }
    double S, Sn;
    for (int64_t fr = 0; fr < n_frames; fr++) {
        const double *o = obs + 3 * nm * fr;
        for (int64_t i = 0; i < nf; i++) {  /* the start: the two frames before, extrapolated */
            if (fr >= 2) {
                double v = x[i] + (x[i] - xprev[i]);
                xprev[i] = x[i];
                x[i] = fmin(fmax(v, m->lo[i]), m->hi[i]);
            } else {
                xprev[i] = x[i];
            }
        }
        double best = INFINITY;
        int64_t best_it = 0, best_conv = 0;
        for (int attempt = 0; attempt < 2; attempt++) {
            if (attempt == 1) {
                double far = 0.0;
                for (int64_t i = 0; i < nf; i++) far = fmax(far, fabs(x[i] - xstart[i]));
                if (far <= jump || fr == 0) break;
                for (int64_t i = 0; i < nf; i++) x[i] = xdef[i];
            }
            for (int64_t i = 0; i < nf; i++) xstart[i] = x[i];
            double cost = evaluate(m, &sc, x, 1, o, H, H2, g, &S);
            double mu = mu0;
            int64_t it = 0, conv = 0;
            int near = 0;
            while (it < max_iter) {
                it++;
                for (int64_t i = 0; i < nf; i++)
                    held[i] = (x[i] <= m->lo[i] && g[i] > 0.0) || (x[i] >= m->hi[i] && g[i] < 0.0);
                int solved = 0;
                for (int newton = 1; newton >= 0; newton--) {
                    if (newton && !near) continue;
                    for (int64_t i = 0; i < nf; i++) {
                        for (int64_t k = 0; k < nf; k++)
                            A[i * nf + k] = (held[i] || held[k]) ? 0.0 : H[i * nf + k] + (newton ? H2[i * nf + k] : 0.0);
                        double d = fmax(H[i * nf + i], 1e-12);
                        A[i * nf + i] = held[i] ? 1.0 : A[i * nf + i] + mu * d;
                        rhs[i] = held[i] ? 0.0 : -g[i];
                    }
                    if (cholesky_solve(A, rhs, step, nf)) { solved = 1; break; }
                }
                if (!solved) {
                    mu *= 4.0;
                    if (mu > 1e12) break;
                    continue;
                }
                double moved = 0.0;
                for (int64_t i = 0; i < nf; i++) {
                    double v = x[i] + step[i];
                    v = fmin(fmax(v, m->lo[i]), m->hi[i]);
                    xn[i] = v;
                    moved = fmax(moved, fabs(xn[i] - x[i]));
                }
                double cn = evaluate(m, &sc, xn, 1, o, Hn, H2n, gn, &Sn);
                if (cn <= cost + cost_noise * cost) {
                    for (int64_t i = 0; i < nf; i++) { x[i] = xn[i]; g[i] = gn[i]; }
                    memcpy(H, Hn, nmat * sizeof(double));
                    memcpy(H2, H2n, nmat * sizeof(double));
                    cost = cn;
                    mu = fmax(mu * mu_down, 1e-15);
                    near = near || moved < newton_step;
                    if (moved < step_tol) { conv = 1; break; }
                } else {
                    if (moved < step_tol) { conv = 1; break; }
                    mu *= 4.0;
                    if (mu > 1e12) break;
                }
            }
            best_it += it;
            if (cost < best) {
                best = cost;
                best_conv = conv;
                for (int64_t i = 0; i < nf; i++) xbest[i] = x[i];
            }
        }
        for (int64_t i = 0; i < nf; i++) { x[i] = xbest[i]; out_x[fr * nf + i] = x[i]; }
        out_iter[fr] = best_it;
        out_conv[fr] = best_conv;
        evaluate(m, &sc, x, 0, o, H, H2, g, &S);
        memcpy(out_xm + 3 * nm * fr, sc.XM, (size_t)(3 * nm) * sizeof(double));
    }
    free(pool); free(ipool); free(held); free(xstart);
    return 0;
}
