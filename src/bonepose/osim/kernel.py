"""OpenSim IK's compiled kernel: every frame solved in turn from the one before, as OpenSim tracks a trial.

The model comes flattened into arrays (:func:`bonepose.osim.flat.flatten`). Per frame, the same
Levenberg–Marquardt iteration as :func:`bonepose.osim.ik._lm` (the same objective, damping rule, held bounds and
stopping test), but with the normal equations summed marker by marker over the coordinates above each marker only,
and a Cholesky solve; no array is allocated inside the frame loop. Numba compiles it (the ``fast`` extra); without
Numba, :func:`bonepose.osim.ik.solve_ik` takes the numpy path.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from bonepose.methods.jit import njit

__all__ = ["track"]

Array = NDArray[np.float64]
IntArray = NDArray[np.int64]


@njit(cache=True)
def _fval(
    fid: int, u: float, kind: IntArray, scale: Array, off: IntArray, nn: IntArray, fp: Array
) -> tuple[float, float, float]:
    """Function ``fid``'s value, first and second derivatives at ``u``."""
    k, o, n, s = kind[fid], off[fid], nn[fid], scale[fid]
    if k == 0:
        return s * fp[o], 0.0, 0.0
    if k == 1:
        return s * (fp[o] * u + fp[o + 1]), s * fp[o], 0.0
    if k == 4:
        v = 0.0
        dv = 0.0
        d2 = 0.0
        for i in range(n):
            d2 = d2 * u + 2.0 * dv
            dv = dv * u + v
            v = v * u + fp[o + i]
        return s * v, s * dv, s * d2
    xs = o
    ys = o + n
    if k == 3:
        i = 0
        while i < n - 2 and u >= fp[xs + i + 1]:
            i += 1
        slope = (fp[ys + i + 1] - fp[ys + i]) / (fp[xs + i + 1] - fp[xs + i])
        return s * (fp[ys + i] + slope * (u - fp[xs + i])), s * slope, 0.0
    bs = o + 2 * n
    cs = o + 3 * n
    ds = o + 4 * n
    if u < fp[xs]:
        return s * (fp[ys] + (u - fp[xs]) * fp[bs]), s * fp[bs], 0.0
    if u > fp[xs + n - 1]:
        return s * (fp[ys + n - 1] + (u - fp[xs + n - 1]) * fp[bs + n - 1]), s * fp[bs + n - 1], 0.0
    lo = 0
    hi = n - 1
    while hi - lo > 1:  # the last knot at or below u (searchsorted right, minus one), at most n - 2
        mid = (lo + hi) // 2
        if fp[xs + mid] <= u:
            lo = mid
        else:
            hi = mid
    t = u - fp[xs + lo]
    b, c, d = fp[bs + lo], fp[cs + lo], fp[ds + lo]
    return (
        s * (fp[ys + lo] + t * (b + t * (c + t * d))),
        s * (b + t * (2.0 * c + 3.0 * t * d)),
        s * (2.0 * c + 6.0 * t * d),
    )


@njit(cache=True)
def _rot(axis: Array, ang: float, out: Array) -> None:
    c, s = math.cos(ang), math.sin(ang)
    x, y, z = axis[0], axis[1], axis[2]
    t = 1.0 - c
    out[0, 0] = c + t * x * x
    out[0, 1] = t * x * y - s * z
    out[0, 2] = t * x * z + s * y
    out[1, 0] = t * x * y + s * z
    out[1, 1] = c + t * y * y
    out[1, 2] = t * y * z - s * x
    out[2, 0] = t * x * z - s * y
    out[2, 1] = t * y * z + s * x
    out[2, 2] = c + t * z * z


@njit(cache=True)
def _matmul(A: Array, B: Array, out: Array) -> None:
    for i in range(3):
        for k in range(3):
            out[i, k] = A[i, 0] * B[0, k] + A[i, 1] * B[1, k] + A[i, 2] * B[2, k]


@njit(cache=True)
def _evaluate(
    x: Array, want_jac: bool, obs: Array, w: Array, free: IntArray, free_of: IntArray, qfix: Array,
    task_k: IntArray, task_w: Array, task_v: Array,
    j_parent: IntArray, j_child: IntArray, j_pR: Array, j_pp: Array, j_cR: Array, j_cp: Array, j_ax0: IntArray,
    ax_rot: IntArray, ax_dir: Array, ax_coord: IntArray, ax_fun: IntArray,
    f_kind: IntArray, f_scale: Array, f_off: IntArray, f_n: IntArray, fp: Array,
    b_joint: IntArray, m_body: IntArray, m_loc: Array,
    c_dep: IntArray, c_ind: IntArray, c_fun: IntArray, c_scale: Array,
    q: Array, dq_dep: Array, d2q_dep: Array, BR: Array, Bp: Array, AXW: Array, JO: Array, av: Array, adv: Array,
    ad2: Array, XM: Array, H: Array, H2: Array, g: Array, ecol: IntArray, eax: IntArray, ejnt: IntArray, echain: Array, echain2: Array,
    evec: Array, mcol: IntArray, mvec: Array, tmp: Array, tmp2: Array, RM: Array,
) -> tuple[float, float]:  # fmt: skip
    """The cost ½Σwᵢ|rᵢ|² + ½S ΣWⱼ(qⱼ−q̂ⱼ)² at ``x``; with ``want_jac``, in place: g its gradient, H the
    Gauss–Newton part of its Hessian (JᵀWJ) and H2 the rest (the residuals times the markers' second derivatives:
    through each pair of axes above a marker, and through each axis's and coupler's curvature). Returns (cost, S)."""
    nq = q.shape[0]
    for k in range(nq):
        q[k] = qfix[k]
        dq_dep[k] = 0.0
        d2q_dep[k] = 0.0
    for i in range(free.shape[0]):
        q[free[i]] = x[i]
    for c in range(c_dep.shape[0]):
        v, dv, d2 = _fval(c_fun[c], q[c_ind[c]], f_kind, f_scale, f_off, f_n, fp)
        q[c_dep[c]] = c_scale[c] * v
        dq_dep[c_dep[c]] = c_scale[c] * dv
        d2q_dep[c_dep[c]] = c_scale[c] * d2
    # forward kinematics, joints parents first
    for j in range(j_parent.shape[0]):
        pb = j_parent[j]
        cb = j_child[j]
        # the parent frame F in ground: tmp (R), JO[j] (its origin, then M's)
        if pb < 0:
            for a in range(3):
                for b in range(3):
                    tmp[a, b] = j_pR[j, a, b]
                JO[j, a] = j_pp[j, a]
        else:
            _matmul(BR[pb], j_pR[j], tmp)
            for a in range(3):
                JO[j, a] = Bp[pb, a] + BR[pb, a, 0] * j_pp[j, 0] + BR[pb, a, 1] * j_pp[j, 1] + BR[pb, a, 2] * j_pp[j, 2]
        # the mobilizer: rotations (body-fixed) then translations along F's axes; RM accumulates R_G_F R_1 ... R_k
        for a in range(3):
            for b in range(3):
                RM[a, b] = tmp[a, b]
        for ax in range(j_ax0[j], j_ax0[j + 1]):
            k = ax_coord[ax]
            u = q[k] if k >= 0 else 0.0
            v, dv, d2 = _fval(ax_fun[ax], u, f_kind, f_scale, f_off, f_n, fp)
            av[ax] = v
            adv[ax] = dv
            ad2[ax] = d2
            d = ax_dir[ax]
            if ax_rot[ax] == 1:
                for a in range(3):
                    AXW[ax, a] = RM[a, 0] * d[0] + RM[a, 1] * d[1] + RM[a, 2] * d[2]
                _rot(d, v, tmp2)
                _matmul(RM, tmp2, BR[cb])  # BR[cb] as scratch
                for a in range(3):
                    for b in range(3):
                        RM[a, b] = BR[cb, a, b]
            else:
                for a in range(3):
                    AXW[ax, a] = tmp[a, 0] * d[0] + tmp[a, 1] * d[1] + tmp[a, 2] * d[2]
                    JO[j, a] += v * AXW[ax, a]
        # the child body: R_G_M · child_R^T, origin M − R_G_child · child_p
        for a in range(3):
            for b in range(3):
                BR[cb, a, b] = RM[a, 0] * j_cR[j, b, 0] + RM[a, 1] * j_cR[j, b, 1] + RM[a, 2] * j_cR[j, b, 2]
        for a in range(3):
            Bp[cb, a] = JO[j, a] - (BR[cb, a, 0] * j_cp[j, 0] + BR[cb, a, 1] * j_cp[j, 1] + BR[cb, a, 2] * j_cp[j, 2])
    nf = free.shape[0]
    if want_jac:
        for i in range(nf):
            g[i] = 0.0
            for k2 in range(nf):
                H[i, k2] = 0.0
                H2[i, k2] = 0.0
    cost = 0.0
    S = 0.0
    for m in range(m_body.shape[0]):
        b = m_body[m]
        for a in range(3):
            XM[m, a] = Bp[b, a] + BR[b, a, 0] * m_loc[m, 0] + BR[b, a, 1] * m_loc[m, 1] + BR[b, a, 2] * m_loc[m, 2]
        if not (math.isfinite(obs[m, 0]) and math.isfinite(obs[m, 1]) and math.isfinite(obs[m, 2])) or w[m] <= 0:
            continue
        r0, r1, r2 = XM[m, 0] - obs[m, 0], XM[m, 1] - obs[m, 1], XM[m, 2] - obs[m, 2]
        cost += 0.5 * w[m] * (r0 * r0 + r1 * r1 + r2 * r2)
        S += w[m]
        if not want_jac:
            continue
        ne = 0
        j = b_joint[b]
        while j >= 0:
            for ax in range(j_ax0[j], j_ax0[j + 1]):
                k = ax_coord[ax]
                if k < 0:
                    continue
                col = free_of[k]
                chain = 1.0  # dq_k / dx_col
                chain2 = 0.0  # d2q_k / dx_col2
                if col < 0:  # a dependent coordinate: through its coupler to the free one
                    for c in range(c_dep.shape[0]):
                        if c_dep[c] == k and free_of[c_ind[c]] >= 0:
                            col = free_of[c_ind[c]]
                            chain = dq_dep[k]
                            chain2 = d2q_dep[k]
                    if col < 0:
                        continue
                fac = adv[ax] * chain
                if fac == 0.0 and ad2[ax] == 0.0 and chain2 == 0.0:
                    continue
                if ax_rot[ax] == 1:
                    e0 = XM[m, 0] - JO[j, 0]
                    e1 = XM[m, 1] - JO[j, 1]
                    e2 = XM[m, 2] - JO[j, 2]
                    evec[ne, 0] = AXW[ax, 1] * e2 - AXW[ax, 2] * e1
                    evec[ne, 1] = AXW[ax, 2] * e0 - AXW[ax, 0] * e2
                    evec[ne, 2] = AXW[ax, 0] * e1 - AXW[ax, 1] * e0
                else:
                    evec[ne, 0] = AXW[ax, 0]
                    evec[ne, 1] = AXW[ax, 1]
                    evec[ne, 2] = AXW[ax, 2]
                ecol[ne] = col
                eax[ne] = ax
                ejnt[ne] = j
                echain[ne] = fac
                # the axis's and the coupler's curvature: d2θ/dx2 = f'' chain² + f' chain''
                echain2[ne] = ad2[ax] * chain * chain + adv[ax] * chain2
                ne += 1
            pb = j_parent[j]
            j = b_joint[pb] if pb >= 0 else -1
        wm = w[m]
        # Gauss–Newton: the entries of one coordinate summed into its column first (a knee's five axes, one column)
        nmg = 0
        for e in range(ne):
            slot = -1
            for t in range(nmg):
                if mcol[t] == ecol[e]:
                    slot = t
                    break
            if slot < 0:
                slot = nmg
                mcol[slot] = ecol[e]
                mvec[slot, 0] = 0.0
                mvec[slot, 1] = 0.0
                mvec[slot, 2] = 0.0
                nmg += 1
            mvec[slot, 0] += echain[e] * evec[e, 0]
            mvec[slot, 1] += echain[e] * evec[e, 1]
            mvec[slot, 2] += echain[e] * evec[e, 2]
        for a in range(nmg):
            ca = mcol[a]
            g[ca] += wm * (mvec[a, 0] * r0 + mvec[a, 1] * r1 + mvec[a, 2] * r2)
            for b in range(a, nmg):
                hv = wm * (mvec[a, 0] * mvec[b, 0] + mvec[a, 1] * mvec[b, 1] + mvec[a, 2] * mvec[b, 2])
                H[ca, mcol[b]] += hv
                if b != a:
                    H[mcol[b], ca] += hv
        for e in range(ne):
            ce = ecol[e]
            fe = echain[e]
            rv = evec[e, 0] * r0 + evec[e, 1] * r1 + evec[e, 2] * r2
            H2[ce, ce] += wm * echain2[e] * rv
            # d/dθ_e of column f, for θ_e turned before θ_f on the way from the ground (the entries run up from the
            # marker: an earlier entry of another joint is below e; of the same joint, its axes in their order)
            if ax_rot[eax[e]] == 0:
                continue  # a translation moves what is below it rigidly: no second derivative
            ue0, ue1, ue2 = AXW[eax[e], 0], AXW[eax[e], 1], AXW[eax[e], 2]
            for f in range(ne):
                af = eax[f]
                same = ejnt[f] == ejnt[e]
                if f != e and ((same and af < eax[e]) or (not same and f > e)):
                    continue  # f is turned before e: the pair is taken from f's side
                if ax_rot[af] == 1:  # u_e × (u_f × (x − o_f)) = u_e × evec[f]
                    s0 = ue1 * evec[f, 2] - ue2 * evec[f, 1]
                    s1 = ue2 * evec[f, 0] - ue0 * evec[f, 2]
                    s2 = ue0 * evec[f, 1] - ue1 * evec[f, 0]
                elif same:
                    continue  # a translation of the same joint: along F, not turned by its rotations
                else:  # u_e × u_f
                    s0 = ue1 * AXW[af, 2] - ue2 * AXW[af, 1]
                    s1 = ue2 * AXW[af, 0] - ue0 * AXW[af, 2]
                    s2 = ue0 * AXW[af, 1] - ue1 * AXW[af, 0]
                c2 = wm * fe * echain[f] * (s0 * r0 + s1 * r1 + s2 * r2)
                H2[ce, ecol[f]] += c2
                if f != e:
                    H2[ecol[f], ce] += c2
    for t in range(task_k.shape[0]):
        k = task_k[t]
        dv = q[k] - task_v[t]
        cost += 0.5 * S * task_w[t] * dv * dv
        if not want_jac:
            continue
        col = free_of[k]
        fac = 1.0
        if col < 0:
            fac = 0.0
            for c in range(c_dep.shape[0]):
                if c_dep[c] == k and free_of[c_ind[c]] >= 0:
                    col = free_of[c_ind[c]]
                    fac = dq_dep[k]
            if col < 0:
                continue
        H[col, col] += S * task_w[t] * fac * fac
        g[col] += S * task_w[t] * fac * dv
        if free_of[k] < 0:
            H2[col, col] += S * task_w[t] * dv * d2q_dep[k]
    return cost, S


@njit(cache=True)
def _cholesky_solve(A: Array, b: Array, out: Array) -> bool:
    """Solve A out = b in place of A's lower triangle; False where A is not positive definite."""
    n = A.shape[0]
    for i in range(n):
        for k in range(i + 1):
            s = A[i, k]
            for p in range(k):
                s -= A[i, p] * A[k, p]
            if i == k:
                if not s > 0.0:
                    return False
                A[i, i] = math.sqrt(s)
            else:
                A[i, k] = s / A[k, k]
    for i in range(n):
        s = b[i]
        for p in range(i):
            s -= A[i, p] * out[p]
        out[i] = s / A[i, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for p in range(i + 1, n):
            s -= A[p, i] * out[p]
        out[i] = s / A[i, i]
    return True


@njit(cache=True)
def track(
    obs: Array, w: Array, x0: Array, free: IntArray, free_of: IntArray, qfix: Array, lo: Array, hi: Array,
    task_k: IntArray, task_w: Array, task_v: Array,
    j_parent: IntArray, j_child: IntArray, j_pR: Array, j_pp: Array, j_cR: Array, j_cp: Array, j_ax0: IntArray,
    ax_rot: IntArray, ax_dir: Array, ax_coord: IntArray, ax_fun: IntArray,
    f_kind: IntArray, f_scale: Array, f_off: IntArray, f_n: IntArray, fp: Array,
    b_joint: IntArray, m_body: IntArray, m_loc: Array,
    c_dep: IntArray, c_ind: IntArray, c_fun: IntArray, c_scale: Array,
    max_iter: int, step_tol: float, mu0: float, mu_down: float, newton_step: float, jump: float, cost_noise: float, out_x: Array, out_xm: Array, out_iter: IntArray, out_conv: IntArray,
) -> None:  # fmt: skip
    """Each frame of ``obs`` (N, M, 3) from the one before (the first from ``x0``): x into ``out_x`` (N, nf) and the
    model's markers there into ``out_xm`` (N, M, 3)."""
    n_frames, nm = obs.shape[0], obs.shape[1]
    nf, nq = free.shape[0], qfix.shape[0]
    nb, nj, na = b_joint.shape[0], j_parent.shape[0], ax_rot.shape[0]
    q = np.zeros(nq)
    dq_dep = np.zeros(nq)
    d2q_dep = np.zeros(nq)
    BR = np.zeros((nb, 3, 3))
    Bp = np.zeros((nb, 3))
    AXW = np.zeros((na, 3))
    JO = np.zeros((nj, 3))
    av = np.zeros(na)
    adv = np.zeros(na)
    ad2 = np.zeros(na)
    XM = np.zeros((nm, 3))
    H = np.zeros((nf, nf))
    H2 = np.zeros((nf, nf))
    g = np.zeros(nf)
    Hn = np.zeros((nf, nf))
    H2n = np.zeros((nf, nf))
    gn = np.zeros(nf)
    A = np.zeros((nf, nf))
    rhs = np.zeros(nf)
    step = np.zeros(nf)
    ecol = np.zeros(na, dtype=np.int64)
    eax = np.zeros(na, dtype=np.int64)
    ejnt = np.zeros(na, dtype=np.int64)
    echain = np.zeros(na)
    echain2 = np.zeros(na)
    evec = np.zeros((na, 3))
    mcol = np.zeros(na, dtype=np.int64)
    mvec = np.zeros((na, 3))
    tmp = np.zeros((3, 3))
    tmp2 = np.zeros((3, 3))
    RM = np.zeros((3, 3))
    x = x0.copy()
    xn = np.zeros(nf)
    held = np.zeros(nf, dtype=np.bool_)
    for i in range(nf):
        x[i] = min(max(x[i], lo[i]), hi[i])
    xdef = x.copy()
    xdef_start = np.zeros(nf)
    xbest = np.zeros(nf)
    xprev = np.zeros(nf)
    for fr in range(n_frames):
        o = obs[fr]
        if fr >= 2:  # the start: the two frames before, extrapolated (within the bounds)
            for i in range(nf):
                v = x[i] + (x[i] - xprev[i])
                xprev[i] = x[i]
                x[i] = min(max(v, lo[i]), hi[i])
        else:
            for i in range(nf):
                xprev[i] = x[i]
        best = np.inf
        best_it = 0
        best_conv = 0
        for attempt in range(2):  # from the frame before; again from the default pose if that went far
            if attempt == 1:
                far = 0.0
                for i in range(nf):
                    far = max(far, abs(x[i] - xdef_start[i]))
                if far <= jump or fr == 0:
                    break
                for i in range(nf):
                    x[i] = xdef[i]
            for i in range(nf):
                xdef_start[i] = x[i]
            cost, S = _evaluate(x, True, o, w, free, free_of, qfix, task_k, task_w, task_v, j_parent, j_child, j_pR, j_pp,
                                j_cR, j_cp, j_ax0, ax_rot, ax_dir, ax_coord, ax_fun, f_kind, f_scale, f_off, f_n, fp,
                                b_joint, m_body, m_loc, c_dep, c_ind, c_fun, c_scale, q, dq_dep, d2q_dep, BR, Bp, AXW, JO,
                                av, adv, ad2, XM, H, H2, g, ecol, eax, ejnt, echain, echain2, evec, mcol, mvec, tmp, tmp2, RM)  # fmt: skip
            mu = mu0
            it = 0
            conv = 0
            near = False  # Newton once a step has been short: far from the optimum its curvature may lead elsewhere
            while it < max_iter:
                it += 1
                for i in range(nf):
                    held[i] = (x[i] <= lo[i] and g[i] > 0.0) or (x[i] >= hi[i] and g[i] < 0.0)
                # Newton (with the residuals' curvature) where its damped matrix is positive definite, else Gauss–Newton
                solved = False
                for newton in (True, False):
                    if newton and not near:
                        continue
                    for i in range(nf):
                        for k in range(nf):
                            A[i, k] = 0.0 if (held[i] or held[k]) else H[i, k] + (H2[i, k] if newton else 0.0)
                        d = max(H[i, i], 1e-12)
                        A[i, i] = 1.0 if held[i] else A[i, i] + mu * d
                        rhs[i] = 0.0 if held[i] else -g[i]
                    if _cholesky_solve(A, rhs, step):
                        solved = True
                        break
                if not solved:
                    mu *= 4.0
                    if mu > 1e12:
                        break
                    continue
                moved = 0.0
                for i in range(nf):
                    xn[i] = min(max(x[i] + step[i], lo[i]), hi[i])
                    moved = max(moved, abs(xn[i] - x[i]))
                cn, Sn = _evaluate(xn, True, o, w, free, free_of, qfix, task_k, task_w, task_v, j_parent, j_child, j_pR,
                                   j_pp, j_cR, j_cp, j_ax0, ax_rot, ax_dir, ax_coord, ax_fun, f_kind, f_scale, f_off, f_n,
                                   fp, b_joint, m_body, m_loc, c_dep, c_ind, c_fun, c_scale, q, dq_dep, d2q_dep, BR, Bp,
                                   AXW, JO, av, adv, ad2, XM, Hn, H2n, gn, ecol, eax, ejnt, echain, echain2, evec, mcol, mvec, tmp,
                                   tmp2, RM)  # fmt: skip
                if cn <= cost + cost_noise * cost:  # a rise within the cost's rounding is no rise
                    for i in range(nf):
                        x[i] = xn[i]
                        g[i] = gn[i]
                        for k in range(nf):
                            H[i, k] = Hn[i, k]
                            H2[i, k] = H2n[i, k]
                    cost = cn
                    mu = max(mu * mu_down, 1e-15)
                    near = near or moved < newton_step
                    if moved < step_tol:
                        conv = 1
                        break
                else:
                    if moved < step_tol:
                        conv = 1
                        break
                    mu *= 4.0
                    if mu > 1e12:
                        break

            best_it += it
            if cost < best:
                best = cost
                best_conv = conv
                for i in range(nf):
                    xbest[i] = x[i]
        for i in range(nf):
            x[i] = xbest[i]
            out_x[fr, i] = x[i]
        out_iter[fr] = best_it
        out_conv[fr] = best_conv
        _evaluate(x, False, o, w, free, free_of, qfix, task_k, task_w, task_v, j_parent, j_child, j_pR, j_pp, j_cR,
                  j_cp, j_ax0, ax_rot, ax_dir, ax_coord, ax_fun, f_kind, f_scale, f_off, f_n, fp, b_joint, m_body,
                  m_loc, c_dep, c_ind, c_fun, c_scale, q, dq_dep, d2q_dep, BR, Bp, AXW, JO, av, adv, ad2, XM, H, H2, g,
                  ecol, eax, ejnt, echain, echain2, evec, mcol, mvec, tmp, tmp2, RM)  # fmt: skip
        for m in range(nm):
            for a in range(3):
                out_xm[fr, m, a] = XM[m, a]
