"""Compiled inner loops of belief tracking (numba).

The planner evaluates contact likelihoods and transition splats thousands of times per
decision; as numpy expressions they spent most of their time allocating (m, k, 3)
temporaries and gathering 8 corners per point in separate passes. These loops compute the
same numbers cell by cell. The public functions that call them (named in each docstring)
define the semantics; tests check them against plain numpy references. Compiled once per
machine (``cache=True`` keeps the machine code beside this file).
"""

from __future__ import annotations

import numba
import numpy as np

_LOG_SQRT_2PI = 0.5 * np.log(2.0 * np.pi)
# how far past a face's end a contact sliding back onto the face is looked at (m), into the
# field's blend of the two faces' normals within a voxel of the edge
_SLIDE_PAST = 0.002


@numba.njit(cache=True, nogil=True, inline="always")
def _axis(v, lo, hi, spacing, n):
    """One axis of :func:`rrg_cli.geometry.sdf.query`: (distance past the box, lower voxel,
    upper voxel, fraction, nearest voxel) of coordinate v on an axis of n samples."""
    past = 0.0
    if v < lo:
        past, v = lo - v, lo
    elif v > hi:
        past, v = v - hi, hi
    u = (v - lo) / spacing
    i0 = min(max(int(np.floor(u)), 0), max(n - 2, 0))
    f = min(max(u - i0, 0.0), 1.0)
    near = min(max(int(np.rint(u)), 0), n - 1)
    return past, i0, min(i0 + 1, n - 1), f, near


@numba.njit(cache=True, nogil=True, inline="always")
def _trilinear(values, x0, y0, z0, x1, y1, z1, fx, fy, fz):
    """Trilinear value of the samples values[x0|x1, y0|y1, z0|z1] at fractions (fx, fy, fz)."""
    return ((1.0 - fx) * ((1.0 - fy) * ((1.0 - fz) * values[x0, y0, z0] + fz * values[x0, y0, z1])
                          + fy * ((1.0 - fz) * values[x0, y1, z0] + fz * values[x0, y1, z1]))
            + fx * ((1.0 - fy) * ((1.0 - fz) * values[x1, y0, z0] + fz * values[x1, y0, z1])
                    + fy * ((1.0 - fz) * values[x1, y1, z0] + fz * values[x1, y1, z1])))


@numba.njit(cache=True, nogil=True)
def contact_loglik(cells, pos, unit, has_n, pos_sigma, nrm_sigma, prop_sigma, values, normals, origin, spacing,
                   upper, out):
    """:func:`rrg_cli.wrt.likelihood.contact_loglik` over cells (m, 3) into out (m,).

    pos, unit: (k, 3) contact positions and unit normals (zero rows where has_n (k,) is
    False); pos_sigma: (k,) each sensor's own σ; prop_sigma: the σ of the one proprioception
    offset o all contacts of a reading share (0: none); values (nx, ny, nz), normals
    (nx, ny, nz, 3): the SDF; origin, upper: (3,) its box.

    Each contact is explained by the likelier of two surface points (§3.8.3, Fig. 3-6): the
    closest one, and the one reached from the contact along its sensed normal (which finds
    the right face where the closest lies on another face round an edge, Fig. 3-6 c, d).
    Its distance is d_i = n_iᵀo + η_i (n_i the surface normal there, η_i ~ N(0, σ_i²),
    o ~ N(0, σ_p² I)): d ~ N(0, D + σ_p² N Nᵀ), scored through Woodbury's identity with the
    3 × 3 matrix M = σ_p⁻² I + Σ n_i n_iᵀ/σ_i².
    """
    nx, ny, nz = values.shape
    k, m = pos.shape[0], cells.shape[0]
    const = 0.0
    for i in range(k):
        const -= np.log(pos_sigma[i]) + _LOG_SQRT_2PI
        if has_n[i]:
            const -= np.log(nrm_sigma[i]) + _LOG_SQRT_2PI
    cos, sin = np.cos(cells[:, 2]), np.sin(cells[:, 2])
    out[:] = const
    shared = prop_sigma > 0.0
    dist = np.empty((k, m)) if shared else np.empty((0, 0))
    snrm = np.empty((k, m, 3)) if shared else np.empty((0, 0, 3))
    for i in range(k):
        px, py, pz, ux, uy, uz = pos[i, 0], pos[i, 1], pos[i, 2], unit[i, 0], unit[i, 1], unit[i, 2]
        half_pos = 0.5 / pos_sigma[i] ** 2
        half_nrm = 0.5 / nrm_sigma[i] ** 2 if has_n[i] else 0.0
        reach = 3.0 * np.sqrt(pos_sigma[i] ** 2 + prop_sigma**2)  # how far along the normal to look
        for j in range(m):
            c, s = cos[j], sin[j]
            dx, dy = px - cells[j, 0], py - cells[j, 1]
            # the contact and its normal in the object at cell j
            qx, qy, qz = c * dx + s * dy, -s * dx + c * dy, pz
            lnx, lny, lnz = c * ux + s * uy, -s * ux + c * uy, uz
            d, n0, n1, n2 = _sdf_at(values, normals, origin, upper, spacing, qx, qy, qz)
            score = -half_pos * d * d
            if has_n[i]:
                score -= half_nrm * _angle(lnx, lny, lnz, n0, n1, n2) ** 2
                nm = max(np.sqrt(n0 * n0 + n1 * n1 + n2 * n2), 1e-12)
                # the contact less its closest point (the slide below starts from it)
                vx, vy, vz = d * n0 / nm, d * n1 / nm, d * n2 / nm
                # march along the sensed normal to the surface: the face the normal names
                tx, ty, tz, travel, dd = qx, qy, qz, 0.0, d
                for _ in range(12):
                    if abs(dd) < 1e-4 or travel > reach:
                        break
                    tx, ty, tz = tx - dd * lnx, ty - dd * lny, tz - dd * lnz
                    travel += abs(dd)
                    dd = _sdf_at(values, normals, origin, upper, spacing, tx, ty, tz)[0]
                if abs(dd) < 1e-3 and travel <= reach:
                    _, b0, b1, b2 = _sdf_at(values, normals, origin, upper, spacing, tx, ty, tz)
                    # signed along the surface normal there: outside positive, as the field
                    signed = travel if (qx - tx) * b0 + (qy - ty) * b1 + (qz - tz) * b2 >= 0.0 else -travel
                    alt = -half_pos * signed * signed - half_nrm * _angle(lnx, lny, lnz, b0, b1, b2) ** 2
                    if alt > score:
                        score, d, n0, n1, n2 = alt, signed, b0, b1, b2
                # slide across the sensed face: a contact read just past the face's end (its true
                # point clipped at the edge, the noise beyond it) has the edge as its closest point,
                # whose normal is not the face's; the face's point beside it is reached by moving
                # along the face, the move scored as position error
                along = vx * lnx + vy * lny + vz * lnz
                wx, wy, wz = vx - along * lnx, vy - along * lny, vz - along * lnz
                slide = np.sqrt(wx * wx + wy * wy + wz * wz)
                if 1e-4 < slide <= reach:
                    moved = slide + _SLIDE_PAST  # all of it position error: no free slide round a curve
                    sx, sy, sz = qx - moved / slide * wx, qy - moved / slide * wy, qz - moved / slide * wz
                    ds, c0, c1, c2 = _sdf_at(values, normals, origin, upper, spacing, sx, sy, sz)
                    alt = -half_pos * (moved * moved + ds * ds) - half_nrm * _angle(lnx, lny, lnz, c0, c1, c2) ** 2
                    if alt > score:
                        score, d, n0, n1, n2 = alt, ds, c0, c1, c2
            if shared:
                nn = np.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
                if nn > 1e-12:
                    n0, n1, n2 = n0 / nn, n1 / nn, n2 / nn
                dist[i, j] = d
                snrm[i, j, 0], snrm[i, j, 1], snrm[i, j, 2] = n0, n1, n2
                score += half_pos * d * d  # the distance is scored jointly below (a slide stays: its own)
            out[j] += score
    if not shared:
        return out
    inv_p = 1.0 / prop_sigma**2
    for j in range(m):
        q = 0.0
        g0 = g1 = g2 = 0.0
        m00 = m11 = m22 = inv_p
        m01 = m02 = m12 = 0.0
        for i in range(k):
            a = 1.0 / pos_sigma[i] ** 2
            d = dist[i, j]
            n0, n1, n2 = snrm[i, j, 0], snrm[i, j, 1], snrm[i, j, 2]
            q += a * d * d
            g0 += a * d * n0
            g1 += a * d * n1
            g2 += a * d * n2
            m00 += a * n0 * n0
            m11 += a * n1 * n1
            m22 += a * n2 * n2
            m01 += a * n0 * n1
            m02 += a * n0 * n2
            m12 += a * n1 * n2
        # gᵀ M⁻¹ g by the adjugate of the symmetric 3 × 3 M
        c00, c11, c22 = m11 * m22 - m12 * m12, m00 * m22 - m02 * m02, m00 * m11 - m01 * m01
        c01, c02, c12 = m02 * m12 - m01 * m22, m01 * m12 - m02 * m11, m01 * m02 - m00 * m12
        det = m00 * c00 + m01 * c01 + m02 * c02
        quad = (g0 * (c00 * g0 + c01 * g1 + c02 * g2) + g1 * (c01 * g0 + c11 * g1 + c12 * g2)
                + g2 * (c02 * g0 + c12 * g1 + c22 * g2)) / det
        # log det(D + σ_p² N Nᵀ) − log det D = log det(σ_p² M)
        out[j] += -0.5 * (q - quad) - 0.5 * np.log(det * prop_sigma**6)
    return out


@numba.njit(cache=True, nogil=True, inline="always")
def _angle(ax, ay, az, bx, by, bz):
    """Angle between unit vector a and vector b (normalised here; 0 length: π/2)."""
    nb = np.sqrt(bx * bx + by * by + bz * bz)
    if nb < 1e-12:
        return 0.5 * np.pi
    return np.arccos(min(max((ax * bx + ay * by + az * bz) / nb, -1.0), 1.0))


@numba.njit(cache=True, nogil=True, inline="always")
def _sdf_at(values, normals, origin, upper, spacing, x, y, z):
    """Signed distance (trilinear, plus the distance past the field's box) and the trilinear
    outward normal (unnormalised) at an object-frame point."""
    nx, ny, nz = values.shape
    bx, x0, x1, fx, _ = _axis(x, origin[0], upper[0], spacing, nx)
    by, y0, y1, fy, _ = _axis(y, origin[1], upper[1], spacing, ny)
    bz, z0, z1, fz, _ = _axis(z, origin[2], upper[2], spacing, nz)
    d = _trilinear(values, x0, y0, z0, x1, y1, z1, fx, fy, fz) + np.sqrt(bx * bx + by * by + bz * bz)
    n0 = _trilinear(normals[:, :, :, 0], x0, y0, z0, x1, y1, z1, fx, fy, fz)
    n1 = _trilinear(normals[:, :, :, 1], x0, y0, z0, x1, y1, z1, fx, fy, fz)
    n2 = _trilinear(normals[:, :, :, 2], x0, y0, z0, x1, y1, z1, fx, fy, fz)
    return d, n0, n1, n2


@numba.njit(cache=True, nogil=True, inline="always")
def _deposit(out, w, fx, fy, ft, nx, ny, nt, periodic_theta):
    x0, y0, t0 = int(np.floor(fx)), int(np.floor(fy)), int(np.floor(ft))
    ax, ay, at = fx - x0, fy - y0, ft - t0
    if 0 <= x0 and x0 + 1 < nx and 0 <= y0 and y0 + 1 < ny and 0 <= t0 and t0 + 1 < nt:
        # all eight corners on the grid (the usual case): no bounds checks
        base = (x0 * ny + y0) * nt + t0
        w00, w01 = w * (1.0 - ax) * (1.0 - ay), w * (1.0 - ax) * ay
        w10, w11 = w * ax * (1.0 - ay), w * ax * ay
        out[base] += w00 * (1.0 - at)
        out[base + 1] += w00 * at
        out[base + nt] += w01 * (1.0 - at)
        out[base + nt + 1] += w01 * at
        out[base + ny * nt] += w10 * (1.0 - at)
        out[base + ny * nt + 1] += w10 * at
        out[base + ny * nt + nt] += w11 * (1.0 - at)
        out[base + ny * nt + nt + 1] += w11 * at
        return
    for ix in range(2):
        xi = x0 + ix
        if xi < 0 or xi >= nx:
            continue
        wx = w * (ax if ix else 1.0 - ax)
        for iy in range(2):
            yi = y0 + iy
            if yi < 0 or yi >= ny:
                continue
            wxy = wx * (ay if iy else 1.0 - ay)
            for it in range(2):
                ti = t0 + it
                if periodic_theta:
                    ti %= nt
                elif ti < 0 or ti >= nt:
                    continue
                out[(xi * ny + yi) * nt + ti] += wxy * (at if it else 1.0 - at)


@numba.njit(cache=True, nogil=True)
def bump_split(probs, x, y, th, force, tau0, com, metres_per_force, radians_per_torque, p_bump,
               shrink, stay_zone, rad_per_metre, spacing, periodic_theta, floor, stays, moved):
    """The two branches of :func:`rrg_cli.wrt.transition.transition_mass` before blurring.

    probs: (nx, ny, nθ) prior; x, y, th: its cell coordinates; force (2,), tau0: the summed
    unit forces and their torque about the world origin; com: (3,) object frame. Each cell's
    bumped pose w_b (as :func:`rrg_cli.wrt.transition.bump_poses`) and its stay probability
    split its mass: p_s·b stays in ``stays`` (nx·ny·nθ,), (1 − p_s)·b is deposited trilinearly
    at w_b in ``moved`` (nx·ny·nθ,); p_s = 1 − p_b, or (1 − p_b)/(1 + |w_b − w|/zone) when
    ``shrink``. Cells holding at most ``floor`` stay whole: negligible mass is not worth a bump,
    and nothing is lost. -> the mean bump size |w_b − w| (m, normalised) over the mass split.
    """
    nx, ny, nt = probs.shape
    # dθ = r·(τ0 − (x_i + a_k)·F_y + (y_j + b_k)·F_x) is a sum of per-axis terms, so its cosine
    # and sine come from per-axis ones by the angle-addition formulas: no trigonometry per cell
    cy, sy = np.cos(radians_per_torque * y * force[0]), np.sin(radians_per_torque * y * force[0])
    a, b = np.empty(nt), np.empty(nt)  # centre of mass − origin, world, per θ
    for k in range(nt):
        ct, st = np.cos(th[k]), np.sin(th[k])
        a[k], b[k] = ct * com[0] - st * com[1], st * com[0] + ct * com[1]
    base = np.empty((nx, nt))
    for i in range(nx):
        for k in range(nt):
            base[i, k] = radians_per_torque * (tau0 - (x[i] + a[k]) * force[1] + b[k] * force[0])
    cb, sb = np.cos(base), np.sin(base)
    inv_dx, inv_dy, inv_dt = 1.0 / spacing[0], 1.0 / spacing[1], 1.0 / spacing[2]
    size_sum, mass_sum = 0.0, 0.0
    for i in range(nx):
        for j in range(ny):
            dth_y = radians_per_torque * y[j] * force[0]
            for k in range(nt):  # θ innermost: the grid's contiguous axis
                p = probs[i, j, k]
                c = (i * ny + j) * nt + k
                if p <= floor:
                    stays[c] = p
                    continue
                # F is the same for every w; only the lever arm about the centre of mass changes
                dth = base[i, k] + dth_y
                cd, sd = cb[i, k] * cy[j] - sb[i, k] * sy[j], sb[i, k] * cy[j] + cb[i, k] * sy[j]
                sx = a[k] - (cd * a[k] - sd * b[k]) + metres_per_force * force[0]
                sy_ = b[k] - (sd * a[k] + cd * b[k]) + metres_per_force * force[1]
                size = np.sqrt(sx * sx + sy_ * sy_ + (dth / rad_per_metre) ** 2)
                size_sum += p * size
                mass_sum += p
                p_stay = (1.0 - p_bump) / (1.0 + size / stay_zone) if shrink else 1.0 - p_bump
                stays[c] = p * p_stay
                _deposit(moved, p * (1.0 - p_stay), i + sx * inv_dx, j + sy_ * inv_dy, k + dth * inv_dt,
                         nx, ny, nt, periodic_theta)
    return size_sum / mass_sum if mass_sum > 0 else 0.0


@numba.njit(cache=True, nogil=True)
def peak_mean_shift(off, w, inv2v, tol, max_iter):
    """Peak near 0 of S(u) = Σ_i w_i exp(−|u − off_i|²·inv2v) (the smoothed MLS of §3.4.1).

    off: (n, 3) cell offsets, w: (n,) weights -> u (3,), in cells. The mean-shift step
    u ← Σ k_i off_i / Σ k_i (k_i the terms of S) always climbs S and its fixed points are
    exactly S's stationary points, so from the best cell it reaches the peak Nelder–Mead
    finds; where the Hessian is negative definite a Newton step replaces it if it climbs,
    which converges in a few iterations instead of mean-shift's many.
    """
    u = np.zeros(3)
    n = off.shape[0]
    d = np.empty((n, 3))
    k = np.empty(n)
    last = -1.0
    u_prev, shift = np.zeros(3), np.zeros(3)
    for _ in range(max_iter):
        total = 0.0
        for i in range(n):
            d2 = 0.0
            for a in range(3):
                d[i, a] = off[i, a] - u[a]
                d2 += d[i, a] * d[i, a]
            k[i] = w[i] * np.exp(-d2 * inv2v)
            total += k[i]
        if total < last:  # the Newton step went downhill: take the mean-shift step instead
            u = u_prev + shift
            last = -1.0
            continue
        g = np.zeros(3)  # Σ k_i d_i (∝ ∇S)
        m = np.zeros((3, 3))  # Σ k_i d_i d_iᵀ
        for i in range(n):
            for a in range(3):
                g[a] += k[i] * d[i, a]
                for b in range(3):
                    m[a, b] += k[i] * d[i, a] * d[i, b]
        shift = g / total
        # H = 4·inv2v²·M − 2·inv2v·S·I, ∇S = 2·inv2v·g: the Newton step is −H⁻¹∇S
        hess = 4.0 * inv2v * inv2v * m
        for a in range(3):
            hess[a, a] -= 2.0 * inv2v * total
        step = shift
        if np.all(np.linalg.eigvalsh(hess) < 0.0):
            step = -np.linalg.solve(hess, 2.0 * inv2v * g)
        if np.max(np.abs(step)) < tol:
            return u + step
        u_prev, last = u.copy(), total
        u = u + step
    return u


@numba.njit(cache=True, nogil=True)
def blur3(src, kx, ky, kt, wrap_theta, tmp, out, add):
    """Separable correlation of src (nx, ny, nθ) with odd kernels kx, ky, kt along x, y, θ into
    out (same shape; added to it if ``add``; tmp is scratch of that shape): zero beyond the x/y
    ends, θ zero beyond its ends or wrapping (``wrap_theta``) — scipy.ndimage.correlate1d's
    'constant' and 'wrap' modes applied axis after axis. Each pass runs along contiguous rows,
    so it vectorises."""
    nx, ny, nt = src.shape
    hx, hy, ht = (kx.shape[0] - 1) // 2, (ky.shape[0] - 1) // 2, (kt.shape[0] - 1) // 2
    # x: tmp[i] = Σ_t kx[t]·src[i + t − hx], whole (ny, nθ) slabs at a time
    for i in range(nx):
        tmp[i] = 0.0
        for t in range(kx.shape[0]):
            q = i + t - hx
            if 0 <= q < nx:
                w = kx[t]
                for j in range(ny):
                    for l in range(nt):
                        tmp[i, j, l] += w * src[q, j, l]
    # y into a θ row padded by ht on both sides (wrapped or zero), then θ along it: the θ
    # pass then needs no bounds test per tap
    pad = np.empty(nt + 2 * ht)
    for i in range(nx):
        for j in range(ny):
            pad[:] = 0.0
            for t in range(ky.shape[0]):
                q = j + t - hy
                if 0 <= q < ny:
                    w = ky[t]
                    for l in range(nt):
                        pad[ht + l] += w * tmp[i, q, l]
            if wrap_theta:
                for p in range(ht):
                    pad[p] = pad[ht + (p - ht) % nt]
                    pad[ht + nt + p] = pad[ht + p % nt]
            if not add:
                out[i, j] = 0.0
            for t in range(kt.shape[0]):  # tap-major: the innermost loop runs along the row
                w = kt[t]
                for l in range(nt):
                    out[i, j, l] += w * pad[l + t]
    return out


@numba.njit(cache=True, nogil=True)
def _theta_weights(T, nt, periodic_theta):
    """Linear-interpolation corners of θ indices T (c,) on an axis of nt samples: lower and upper
    index (c,), their weights (c,); a corner off a non-periodic axis weighs 0."""
    c = T.shape[0]
    t0, t1 = np.zeros(c, np.int64), np.zeros(c, np.int64)
    w0, w1 = np.zeros(c), np.zeros(c)
    for k in range(c):
        lo = int(np.floor(T[k]))
        f = T[k] - lo
        for hi, idx, w in ((0, lo, 1.0 - f), (1, lo + 1, f)):
            if periodic_theta:
                idx %= nt
            elif idx < 0 or idx >= nt:
                continue
            if hi:
                t1[k], w1[k] = idx, w
            else:
                t0[k], w0[k] = idx, w
    return t0, t1, w0, w1


@numba.njit(cache=True, nogil=True, inline="always")
def _xy_corners(x, y, nx, ny):
    """Bilinear corners of (x, y) on an nx × ny grid: 4 (i, j) pairs and weights (0 off the grid)."""
    ci, cj, cw = np.zeros(4, np.int64), np.zeros(4, np.int64), np.zeros(4)
    x0, y0 = int(np.floor(x)), int(np.floor(y))
    fx, fy = x - x0, y - y0
    n = 0
    for dx in range(2):
        for dy in range(2):
            xi, yi = x0 + dx, y0 + dy
            if 0 <= xi < nx and 0 <= yi < ny:
                ci[n], cj[n] = xi, yi
                cw[n] = (fx if dx else 1.0 - fx) * (fy if dy else 1.0 - fy)
            n += 1
    return ci, cj, cw


@numba.njit(cache=True, nogil=True)
def rigid_pull(values, X, Y, T, periodic_theta, out):
    """Trilinear interpolation at the indices of a rigid motion: out[i, j, k] =
    values trilinearly at (X[i, j], Y[i, j], T[k]) (:func:`rrg_cli.wrt.belief.rigid_frac`), zero
    off the grid, θ wrapping when periodic. values: (nx, ny, nθ); X, Y: (a, b); T: (c,).
    A rigid motion's θ index depends on k alone, so θ corners are computed once."""
    nx, ny, nt = values.shape
    t0, t1, w0, w1 = _theta_weights(T, nt, periodic_theta)
    for i in range(X.shape[0]):
        for j in range(X.shape[1]):
            ci, cj, cw = _xy_corners(X[i, j], Y[i, j], nx, ny)
            for k in range(T.shape[0]):
                acc = 0.0
                for c in range(4):
                    acc += cw[c] * (w0[k] * values[ci[c], cj[c], t0[k]] + w1[k] * values[ci[c], cj[c], t1[k]])
                out[i, j, k] = acc
    return out


@numba.njit(cache=True, nogil=True)
def rigid_region_mass(values, X, Y, T, periodic_theta, ri, rj, rk, rw):
    """(Σ over the region's cells weighted by rw, Σ over all cells) of :func:`rigid_pull`'s
    output, without storing it. ri, rj, rk: (r,) the region's cell indices; rw: (r,) weights."""
    nx, ny, nt = values.shape
    t0, t1, w0, w1 = _theta_weights(T, nt, periodic_theta)
    # Σ over θ' of the pull is each source row dotted with the θ weights' column sums
    wsum = np.zeros(nt)
    for k in range(T.shape[0]):
        wsum[t0[k]] += w0[k]
        wsum[t1[k]] += w1[k]
    rowdot = np.zeros((nx, ny))
    for i in range(nx):
        for j in range(ny):
            acc = 0.0
            for t in range(nt):
                acc += values[i, j, t] * wsum[t]
            rowdot[i, j] = acc
    total = 0.0
    for i in range(X.shape[0]):
        for j in range(X.shape[1]):
            ci, cj, cw = _xy_corners(X[i, j], Y[i, j], nx, ny)
            for c in range(4):
                total += cw[c] * rowdot[ci[c], cj[c]]
    inside = 0.0
    for r in range(ri.shape[0]):
        ci, cj, cw = _xy_corners(X[ri[r], rj[r]], Y[ri[r], rj[r]], nx, ny)
        k = rk[r]
        for c in range(4):
            inside += rw[r] * cw[c] * (w0[k] * values[ci[c], cj[c], t0[k]] + w1[k] * values[ci[c], cj[c], t1[k]])
    return inside, total


@numba.njit(cache=True, nogil=True)
def rigid_kept(values, X, Y, T, n0, n1, n2, periodic_theta):
    """Mass of the cells of ``values`` whose image (X[i, j], Y[i, j], T[k]) lies within the cells
    of an n0 × n1 × n2 grid (every θ on a periodic axis)."""
    kept = 0.0
    for i in range(X.shape[0]):
        for j in range(X.shape[1]):
            if not (-0.5 <= X[i, j] < n0 - 0.5 and -0.5 <= Y[i, j] < n1 - 0.5):
                continue
            for k in range(T.shape[0]):
                if periodic_theta or -0.5 <= T[k] < n2 - 0.5:
                    kept += values[i, j, k]
    return kept


@numba.njit(cache=True, nogil=True)
def weigh(mass, loglik, floor, out):
    """out = mass · exp(loglik − max loglik) over the cells holding more than ``floor`` mass
    with a finite loglik, else 0 (all (n,) float64; the max is taken over those cells too);
    returns Σ out (0 when there are none). The posterior weights of the planner's branch
    beliefs in one pass instead of five; which cells count depends on this mass alone (not on
    what other nodes have computed of the loglik)."""
    top = -np.inf
    for i in range(loglik.shape[0]):
        if mass[i] > floor and np.isfinite(loglik[i]) and loglik[i] > top:
            top = loglik[i]
    total = 0.0
    for i in range(loglik.shape[0]):
        w = 0.0
        if mass[i] > floor and np.isfinite(loglik[i]):
            w = mass[i] * np.exp(loglik[i] - top)
        out[i] = w
        total += w
    return total


@numba.njit(cache=True, nogil=True)
def swept_min_sdf(cell_xy, group_start, group_theta, pts, stage, values, corner_min, origin, spacing, lo, hi,
                  bin_width, out):
    """Least negative SDF value per (cell, stage) of world points swept past an object at each cell.

    cell_xy: (m, 2) cell positions grouped by angle: group g holds cells
    group_start[g]:group_start[g + 1], all at θ = group_theta[g]; pts: (p, 3) world points whose
    z lies within the object's inside box; stage: (p,) int in [0, k); values: the SDF samples
    (origin, spacing); corner_min: (nx − 1, ny − 1, nz − 1) the least of each voxel cube's 8
    samples (a lower bound of its trilinear values); lo, hi: (3,) the object-frame box outside
    which the field is never negative; out: (m, k) of zeros, lowered to the least trilinear
    field value of the stage's points (so −out is the deepest penetration).
    Per angle the points are rotated once and binned by x (``bin_width`` m), sorted by y
    within a bin; a cell at t sees point p at R(−θ)p − R(−θ)t, so per x bin two binary
    searches find the points inside the box in x and y, and a point is interpolated only if
    its voxel cube can hold a value below the stage's least.
    """
    nx, ny, nz = values.shape
    n = pts.shape[0]
    ax, ay = np.empty(n), np.empty(n)
    for g in range(group_theta.shape[0]):
        c, s = np.cos(group_theta[g]), np.sin(group_theta[g])
        for i in range(n):  # R(−θ)·p
            ax[i] = c * pts[i, 0] + s * pts[i, 1]
            ay[i] = -s * pts[i, 0] + c * pts[i, 1]
        x_min = ax.min()
        nbins = int((ax.max() - x_min) / bin_width) + 1
        xbin = ((ax - x_min) / bin_width).astype(np.int64)
        order = np.argsort(xbin * 1e3 + (ay - ay.min()) / (ay.max() - ay.min() + 1e-12))
        ys = ay[order]
        bstart = np.searchsorted(xbin[order], np.arange(nbins + 1))
        for j in range(group_start[g], group_start[g + 1]):
            bx = c * cell_xy[j, 0] + s * cell_xy[j, 1]
            by = -s * cell_xy[j, 0] + c * cell_xy[j, 1]
            b_first = max(int((lo[0] + bx - x_min) / bin_width), 0)
            b_last = min(int((hi[0] + bx - x_min) / bin_width), nbins - 1)
            for b in range(b_first, b_last + 1):
                first = bstart[b] + np.searchsorted(ys[bstart[b]:bstart[b + 1]], lo[1] + by, side="left")
                last = bstart[b] + np.searchsorted(ys[bstart[b]:bstart[b + 1]], hi[1] + by, side="right")
                for q in range(first, last):
                    i = order[q]
                    ux = ax[i] - bx
                    if ux < lo[0] or ux > hi[0]:
                        continue
                    fx = (ux - origin[0]) / spacing
                    fy = (ay[i] - by - origin[1]) / spacing
                    fz = (pts[i, 2] - origin[2]) / spacing
                    x0 = min(max(int(np.floor(fx)), 0), nx - 2)
                    y0 = min(max(int(np.floor(fy)), 0), ny - 2)
                    z0 = min(max(int(np.floor(fz)), 0), nz - 2)
                    best = out[j, stage[i]]
                    if corner_min[x0, y0, z0] >= best:
                        continue
                    tx = min(max(fx - x0, 0.0), 1.0)
                    ty = min(max(fy - y0, 0.0), 1.0)
                    tz = min(max(fz - z0, 0.0), 1.0)
                    v = _trilinear(values, x0, y0, z0, x0 + 1, y0 + 1, z0 + 1, tx, ty, tz)
                    if v < best:
                        out[j, stage[i]] = v
    return out


@numba.njit(cache=True, nogil=True)
def shift_splat(mass, scale, ox, oy, ot, periodic_theta, floor, out):
    """Deposit scale·mass[i, j, k] trilinearly at the fractional index (i + ox[k], j + oy[k], ot[k])
    of out (nx·ny·nθ',), dropping what lands off the grid (θ wraps if periodic): the splat of
    a motion whose offset depends on θ alone, as a turn about the centre of mass. Cells holding
    at most ``floor`` are left out."""
    nx, ny, nt = mass.shape
    for i in range(nx):
        for j in range(ny):
            for k in range(nt):
                if mass[i, j, k] > floor:
                    w = scale * mass[i, j, k]
                    _deposit(out, w, i + ox[k], j + oy[k], ot[k], nx, ny, nt, periodic_theta)
    return out


@numba.njit(cache=True, nogil=True, inline="always")
def _inside_share(c, side, tol):
    """Share of the interval c ± side/2 inside [−tol, tol]."""
    lo, hi = max(c - 0.5 * side, -tol), min(c + 0.5 * side, tol)
    return min(max((hi - lo) / side, 0.0), 1.0)


@numba.njit(cache=True, nogil=True)
def goal_mass(probs, x, y, th, e, spacing, tol, ok, e0, tspacing, tperiodic, floor):
    """Σ_w b(w)·f(e⁻¹·w)·ok(e⁻¹·w) over the cells w of a belief (any grid, any frame).

    probs (nx, ny, nθ) with cell coordinates x, y, th and sides ``spacing`` (3,); e (3,) the
    estimate; tol (3,) the tolerances (θ ≤ 0: none); f the share of the cell (taken
    axis-aligned in e's frame) inside the tolerances; ok (mx, my, mθ) float: the weight of the
    stored table's cells around e0 (1 where the simulated goal grasp has the required contacts,
    or the measured chance of success; looked up at the nearest cell of e0·(e⁻¹·w)); tspacing
    its spacing. Cells at most ``floor`` skipped.
    """
    nx, ny, nt = probs.shape
    mx, my, mt = ok.shape
    ce, se = np.cos(e[2]), np.sin(e[2])
    c0, s0 = np.cos(e0[2]), np.sin(e0[2])
    total = 0.0
    for k in range(nt):
        rt = (th[k] - e[2] + np.pi) % (2.0 * np.pi) - np.pi
        ft = _inside_share(rt, spacing[2], tol[2]) if tol[2] > 0.0 else 1.0
        if ft <= 0.0:
            continue
        kk = int(np.rint(rt / tspacing[2] + (mt - 1) / 2.0))
        if tperiodic:
            kk %= mt
        elif kk < 0 or kk >= mt:
            continue
        for i in range(nx):
            for j in range(ny):
                p = probs[i, j, k]
                if p <= floor:
                    continue
                dx, dy = x[i] - e[0], y[j] - e[1]
                rx, ry = ce * dx + se * dy, -se * dx + ce * dy
                f = ft * _inside_share(rx, spacing[0], tol[0]) * _inside_share(ry, spacing[1], tol[1])
                if f <= 0.0:
                    continue
                ii = int(np.rint((c0 * rx - s0 * ry) / tspacing[0] + (mx - 1) / 2.0))
                jj = int(np.rint((s0 * rx + c0 * ry) / tspacing[1] + (my - 1) / 2.0))
                if 0 <= ii < mx and 0 <= jj < my:
                    total += p * f * ok[ii, jj, kk]
    return total
