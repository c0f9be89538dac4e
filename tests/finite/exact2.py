"""Exact value iteration for two-state POMDPs (test oracle): alpha vectors pruned to the 1-D upper envelope."""

import numpy as np


def envelope(V: np.ndarray, tol: float = 1e-12) -> np.ndarray:
    """Rows of V (n, 2) maximal for some belief p = P(state 1) in [0, 1] (convex-hull trick)."""
    a, d = V[:, 0], V[:, 1] - V[:, 0]
    order = np.lexsort((a, d))  # by slope, then intercept
    hull: list[int] = []
    for i in order:
        # equal slopes: the later one has the larger intercept
        while hull and abs(d[hull[-1]] - d[i]) < 1e-15:
            hull.pop()
        while len(hull) >= 2:
            j, k = hull[-2], hull[-1]
            # k is useless if i overtakes j no later than k does
            x_jk = (a[j] - a[k]) / (d[k] - d[j])
            x_ji = (a[j] - a[i]) / (d[i] - d[j])
            if x_ji <= x_jk + tol:
                hull.pop()
            else:
                break
        hull.append(i)
    # breakpoints between consecutive hull lines; keep lines whose interval meets [0, 1]
    h = np.array(hull)
    if len(h) == 1:
        return V[h]
    x = (a[h[:-1]] - a[h[1:]]) / (d[h[1:]] - d[h[:-1]])
    lo = np.concatenate([[-np.inf], x])
    hi = np.concatenate([x, [np.inf]])
    keep = (hi > 0 + tol) & (lo < 1 - tol) & (hi - lo > tol)
    h = list(h[keep])
    # drop lines that rise less than `drop` above their neighbours (error ≤ drop per iteration,
    # ≤ drop/(1−γ) overall): without this, some models keep an ever-growing envelope
    drop = 1e-11
    while len(h) >= 3:
        H = np.array(h)
        j, k, i = H[:-2], H[1:-1], H[2:]
        x = (a[j] - a[i]) / (d[i] - d[j])
        x = np.clip(x, 0, 1)
        excess = (a[k] + d[k] * x) - (a[j] + d[j] * x)
        m = int(np.argmin(excess))
        if excess[m] >= drop:
            break
        del h[m + 1]
    return V[np.array(h)]


def exact_values(T, O, R, gamma, tol=1e-9, max_iter=5000):
    """Infinite-horizon optimal alpha vectors (to tol) of a 2-state POMDP. T (A,2,2), O (A,2,Z), R (A,2)."""
    A, _, Z = O.shape
    # start from the blind policies' values (a lower bound): the iterates then rise to V*
    G = envelope(np.stack([np.linalg.solve(np.eye(2) - gamma * T[a], R[a]) for a in range(A)]))
    grid = np.linspace(0, 1, 101)
    for _ in range(max_iter):
        new = []
        for a in range(A):
            acc = np.zeros((1, 2))
            for z in range(Z):
                # g(s) = γ Σ_s' T[a,s,s'] O[a,s',z] α(s')
                g = gamma * (G * O[a][:, z][None]) @ T[a].T
                acc = envelope((acc[:, None, :] + g[None]).reshape(-1, 2))
            new.append(acc + R[a])
        newG = envelope(np.vstack(new))
        old_v = (G[:, 0][None] + grid[:, None] * (G[:, 1] - G[:, 0])[None]).max(1)
        new_v = (newG[:, 0][None] + grid[:, None] * (newG[:, 1] - newG[:, 0])[None]).max(1)
        G = newG
        if np.max(np.abs(new_v - old_v)) < tol:
            break
    return G


def exact_value_at(G, b):
    return float((G @ b).max())
