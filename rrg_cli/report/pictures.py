"""Per-step belief pictures (like Fig. 3-9): the belief summed over θ, its most likely state,
the true pose and the goal region around the estimate."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def belief_pictures(result, goal, out_dir: Path) -> list[Path]:
    """One PNG per step of ``result`` (a TrialResult run with ``keep_beliefs``). -> paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for step in result.steps:
        if step.belief_xy is None:
            continue
        # each step on its own grid: the variable-resolution belief changes grids mid-trial
        frame = step.picture or result.grid
        extent = _extent(frame)
        truth = (frame.get("true_pose") if step.picture else None) or result.true_pose
        fig, ax = plt.subplots(figsize=(4.2, 4.0), dpi=90)
        img = np.asarray(step.belief_xy).T
        # √p: a linear scale shows only the peak, the spread the next action must cover vanishes
        ax.imshow(np.sqrt(img / max(img.max(), 1e-300)), origin="lower", extent=extent, cmap="hot",
                  interpolation="nearest")
        mean = np.asarray(step.mean)
        if truth is not None:  # a robot does not know where the object truly is
            ax.plot(*truth[:2], "c+", ms=12, mew=2, label="true pose")
        ax.plot(*mean[:2], "bx", ms=8, mew=2, label="belief mean")
        e = np.asarray(step.e)
        ax.add_patch(Rectangle((e[0] - goal.x_tol, e[1] - goal.y_tol), 2 * goal.x_tol, 2 * goal.y_tol,
                               fill=False, ec="lime", lw=1.5, label="goal region at e"))
        ax.set_title(f"{result.object} step {step.index}: {step.wrt}\n"
                     f"belief after it (√p, summed over θ)  P(G)={step.p_goal:.2f}",
                     fontsize=9)
        # the true pose and the goal region may lie off a fine grid: show them all the same
        shown = [] if truth is None else [truth]
        xs = [extent[0], extent[1], *(t[0] for t in shown), e[0] - goal.x_tol, e[0] + goal.x_tol]
        ys = [extent[2], extent[3], *(t[1] for t in shown), e[1] - goal.y_tol, e[1] + goal.y_tol]
        pad = 0.005
        ax.set_xlim(min(xs) - pad, max(xs) + pad)
        ax.set_ylim(min(ys) - pad, max(ys) + pad)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(fontsize=6, loc="upper right")
        fig.tight_layout()
        path = out_dir / f"step{step.index:02d}.png"
        fig.savefig(path)
        plt.close(fig)
        paths.append(path)
    return paths


def _extent(frame: dict) -> list[float]:
    """imshow extent [x0, x1, y0, y1] of a grid {centre, spacing, shape}."""
    centre = np.asarray(frame["centre"], float)
    spacing = np.asarray(frame["spacing"], float)
    half = (np.asarray(frame["shape"][:2]) - 1) / 2.0 * spacing[:2]
    return [centre[0] - half[0] - spacing[0] / 2, centre[0] + half[0] + spacing[0] / 2,
            centre[1] - half[1] - spacing[1] / 2, centre[1] + half[1] + spacing[1] / 2]
