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
    centre = np.asarray(result.grid["centre"], float)
    spacing = np.asarray(result.grid["spacing"], float)
    shape = result.grid["shape"]
    half = (np.asarray(shape[:2]) - 1) / 2.0 * spacing[:2]
    extent = [centre[0] - half[0] - spacing[0] / 2, centre[0] + half[0] + spacing[0] / 2,
              centre[1] - half[1] - spacing[1] / 2, centre[1] + half[1] + spacing[1] / 2]
    paths = []
    for step in result.steps:
        if step.belief_xy is None:
            continue
        fig, ax = plt.subplots(figsize=(4.2, 4.0), dpi=90)
        img = np.asarray(step.belief_xy).T
        # √p: a linear scale shows only the peak, the spread the next action must cover vanishes
        ax.imshow(np.sqrt(img / max(img.max(), 1e-300)), origin="lower", extent=extent, cmap="hot",
                  interpolation="nearest")
        mean = np.asarray(step.mean)
        ax.plot(*result.true_pose[:2], "c+", ms=12, mew=2, label="true pose")
        ax.plot(*mean[:2], "bx", ms=8, mew=2, label="belief mean")
        e = np.asarray(step.e)
        ax.add_patch(Rectangle((e[0] - goal.x_tol, e[1] - goal.y_tol), 2 * goal.x_tol, 2 * goal.y_tol,
                               fill=False, ec="lime", lw=1.5, label="goal region at e"))
        ax.set_title(f"{result.object} step {step.index}: {step.wrt}\n"
                     f"belief after it (√p, summed over θ)  P(G)={step.p_goal:.2f}",
                     fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(fontsize=6, loc="upper right")
        fig.tight_layout()
        path = out_dir / f"step{step.index:02d}.png"
        fig.savefig(path)
        plt.close(fig)
        paths.append(path)
    return paths
