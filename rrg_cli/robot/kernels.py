"""Numba kernels for the arm's hot loops: forward kinematics, the closed-form IK of :mod:`.ik`,
damped least-squares IK, consistent chains, the Cartesian joint path (App. B.2) and the
broad phase of the table check.

F_τ(e) is called at every node of the forward search (§3.11) on arrays of a handful of poses,
where numpy's per-call overhead, not arithmetic, was the cost (~6 ms per call). These kernels
do the same arithmetic as the numpy formulation, in the same order, one scalar at a time;
the numpy wrappers in :mod:`.wam` and :mod:`.ik` keep the public shapes. ``cache=True``
stores the compiled code beside this file (``__pycache__``) so a new process does not
recompile.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

TWO_PI = 2.0 * math.pi


@njit(cache=True, nogil=True)
def _dh_trig(theta, ca, sa, d, a, out):
    """Standard DH transform Rz(θ)·Tz(d)·Tx(a)·Rx(α) into out (4, 4), with cos α, sin α given
    (they are constants of the arm)."""
    ct, st = math.cos(theta), math.sin(theta)
    out[0, 0], out[0, 1], out[0, 2], out[0, 3] = ct, -st * ca, st * sa, a * ct
    out[1, 0], out[1, 1], out[1, 2], out[1, 3] = st, ct * ca, -ct * sa, a * st
    out[2, 0], out[2, 1], out[2, 2], out[2, 3] = 0.0, sa, ca, d
    out[3, 0], out[3, 1], out[3, 2], out[3, 3] = 0.0, 0.0, 0.0, 1.0


@njit(cache=True, nogil=True)
def _dh(theta, d, a, alpha, out):
    """Standard DH transform Rz(θ)·Tz(d)·Tx(a)·Rx(α) into out (4, 4)."""
    _dh_trig(theta, math.cos(alpha), math.sin(alpha), d, a, out)


@njit(cache=True, nogil=True)
def _mul_affine(A, B, out):
    """out = A·B for 4×4 rigid transforms (last rows 0 0 0 1)."""
    for i in range(3):
        for j in range(4):
            out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]
        out[i, 3] += A[i, 3]
    out[3, 0], out[3, 1], out[3, 2], out[3, 3] = 0.0, 0.0, 0.0, 1.0


@njit(cache=True, nogil=True)
def _mul4(A, B, out):
    for i in range(4):
        for j in range(4):
            s = 0.0
            for k in range(4):
                s += A[i, k] * B[k, j]
            out[i, j] = s


@njit(cache=True, nogil=True)
def fk_frames(q, offset, d, a, alpha, base):
    """World frames of DH frames 0..7. q: (N, 7) -> (N, 8, 4, 4)."""
    n = q.shape[0]
    out = np.empty((n, 8, 4, 4))
    local = np.empty((4, 4))
    for m in range(n):
        out[m, 0] = base
        for i in range(7):
            _dh(q[m, i] + offset[i], d[i], a[i], alpha[i], local)
            _mul4(out[m, i], local, out[m, i + 1])
    return out


@njit(cache=True, nogil=True)
def palm_poses(q, offset, d, a, alpha, base, flange_to_palm):
    """World palm poses. q: (N, 7) -> (N, 4, 4)."""
    n = q.shape[0]
    out = np.empty((n, 4, 4))
    cur = np.empty((4, 4))
    nxt = np.empty((4, 4))
    local = np.empty((4, 4))
    for m in range(n):
        cur[:, :] = base
        for i in range(7):
            _dh(q[m, i] + offset[i], d[i], a[i], alpha[i], local)
            _mul4(cur, local, nxt)
            cur[:, :] = nxt
        _mul4(cur, flange_to_palm, out[m])
    return out


@njit(cache=True, nogil=True)
def _clip1(x):
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


@njit(cache=True, nogil=True)
def ik_solutions(F, T, q3, offset, d, a, alpha, base, flange_to_palm, lower, upper, tol):
    """Closed-form WAM IK (see :func:`rrg_cli.robot.ik.ik_candidates` for the derivation).

    F: (B, 4, 4) target flanges in the DH base frame; T: (B, 4, 4) the world palm poses they
    come from (for the FK check); q3: (B, s) joint-3 values. Returns q (B, 8s, 7) wrapped into
    [lower, lower + 2π), reached (B, 8s) and ok (B, 8s), solutions ordered (elbow, sweep,
    shoulder, wrist) exactly as the numpy formulation reshapes them.
    """
    B, S = q3.shape
    A3, A4, D3, D5, D7 = a[2], a[3], d[2], d[4], d[6]
    K = A3**2 + A4**2 + D3**2 + D5**2
    P = 2.0 * (A3 * D5 - D3 * A4)
    Q = 2.0 * (A3 * A4 + D3 * D5)
    Rpq = math.hypot(P, Q)
    t4base = math.atan2(P, Q)
    q = np.empty((B, 8 * S, 7))
    reached = np.zeros((B, 8 * S), np.bool_)
    ok = np.zeros((B, 8 * S), np.bool_)
    m = np.empty((4, 4, 4))
    th = np.empty(7)
    pose = np.empty((4, 4))
    R = np.empty((3, 3))
    R2_ = np.empty((3, 3))
    M = np.empty((3, 3))
    cur = np.empty((4, 4))
    nxt = np.empty((4, 4))
    loc = np.empty((4, 4))
    P04 = np.empty((4, 4))
    ca = np.cos(alpha)
    sa = np.sin(alpha)
    for bi in range(B):
        R07 = F[bi, :3, :3]
        W0 = F[bi, 0, 3] - D7 * R07[0, 2]
        W1 = F[bi, 1, 3] - D7 * R07[1, 2]
        W2 = F[bi, 2, 3] - D7 * R07[2, 2]
        r2 = W0**2 + W1**2 + W2**2
        c4arg = (r2 - K) / Rpq
        reach4 = abs(c4arg) <= 1.0 + 1e-9
        g4 = math.acos(_clip1(c4arg))
        aw = math.atan2(W1, W0)
        for i4 in range(2):
            t4 = t4base + (g4 if i4 == 0 else -g4)
            s4, c4 = math.sin(t4), math.cos(t4)
            vx = A3 + A4 * c4 + D5 * s4
            vz = D3 - A4 * s4 + D5 * c4
            for j in range(S):
                t3 = q3[bi, j] + offset[2]
                aa = math.cos(t3) * vx
                bb = math.sin(t3) * vx
                cc = vz
                rho = math.hypot(aa, cc)
                c2arg = W2 / (rho if rho > 1e-12 else 1e-12)
                reach2 = abs(c2arg) <= 1.0 + 1e-9
                g2 = math.acos(_clip1(c2arg))
                phi = math.atan2(aa, cc)
                for i2 in range(2):
                    t2 = -phi + (g2 if i2 == 0 else -g2)
                    X = aa * math.cos(t2) + cc * math.sin(t2)
                    t1 = aw - math.atan2(bb, X)
                    _dh(t1, d[0], a[0], alpha[0], m[0])
                    _dh(t2, d[1], a[1], alpha[1], m[1])
                    _dh(t3, d[2], a[2], alpha[2], m[2])
                    _dh(t4, d[3], a[3], alpha[3], m[3])
                    # R04 = ((R1 R2) R3) R4, then M = R04ᵀ R07 = Rz(θ5) Ry(θ6) Rz(θ7)
                    for r in range(3):
                        for c in range(3):
                            R[r, c] = m[0, r, 0] * m[1, 0, c] + m[0, r, 1] * m[1, 1, c] + m[0, r, 2] * m[1, 2, c]
                    for k in range(2, 4):
                        for r in range(3):
                            for c in range(3):
                                R2_[r, c] = R[r, 0] * m[k, 0, c] + R[r, 1] * m[k, 1, c] + R[r, 2] * m[k, 2, c]
                        R[:, :] = R2_
                    for r in range(3):
                        for c in range(3):
                            M[r, c] = R[0, r] * R07[0, c] + R[1, r] * R07[1, c] + R[2, r] * R07[2, c]
                    # FK check: base·A1..A4 is shared by both wrist branches (DH angles
                    # before wrapping into the limits: the same up to rounding)
                    _mul_affine(base, m[0], nxt)
                    for k in range(1, 4):
                        _mul_affine(nxt, m[k], cur)
                        nxt[:, :] = cur
                    P04[:, :] = nxt
                    beta = math.acos(_clip1(M[2, 2]))
                    for i6 in range(2):
                        sg = 1.0 if i6 == 0 else -1.0
                        t6 = beta if i6 == 0 else -beta
                        t5 = math.atan2(sg * M[1, 2], sg * M[0, 2])
                        c5, s5, c6, s6 = math.cos(t5), math.sin(t5), math.cos(t6), math.sin(t6)
                        r00 = c6 * (c5 * M[0, 0] + s5 * M[1, 0]) - s6 * M[2, 0]
                        r10 = -s5 * M[0, 0] + c5 * M[1, 0]
                        r01 = c6 * (c5 * M[0, 1] + s5 * M[1, 1]) - s6 * M[2, 1]
                        r11 = -s5 * M[0, 1] + c5 * M[1, 1]
                        t7 = math.atan2(r10 - r01, r00 + r11)
                        th[0], th[1], th[2], th[3], th[4], th[5], th[6] = t1, t2, t3, t4, t5, t6, t7
                        col = ((i4 * S + j) * 2 + i2) * 2 + i6
                        inside = True
                        for k in range(7):
                            x = th[k] - offset[k] - lower[k]
                            md = np.fmod(x, TWO_PI)  # numpy's float mod: sign of the divisor
                            if md != 0.0 and md < 0.0:
                                md += TWO_PI
                            w = lower[k] + md
                            # a value a hair below 'lower' must not jump by 2π
                            if w - TWO_PI >= lower[k] - 1e-9:
                                w = w - TWO_PI
                            q[bi, col, k] = w
                            if not (w <= upper[k] + 1e-9):
                                inside = False
                        rch = reach4 and reach2
                        reached[bi, col] = rch
                        if rch and inside:
                            # FK-verify (degenerate branches fail here)
                            cur[:, :] = P04
                            for k in range(4, 7):
                                _dh_trig(th[k], ca[k], sa[k], d[k], a[k], loc)
                                _mul_affine(cur, loc, nxt)
                                cur[:, :] = nxt
                            _mul_affine(cur, flange_to_palm, pose)
                            ep = 0.0
                            for r in range(3):
                                ep += (pose[r, 3] - T[bi, r, 3]) ** 2
                            er = 0.0
                            for r in range(3):
                                for c in range(3):
                                    er += (pose[r, c] - T[bi, r, c]) ** 2
                            ok[bi, col] = math.sqrt(ep) < tol and math.sqrt(er) < tol
    return q, reached, ok


@njit(cache=True, nogil=True)
def rotation_vectors(E):
    """Rotation vectors of rotation matrices. E: (N, 3, 3) -> (N, 3).

    The angle comes from atan2(|skew part|, (trace − 1)/2), stable near 0 and π, as in
    :func:`rrg_cli.robot.ik.rotation_error`.
    """
    n = E.shape[0]
    out = np.empty((n, 3))
    for m in range(n):
        v0 = 0.5 * (E[m, 2, 1] - E[m, 1, 2])
        v1 = 0.5 * (E[m, 0, 2] - E[m, 2, 0])
        v2 = 0.5 * (E[m, 1, 0] - E[m, 0, 1])
        s = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        cth = _clip1((E[m, 0, 0] + E[m, 1, 1] + E[m, 2, 2] - 1.0) / 2.0)
        scale = math.atan2(s, cth) / s if s > 1e-9 else 1.0
        out[m, 0], out[m, 1], out[m, 2] = v0 * scale, v1 * scale, v2 * scale
    return out


@njit(cache=True, nogil=True)
def greedy_diverse(q, order, limit, min_sep):
    """Indices of q (k, 7) in ``order``, skipping any within min_sep of one already chosen,
    at most ``limit``. -> (≤ limit,) int."""
    chosen = np.empty(min(limit, len(order)), np.int64)
    n = 0
    for i in order:
        if n == limit:
            break
        far = True
        for c in range(n):
            j = chosen[c]
            s = 0.0
            for k in range(q.shape[1]):
                s += (q[i, k] - q[j, k]) ** 2
            if not (math.sqrt(s) >= min_sep):
                far = False
                break
        if far:
            chosen[n] = i
            n += 1
    return chosen[:n]


@njit(cache=True, nogil=True)
def interpolate(Ta, Tb, w, f):
    """Poses at fractions f between Ta and Tb: straight-line position, rotation Ra·exp(f·w).

    Ta, Tb: (4, 4); w: (3,) rotation vector of Raᵀ·Rb; f: (k,) -> (k, 4, 4).
    """
    k = f.shape[0]
    out = np.zeros((k, 4, 4))
    th = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    inv = 1.0 / th if th > 1e-12 else 1.0
    k0, k1, k2 = w[0] * inv, w[1] * inv, w[2] * inv
    # K = [k]×, K² = k kᵀ − I (|k| = 1; K = 0 when th ≈ 0)
    K = np.array([[0.0, -k2, k1], [k2, 0.0, -k0], [-k1, k0, 0.0]])
    KK = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            KK[i, j] = K[i, 0] * K[0, j] + K[i, 1] * K[1, j] + K[i, 2] * K[2, j]
    E = np.empty((3, 3))
    for m in range(k):
        t = f[m] * th
        s, c = math.sin(t), math.cos(t)
        for i in range(3):
            for j in range(3):
                E[i, j] = (1.0 if i == j else 0.0) + s * K[i, j] + (1.0 - c) * KK[i, j]
        for i in range(3):
            for j in range(3):
                out[m, i, j] = Ta[i, 0] * E[0, j] + Ta[i, 1] * E[1, j] + Ta[i, 2] * E[2, j]
            out[m, i, 3] = (1.0 - f[m]) * Ta[i, 3] + f[m] * Tb[i, 3]
        out[m, 3, 3] = 1.0
    return out


# --- B.2.4: damped least-squares IK and the Cartesian joint path -----------------------------

@njit(cache=True, nogil=True)
def _rotvec(E, out):
    """Rotation vector of one rotation matrix E (3, 3) into out (3,), as :func:`rotation_vectors`."""
    v0 = 0.5 * (E[2, 1] - E[1, 2])
    v1 = 0.5 * (E[0, 2] - E[2, 0])
    v2 = 0.5 * (E[1, 0] - E[0, 1])
    s = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    cth = _clip1((E[0, 0] + E[1, 1] + E[2, 2] - 1.0) / 2.0)
    scale = math.atan2(s, cth) / s if s > 1e-9 else 1.0
    out[0], out[1], out[2] = v0 * scale, v1 * scale, v2 * scale


@njit(cache=True, nogil=True)
def _pose_error(Tt, T, E, out):
    """6-vector (Tt.p − T.p, rotation vector of Tt.R·T.Rᵀ) into out (6,); E (3, 3) is scratch."""
    for i in range(3):
        out[i] = Tt[i, 3] - T[i, 3]
        for j in range(3):
            E[i, j] = Tt[i, 0] * T[j, 0] + Tt[i, 1] * T[j, 1] + Tt[i, 2] * T[j, 2]
    _rotvec(E, out[3:])


@njit(cache=True, nogil=True)
def _fk_into(q, offset, d, a, alpha, base, frames, local):
    """DH frames 0..7 of one configuration q (7,) into frames (8, 4, 4), as :func:`fk_frames`."""
    frames[0] = base
    for i in range(7):
        _dh(q[i] + offset[i], d[i], a[i], alpha[i], local)
        _mul4(frames[i], local, frames[i + 1])


@njit(cache=True, nogil=True)
def _solve6(A, b, x):
    """x = A⁻¹ b for one 6×6 system by Gaussian elimination with partial pivoting (A, b overwritten)."""
    n = 6
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for r in range(k + 1, n):
            if abs(A[r, k]) > big:
                big, p = abs(A[r, k]), r
        if p != k:
            for c in range(n):
                A[k, c], A[p, c] = A[p, c], A[k, c]
            b[k], b[p] = b[p], b[k]
        for r in range(k + 1, n):
            f = A[r, k] / A[k, k]
            for c in range(k + 1, n):
                A[r, c] -= f * A[k, c]
            b[r] -= f * b[k]
    for k in range(n - 1, -1, -1):
        s = b[k]
        for c in range(k + 1, n):
            s -= A[k, c] * x[c]
        x[k] = s / A[k, k]


@njit(cache=True, nogil=True)
def dls_refine(T, q0, iterations, lam2, offset, d, a, alpha, base, flange_to_palm, lower, upper):
    """Damped least-squares IK steps (see :func:`rrg_cli.robot.ik.refine_dls`).

    T: (m, 4, 4) world palm targets; q0: (m, 7) -> (m, 7). Per step, Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e
    with the pose error e limited to 0.1 in norm, then q is clipped to the joint limits.
    """
    m = q0.shape[0]
    q = q0.copy()
    frames = np.empty((8, 4, 4))
    local = np.empty((4, 4))
    palm = np.empty((4, 4))
    E = np.empty((3, 3))
    e = np.empty(6)
    J = np.empty((6, 7))
    A = np.empty((6, 6))
    x = np.empty(6)
    for r in range(m):
        for _ in range(iterations):
            _fk_into(q[r], offset, d, a, alpha, base, frames, local)
            _mul4(frames[7], flange_to_palm, palm)
            _pose_error(T[r], palm, E, e)
            # limit the step so that a far target cannot throw the arm around
            nrm = 0.0
            for i in range(6):
                nrm += e[i] * e[i]
            nrm = math.sqrt(nrm)
            scale = min(1.0, 0.1 / max(nrm, 1e-12))
            for i in range(6):
                e[i] *= scale
            # geometric Jacobian: column i = (z_i × (p − o_i), z_i)
            for i in range(7):
                z0, z1, z2 = frames[i, 0, 2], frames[i, 1, 2], frames[i, 2, 2]
                v0 = palm[0, 3] - frames[i, 0, 3]
                v1 = palm[1, 3] - frames[i, 1, 3]
                v2 = palm[2, 3] - frames[i, 2, 3]
                J[0, i] = z1 * v2 - z2 * v1
                J[1, i] = z2 * v0 - z0 * v2
                J[2, i] = z0 * v1 - z1 * v0
                J[3, i], J[4, i], J[5, i] = z0, z1, z2
            for i in range(6):
                for j in range(6):
                    s = 0.0
                    for k in range(7):
                        s += J[i, k] * J[j, k]
                    A[i, j] = s + (lam2 if i == j else 0.0)
            _solve6(A, e, x)
            for k in range(7):
                s = 0.0
                for i in range(6):
                    s += J[i, k] * x[i]
                v = q[r, k] + s
                q[r, k] = lower[k] if v < lower[k] else (upper[k] if v > upper[k] else v)
    return q


@njit(cache=True, nogil=True)
def _palm_into(q, offset, d, a, alpha, base, flange_to_palm, cur, nxt, local, out):
    """World palm pose of one configuration q (7,) into out (4, 4), as :func:`palm_poses`."""
    cur[:, :] = base
    for i in range(7):
        _dh(q[i] + offset[i], d[i], a[i], alpha[i], local)
        _mul4(cur, local, nxt)
        cur[:, :] = nxt
    _mul4(cur, flange_to_palm, out)


@njit(cache=True, nogil=True)
def _norm3(x0, x1, x2):
    return math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)


@njit(cache=True, nogil=True)
def cartesian_path(
    poses, joints, counts, max_joint_step, iterations, lam2, base_inv, palm_to_flange,
    offset, d, a, alpha, base, flange_to_palm, lower, upper, tol,
):
    """Joint subgoals along straight Cartesian segments (see :func:`rrg_cli.robot.trajectory.cartesian_path`).

    poses: (n, 4, 4) palm waypoints, joints: (n, 7) their consistent solutions, counts: (n − 1,)
    subgoals per segment (at fractions k/count, linspace's values). Returns q (m, 7),
    segment (m,) int, error (m,) m and whether no joint moves more than max_joint_step
    between subgoals.
    """
    n = poses.shape[0]
    E = np.empty((3, 3))
    w = np.empty(3)
    m = 1
    for i in range(n - 1):
        m += counts[i]
    T = np.empty((m, 4, 4))
    q_lin = np.empty((m, 7))
    segment = np.zeros(m, np.int64)
    T[0] = poses[0]
    q_lin[0] = joints[0]
    r = 1
    for i in range(n - 1):
        k = counts[i]
        f = np.empty(k)
        inv = 1.0 / k
        for j in range(k):
            f[j] = (j + 1) * inv
        f[k - 1] = 1.0
        Ra = poses[i, :3, :3]
        Rb = poses[i + 1, :3, :3]
        for p in range(3):
            for c in range(3):
                E[p, c] = Ra[0, p] * Rb[0, c] + Ra[1, p] * Rb[1, c] + Ra[2, p] * Rb[2, c]
        _rotvec(E, w)
        T[r : r + k] = interpolate(poses[i], poses[i + 1], w, f)
        for j in range(k):
            for c in range(7):
                q_lin[r + j, c] = (1.0 - f[j]) * joints[i, c] + f[j] * joints[i + 1, c]
            segment[r + j] = i
        r += k

    # exact IK at the interpolated joint 3, nearest the interpolation
    F = np.empty((m, 4, 4))
    tmp = np.empty((4, 4))
    for j in range(m):
        _mul4(base_inv, T[j], tmp)
        _mul4(tmp, palm_to_flange, F[j])
    q3 = np.empty((m, 1))
    for j in range(m):
        q3[j, 0] = q_lin[j, 2]
    q_an, _, ok = ik_solutions(F, T, q3, offset, d, a, alpha, base, flange_to_palm, lower, upper, tol)
    q = np.empty((m, 7))
    jump = np.zeros(m, np.bool_)
    n_jump = 0
    for j in range(m):
        best, bd = -1, np.inf
        for c in range(q_an.shape[1]):
            if not ok[j, c]:
                continue
            s = 0.0
            for k in range(7):
                s += (q_an[j, c, k] - q_lin[j, k]) ** 2
            s = math.sqrt(s)
            if s < bd:
                best, bd = c, s
        if bd > max_joint_step:
            jump[j] = True
            n_jump += 1
            q[j] = q_lin[j]
        else:
            q[j] = q_an[j, best]
    # where the closed form jumps: damped least squares from the interpolation
    if n_jump:
        Tj = np.empty((n_jump, 4, 4))
        qj = np.empty((n_jump, 7))
        c = 0
        for j in range(m):
            if jump[j]:
                Tj[c] = T[j]
                qj[c] = q_lin[j]
                c += 1
        qd = dls_refine(Tj, qj, iterations, lam2, offset, d, a, alpha, base, flange_to_palm, lower, upper)
        c = 0
        for j in range(m):
            if jump[j]:
                q[j] = qd[c]
                c += 1
    # a subgoal farther from the path than the interpolation keeps the interpolation
    err = np.empty(m)
    cur = np.empty((4, 4))
    nxt = np.empty((4, 4))
    local = np.empty((4, 4))
    pose = np.empty((4, 4))
    for j in range(m):
        _palm_into(q[j], offset, d, a, alpha, base, flange_to_palm, cur, nxt, local, pose)
        er = _norm3(pose[0, 3] - T[j, 0, 3], pose[1, 3] - T[j, 1, 3], pose[2, 3] - T[j, 2, 3])
        _palm_into(q_lin[j], offset, d, a, alpha, base, flange_to_palm, cur, nxt, local, pose)
        el = _norm3(pose[0, 3] - T[j, 0, 3], pose[1, 3] - T[j, 1, 3], pose[2, 3] - T[j, 2, 3])
        if er > el:
            q[j] = q_lin[j]
            er = el
        err[j] = er
    continuous = True
    for j in range(1, m):
        for k in range(7):
            if not (abs(q[j, k] - q[j - 1, k]) <= max_joint_step):
                continuous = False
    return q, segment, err, continuous


@njit(cache=True, nogil=True)
def consistent_chain(
    start, F, T, q_sol, ok_sol, mids, per_step, max_position, max_rotation,
    offset, d, a, alpha, base, flange_to_palm, lower, upper, tol,
):
    """One chain of consistent joint waypoints from ``start`` (see
    :func:`rrg_cli.robot.trajectory.consistent_chains`).

    start: (7,); F: (n, 4, 4) target flanges in the DH base frame of the palm waypoints T
    (n, 4, 4); q_sol (n, K, 7), ok_sol (n, K): each waypoint's solution set Θ_i; mids (n, 4, 4):
    mids[i] the Cartesian midpoint of waypoints i − 1 and i. Each waypoint's candidates are
    the exact solutions at the previous joint 3, then Θ_i; the ``per_step`` nearest are tried
    nearest first and the first whose joint midpoint lands within (max_position,
    max_rotation) of the Cartesian midpoint is kept. Returns (chain (n, 7), complete).
    """
    n = T.shape[0]
    K = q_sol.shape[1]
    chain = np.zeros((n, 7))
    chain[0] = start
    q3 = np.empty((1, 1))
    qm = np.empty(7)
    cur = np.empty((4, 4))
    nxt = np.empty((4, 4))
    local = np.empty((4, 4))
    pose = np.empty((4, 4))
    E = np.empty((3, 3))
    e = np.empty(6)
    for i in range(1, n):
        prev = chain[i - 1]
        q3[0, 0] = prev[2]
        q_seed, _, ok_seed = ik_solutions(
            F[i : i + 1], T[i : i + 1], q3, offset, d, a, alpha, base, flange_to_palm, lower, upper, tol
        )
        cand = np.empty((8 + K, 7))
        c = 0
        for k in range(8):
            if ok_seed[0, k]:
                cand[c] = q_seed[0, k]
                c += 1
        for k in range(K):
            if ok_sol[i, k]:
                cand[c] = q_sol[i, k]
                c += 1
        if c == 0:
            return chain, False
        dist = np.empty(c)
        for k in range(c):
            s = 0.0
            for j in range(7):
                s += (cand[k, j] - prev[j]) ** 2
            dist[k] = math.sqrt(s)
        # stable: exact ties are duplicate candidates (the same solution found twice)
        order = np.argsort(dist, kind="mergesort")
        found = -1
        for r in range(min(per_step, c)):
            k = order[r]
            for j in range(7):
                qm[j] = 0.5 * (prev[j] + cand[k, j])
            _palm_into(qm, offset, d, a, alpha, base, flange_to_palm, cur, nxt, local, pose)
            _pose_error(mids[i], pose, E, e)
            if _norm3(e[0], e[1], e[2]) <= max_position and _norm3(e[3], e[4], e[5]) <= max_rotation:
                found = k
                break
        if found < 0:
            return chain, False
        chain[i] = cand[found]
    return chain, True


@njit(cache=True, nogil=True)
def table_overlaps(q, frame, local, half, lo, hi, offset, d, a, alpha, base, flange_to_palm):
    """Broad phase of the table check: world poses of the collision shapes and whether each
    one's world AABB overlaps its table box (see :class:`rrg_cli.robot.feasibility.TableChecker`).

    q: (m, 7) subgoals; frame: (P,) the DH frame (0..7, 8 = palm) each shape rides on; local:
    (P, 4, 4) its pose there; half: (P, 3) its half-extents; lo, hi: (P, 3) its table box.
    Returns world (m, P, 4, 4) and overlap (m, P) bool.
    """
    n, P = q.shape[0], frame.shape[0]
    world = np.empty((n, P, 4, 4))
    overlap = np.zeros((n, P), np.bool_)
    frames = np.empty((9, 4, 4))
    loc = np.empty((4, 4))
    for m in range(n):
        _fk_into(q[m], offset, d, a, alpha, base, frames[:8], loc)
        _mul4(frames[7], flange_to_palm, frames[8])
        for p in range(P):
            _mul4(frames[frame[p]], local[p], world[m, p])
            hit = True
            for i in range(3):
                ext = 0.0
                for j in range(3):
                    ext += abs(world[m, p, i, j]) * half[p, j]
                c = world[m, p, i, 3]
                if not (c - ext <= hi[p, i] and c + ext >= lo[p, i]):
                    hit = False
            overlap[m, p] = hit
    return world, overlap
