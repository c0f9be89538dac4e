"""``rrg wrts suggest``: info WRTs from near-parallel face pairs, a sweep, and optionally a goal
grasp the user names (§3.10.4, App. B.1.1), judged with the checks of ``rrg check``.

1. Antipodal pairs on the mesh (:mod:`..geometry.face_pairs`) that the open BarrettHand can
   close across (:func:`..geometry.grasp_frame.max_width`) and whose closing axis is within
   :data:`MAX_TILT` of horizontal (fingers under an object cannot be placed), merged into
   sites; the :data:`MAX_SITES` best supported, spread over the face pairs.
2. Per site, approaches from above, at 45° and from the sides, with F3 on either face
   (:mod:`..wrt.grasp_wrts`). A candidate is kept when its start is clear of the object over
   the preset's whole 95 % region and the arm can run it at the nominal pose (F_τ(e₀),
   App. B.2; the start is raised until both hold), and the fingers land on the two faces in
   the noise-free simulation at the nominal pose.
3. Up to :data:`MAX_SCORED` kept candidates (spread over the face pairs): the fraction of the
   region where F_τ holds (``rrg check``'s samples) and the H = 1 expected information
   (:mod:`..wrt.information`) on a coarse grid, per axis: log(prior σ / expected posterior σ)
   along x, y and θ, summed over the preset's belief and one a fifth as wide
   (:data:`INFO_LEVELS`). Its score is the sum over the axes × the feasible fraction: what it
   is expected to tell the planner, nothing where the arm cannot run it.
4. Up to ``count`` of those feasible over at least :data:`MIN_FEASIBLE` of the region, picked
   greedily (:func:`choose`), each from a face pair not used yet while one is left: each adds
   the most to Σ_axes √(information of the set along the axis), counting the WRTs the object
   keeps and the sweep, so a grasp that tells θ, which the goal and the sweep seldom do, beats
   one more grasp telling y; no near-duplicates of each other or of the kept WRTs (its goal).

The sweep goes along ±y across the region and the object (§3.10.4: "sweeps horizontally across
the entire workspace"), palm pitched 45° down as in the shipped sweeps, at the first palm height
of :data:`SWEEP_HEIGHTS` that touches the object at the nominal pose and that the arm can run
(shorter spans when it cannot reach the whole width); the better scoring of the two directions.
The goal grasp (only when asked) closes across the narrowest chord through the named point.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import ConfigError, InfeasibleError
from ..core.object_config import GridSpec, ObjectConfig, RequiredContact, WRTConfig
from ..core.planner_config import load_planner
from ..core.pose import rpy_matrix
from ..geometry import face_pairs as fp
from ..geometry.grasp_frame import approach_directions, max_width
from ..geometry.hand import hand_points
from ..robot.feasibility import feasible
from ..robot.wam import Robot
from ..wrt import grasp_wrts as gw
from ..wrt import sufficiency
from ..wrt.information import expected_information, score_grid
from ..wrt.precompute import object_model
from .check import (CHI2_3_95, feasible_fraction, nominal_contacts, nominal_goal_outcome, region, start_clearance,
                    sufficiency_cells)

SAMPLES = 2000  # surface points cast for antipodal partners
MIN_WIDTH = 0.005  # m: thinner walls are not grasped across (a bowl's rim, a ring handle are)
MAX_TILT = np.radians(30.0)  # the closing axis within this of horizontal
SITE_RADIUS = 0.03  # m: pairs this close (same axis) are one site
MAX_SITES = 12
APPROACH_ANGLES = (0.0, np.pi / 4, -np.pi / 4, np.pi / 2, -np.pi / 2)  # 0: from above (grasp_frame)
YAWS = (0.0, np.pi / 4, -np.pi / 4)  # the hand turned about the approach from closing straight across
# σ of the beliefs a grasp's information is judged from, as fractions of the preset's: the start
# and one a fifth as wide (the clustering's second pruning level, §3.8.4), where a grasp that
# spreads its contacts along the object tells θ once x and y are roughly known
INFO_LEVELS = (1.0, 0.2)
MAX_SCORED = 24  # kept grasps whose information is evaluated, spread over the face pairs
START_HEIGHTS = (0.08, 0.12, 0.16, 0.2, 0.25, 0.3)  # m above the move-in point, lowest clear one
MOVES = (None, 0.06, 0.03)  # m of the last move in, tried in turn (None: from the tips 2 cm short)
START_MARGIN = 0.02  # m the open hand at the start keeps from the object anywhere in the region
MIN_FEASIBLE = 0.25  # an info grasp the arm can run over less of the 95 % region is not suggested
DUPLICATE_DISTANCE = 0.03  # m between grasp palms, and
DUPLICATE_ANGLE = np.radians(30.0)  # between approaches, below which two grasps are one
SWEEP_HEIGHTS = (0.06, 0.04, 0.08, 0.1, 0.03)  # m, tried in order
SWEEP_MARGIN = 0.05  # m the sweep runs past the region and the object on each side
SWEEP_HALF_SPANS = (0.2, 0.16)  # m, shorter sweeps tried when the arm cannot reach the whole width


@dataclass
class Suggestion:
    """One suggested WRT with what it was judged on."""

    wrt: WRTConfig
    comment: str
    faces: list[dict] = field(default_factory=list)  # [{"label", "normal"}] for face-pair grasps
    width: float | None = None
    gain: float = 0.0  # nats, H = 1 expected entropy reduction at e₀
    std: list[float] = field(default_factory=list)  # expected posterior σ x, y (m), θ (1 cm ≡ 0.1 rad)
    axis_info: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # log(prior σ / expected σ), nats
    feasible_fraction: float = 0.0
    added: float = 0.0  # what it added to the set's value when picked (:func:`choose`)
    start_clearance: float = 0.0
    contacts: list[dict] = field(default_factory=list)  # the goal only: its required contacts

    @property
    def weighted(self) -> np.ndarray:
        """Per-axis information × feasible fraction: what it tells over the region, nothing
        where the arm cannot run it. -> (3,)"""
        return np.asarray(self.axis_info, float) * self.feasible_fraction

    @property
    def score(self) -> float:
        return float(self.weighted.sum())


@dataclass
class SuggestReport:
    object: str
    uncertainty: str
    pairs: int  # sampled antipodal pairs the hand can span
    sites: int
    candidates: int  # grasps built
    kept: int  # that passed start, landing and F_τ(e₀)
    suggested: list[Suggestion]
    dimensions: list[sufficiency.DimensionVerdict]  # §3.10.4 of the goal + the suggested WRTs
    seconds: float = 0.0
    written: str | None = None
    replaced: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class GoalRequest:
    """A goal grasp to build: the grasp centre and approach direction, object frame."""

    point: tuple[float, float, float]
    approach: tuple[float, float, float]


class _Judge:
    """What every candidate is checked with: the object model, the arm, the region, the grid."""

    def __init__(self, cfg: ObjectConfig, level: str, robot: Robot | None):
        self.cfg, self.level = cfg, level
        self.model = object_model(cfg)
        self.robot = robot or Robot.load()
        self.region = region(cfg, level)
        self.cells = self.region.cells[self.region.inside]
        self.e0 = np.asarray(cfg.resting_pose, float)
        verts = np.asarray(self.model.scene.mesh.vertices, float)
        self.top = float(verts[:, 2].max())
        # how far from the origin any part of the object can come over the region's cells
        self.reach = float(np.linalg.norm(verts[:, :2], axis=1).max() + np.linalg.norm(self.cells[:, :2], axis=1).max())
        preset = cfg.preset(level)
        self.sigma = preset.sigma
        self.grid = score_grid(preset.grid)
        # the beliefs the information is judged from: the preset's, and narrower ones on grids
        # of the same shape scaled alike
        self.levels = [(tuple(s * f for s in preset.sigma),
                        GridSpec(shape=self.grid.shape, spacing=tuple(d * f for d in self.grid.spacing)))
                       for f in INFO_LEVELS]
        self.clustering = load_planner().clustering

    def started(self, name: str, kind: str, poses: np.ndarray, open_angle: float, close: bool = True):
        """The WRT with the lowest start of START_HEIGHTS that is clear of the object over the
        region (App. B.1.1) and that the arm can run at e₀, or None. -> (WRT, clearance m)."""
        for h in START_HEIGHTS:
            wrt = gw.wrt_from_poses(name, kind, gw.with_start(poses, h), open_angle, close)
            if not self.runnable(wrt):
                continue
            clear = self.clear_bound(wrt)
            if clear < START_MARGIN:  # the bound is not enough: the exact clearance
                clear = start_clearance(self.model, wrt, self.cells)
            if clear >= START_MARGIN:
                return wrt, clear
        return None

    def clear_bound(self, wrt: WRTConfig) -> float:
        """A lower bound (m) on the open hand's distance from the object at the WRT's start,
        wherever the object is in the region: each hand point is above the object's top, or
        farther out than its widest reach plus the region's largest shift."""
        pts = hand_points(self.model.hand, wrt.spread, np.full(self.model.hand.n_fingers, wrt.open_angle))
        W = gw.waypoint_matrix(wrt.waypoints[0])
        pts = pts @ W[:3, :3].T + W[:3, 3]
        above = pts[:, 2] - self.top
        out = np.linalg.norm(pts[:, :2], axis=1) - self.reach
        return float(np.maximum(above, out).min())

    def runnable(self, wrt: WRTConfig) -> bool:
        """F_τ(e₀): the arm can run the WRT at the resting pose (App. B.2)."""
        return bool(feasible(self.robot, wrt, self.e0).ok)

    def score(self, s: Suggestion) -> Suggestion:
        """``s`` with its feasible fraction over the region and its H = 1 information: the
        entropy reduction and posterior σ from the preset's belief, and per axis the sum over
        INFO_LEVELS of log(prior σ / expected posterior σ)."""
        s.feasible_fraction = feasible_fraction(self.robot, s.wrt, self.region.estimates)
        s.start_clearance = start_clearance(self.model, s.wrt, self.cells)  # exact, not the bound
        axis = np.zeros(3)
        for k, (sigma, grid) in enumerate(self.levels):
            info = expected_information(self.model, s.wrt, sigma, grid, self.clustering)
            axis += np.maximum(np.log(info.prior_std / np.maximum(info.std, 1e-9)), 0.0)
            if k == 0:
                s.gain, s.std = info.gain, [float(v) for v in info.std]
        s.axis_info = [float(v) for v in axis]
        return s


def spanned_pairs(judge: _Judge, seed: int) -> fp.FacePairs:
    """The sampled antipodal pairs the open hand can span, closing axis near horizontal."""
    mesh = judge.model.scene.mesh
    pts, tri = fp.sample_surface(mesh, SAMPLES, np.random.default_rng(seed))
    pairs = fp.antipodal_pairs(judge.model.scene, pts, tri, MIN_WIDTH, max_width(judge.model.hand))
    return fp.keep(pairs, np.abs(pairs.normal[:, 2]) <= np.sin(MAX_TILT))


def round_robin(items: list, group, limit: int) -> list:
    """Up to ``limit`` of ``items``, taken in turn from each ``group(item)`` (in list order)."""
    groups: dict = {}
    for s in items:
        groups.setdefault(group(s), []).append(s)
    out, depth = [], 0
    while len(out) < limit and any(len(g) > depth for g in groups.values()):
        out += [g[depth] for g in groups.values() if len(g) > depth][: limit - len(out)]
        depth += 1
    return out


def spread_sites(sites: list[fp.GraspSite], limit: int) -> list[fp.GraspSite]:
    """Up to ``limit`` sites taken in turn from each face pair (best supported first)."""
    return round_robin(sites, lambda s: (s.face_a, s.face_b), limit)


def _face(mesh, label: int) -> dict:
    return {"label": int(label), "normal": [round(float(v), 3) for v in fp.face_normal(mesh, label)]}


def info_candidates(judge: _Judge, sites: list[fp.GraspSite]) -> tuple[list[Suggestion], int]:
    """Every grasp of the sites that passes start, landing and F_τ(e₀). -> (kept, built)."""
    scene, hand, mesh = judge.model.scene, judge.model.hand, judge.model.scene.mesh
    kept, built = [], 0
    for site in sites:
        for a, yaw, sign in ((a, yaw, sign) for a in approach_directions(site.axis, APPROACH_ANGLES)
                             for yaw in YAWS for sign in (1.0, -1.0)):
            g = gw.site_grasp(scene, hand, site, a, sign, yaw)
            if g is None:
                continue
            built += 1
            for move in MOVES:
                poses, op = gw.site_grasp(scene, hand, site, a, sign, yaw, move) if move else g
                started = judge.started("candidate", "info", poses, op.open_angle)
                if started is not None:
                    break
            if started is None or any(same_grasp(started[0], k.wrt) for k in kept):
                continue
            wrt, clear = started
            if not gw.lands_on_faces(gw.nominal_table(scene, hand, wrt), sign * site.axis):
                continue
            where = "from above" if abs(a[2]) > 0.9 else ("from the side" if abs(a[2]) < 0.1 else "at 45° down")
            turn = f", turned {np.degrees(yaw):+.0f}° about it" if yaw else ""
            comment = (f"across faces {site.face_a} and {site.face_b} ({site.width * 100:.1f} cm apart, closing "
                       f"axis {np.round(site.axis, 2).tolist()}), approach {where} "
                       f"{np.round(a, 2).tolist()}{turn}, F3 on face {site.face_a if sign > 0 else site.face_b}")
            kept.append(Suggestion(wrt, comment, faces=[_face(mesh, site.face_a), _face(mesh, site.face_b)],
                                   width=site.width, start_clearance=clear))
    return kept, built


def to_score(kept: list[Suggestion], limit: int) -> list[Suggestion]:
    """Up to ``limit`` of the kept grasps, taken in turn from each face pair (in build order)."""
    return round_robin(kept, lambda s: tuple(sorted(f["label"] for f in s.faces)), limit)


def _approach(wrt: WRTConfig) -> np.ndarray:
    """Unit direction of a WRT's last move. -> (3,)"""
    d = np.asarray(wrt.waypoints[-1].xyz) - np.asarray(wrt.waypoints[-2].xyz)
    return d / max(np.linalg.norm(d), 1e-9)


def _closing(wrt: WRTConfig) -> np.ndarray:
    """The palm's +y (towards F3) at a WRT's last waypoint. -> (3,)"""
    return rpy_matrix(wrt.waypoints[-1].rpy)[:, 1]


def same_grasp(a: WRTConfig, b: WRTConfig) -> bool:
    """Do two WRTs end within DUPLICATE_DISTANCE of each other, moving and closing (either way
    along the line: F3 and F1/F2 swapped) within DUPLICATE_ANGLE?"""
    gap = np.linalg.norm(np.asarray(a.waypoints[-1].xyz) - np.asarray(b.waypoints[-1].xyz))
    cos = np.cos(DUPLICATE_ANGLE)
    return bool(gap < DUPLICATE_DISTANCE and float(_approach(a) @ _approach(b)) > cos
                and abs(float(_closing(a) @ _closing(b))) > cos)


def set_value(info: np.ndarray) -> float:
    """Σ over x, y, θ of √(information along it) (nats, (3,)): diminishing returns per axis, so
    that a grasp telling what the set says little about (often θ) outweighs one more about y."""
    return float(np.sqrt(np.maximum(np.asarray(info, float), 0.0)).sum())


def choose(scored: list[Suggestion], count: int, keep: list[WRTConfig] = (), base=(0.0, 0.0, 0.0)) -> list[Suggestion]:
    """Up to ``count`` grasps picked one at a time, each adding the most :func:`set_value` to the
    per-axis information of those picked before and of ``base`` (the WRTs the object keeps and
    the sweep), from a face pair not yet used while there is one (different surfaces: a model
    error on one does not mislead them all); only grasps feasible over MIN_FEASIBLE of the
    region, none repeating (:func:`same_grasp`) one picked or one of ``keep`` (its goal: a copy
    of it adds little). Sets each pick's ``added``; -> the picks in order."""
    usable = [s for s in scored if s.score > 0 and s.feasible_fraction >= MIN_FEASIBLE]
    out: list[Suggestion] = []
    acc = np.asarray(base, float).copy()

    def pair(s):
        return tuple(sorted(f["label"] for f in s.faces))

    while len(out) < count:
        best = None
        for fresh in (True, False):
            added = 1e-9
            for s in usable:
                if s in out or (fresh and pair(s) in {pair(o) for o in out}) or any(
                        same_grasp(s.wrt, o) for o in [*keep, *(o.wrt for o in out)]):
                    continue
                gain = set_value(acc + s.weighted) - set_value(acc)
                if gain > added:
                    best, added = s, gain
            if best is not None:
                break
        if best is None:
            break
        best.added = added
        out.append(best)
        acc += best.weighted
    return out


def sweep_suggestion(judge: _Judge, name: str) -> Suggestion | None:
    """The best-scoring sweep along ±y at the lowest SWEEP_HEIGHTS that touches the object at
    the nominal pose and that the arm can run there."""
    mesh = judge.model.scene.mesh
    lo, hi = mesh.bounds
    wide = float(np.sqrt(CHI2_3_95) * judge.sigma[1] + max(abs(lo[1]), abs(hi[1])) + SWEEP_MARGIN)
    best = None
    for direction in (-1.0, 1.0):
        found = None
        # the whole region and the object, or as much of it as the arm reaches; through the
        # object's origin (what it turns about) or else the middle of its extent along x
        spans = sorted({round(min(wide, h), 3) for h in (wide, *SWEEP_HALF_SPANS)}, reverse=True)
        for half, x in ((half, x) for half in spans for x in (0.0, round(float(0.5 * (lo[0] + hi[0])), 3))):
            if found:
                break
            for h in SWEEP_HEIGHTS:  # of the palm centre: the pitched hand reaches 4 cm lower
                started = judge.started(name, "sweep", gw.sweep_poses(h, half, x, direction), 1.5, close=False)
                if started is None:
                    continue
                wrt, clear = started
                table = gw.nominal_table(judge.model.scene, judge.model.hand, wrt)
                if (np.asarray(table.sensor[0]) >= 0).any():
                    found = (wrt, clear, h, half)
                    break
        if found is None:
            continue
        wrt, clear, h, half = found
        s = judge.score(Suggestion(wrt, f"sweep along {'-' if direction < 0 else '+'}y at {h:.2f} m across "
                                        f"±{half:.2f} m (the {judge.level}-uncertainty 95 % region is "
                                        f"±{wide - SWEEP_MARGIN:.2f} m with the object), fingers closed",
                                   start_clearance=clear))
        if best is None or s.score > best.score:
            best = s
    return best


def goal_suggestion(judge: _Judge, request: GoalRequest, name: str) -> Suggestion:
    """The goal grasp around the named point; InfeasibleError naming the option if there is none."""
    scene, hand = judge.model.scene, judge.model.hand
    point = np.asarray(request.point, float)
    approach = np.asarray(request.approach, float)
    g, started = gw.point_grasp(scene, hand, point, approach), None
    for move in MOVES if g is not None else ():  # the longest move in the arm can run
        g = gw.point_grasp(scene, hand, point, approach, move) if move else g
        started = judge.started(name, "goal", g[0], g[1].open_angle)
        if started is not None:
            break
    if g is None:
        where = ",".join(f"{v:g}" for v in request.point)
        raise InfeasibleError(f"--goal-point {where}: no chord of the object through that point, perpendicular to "
                              f"the approach, fits the open hand; give the centre of the part to grasp (e.g. a point "
                              f"on a handle's axis), object frame, metres.")
    poses, op, thumb, width = g
    if started is None:
        last = gw.wrt_from_poses(name, "goal", gw.with_start(poses, START_HEIGHTS[-1]), op.open_angle)
        raise InfeasibleError(f"--goal-approach {','.join(f'{v:g}' for v in request.approach)}: no start above the "
                              f"approach is both clear of the object over the 95 % region and runnable by the arm at "
                              f"the resting pose ({feasible(judge.robot, last, judge.e0).reason}); approach from "
                              f"another direction (the arm stands at -x) or move --goal-point.")
    wrt, clear = started
    table = gw.nominal_table(scene, hand, wrt)
    held = [k for k in range(hand.n_fingers) if table.contact_point[0, 1 + k] >= 0 and table.sensor[0, 1 + k] >= 0]
    if int(table.contact_point[0, 0]) >= 0 or len(held) < 2:
        early = table.contact_point[0, 0] >= 0
        what = "meets the object before the grasp" if early else "closes fewer than two fingers on it"
        raise InfeasibleError(f"--goal-approach: coming along {list(request.approach)} the hand {what} at the nominal "
                              f"pose; approach from another direction or move --goal-point.")
    contacts = []
    for k in held:
        f = hand.config.fingers[k].name
        contacts.append(RequiredContact(
            sensors=[f"{f}_prox_pad", f"{f}_dist_pad", f"{f}_tip"],
            near=tuple(round(float(v), 3) for v in table.contact_pos[0, 1 + k]), radius=0.04,
            normal=tuple(round(float(v), 3) for v in table.contact_nrm[0, 1 + k])).model_dump(mode="json"))
    goal = judge.cfg.goal.model_copy(update={"contacts": [RequiredContact(**c) for c in contacts]})
    outcome = nominal_goal_outcome(judge.cfg, judge.model, wrt, goal)
    if not outcome.success:
        raise InfeasibleError(f"--goal-point: the grasp there ends '{outcome.outcome}' at the nominal pose in the "
                              f"geometric world; move --goal-point onto the part's centre or approach from another "
                              f"direction.")
    comment = (f"goal grasp around {list(request.point)} coming along {list(request.approach)}: closes across the "
               f"{width * 100:.1f} cm chord along {np.round(thumb, 2).tolist()}")
    return judge.score(Suggestion(wrt, comment, width=width, start_clearance=clear, contacts=contacts))


def _name(base: str, taken: set[str]) -> str:
    i = 1
    while f"{base}{i}" in taken:
        i += 1
    taken.add(f"{base}{i}")
    return f"{base}{i}"


def suggest(cfg: ObjectConfig, count: int = 3, seed: int = 0, level: str = "high", goal: GoalRequest | None = None,
            replace_info: bool = False, robot: Robot | None = None) -> SuggestReport:
    """Suggest ``count`` info WRTs, a sweep and (if ``goal``) a goal WRT for ``cfg``."""
    t0 = time.perf_counter()
    judge = _Judge(cfg, level, robot)
    goal_s = goal_suggestion(judge, goal, cfg.goal_wrt.name) if goal is not None else None  # bad input first
    pairs = spanned_pairs(judge, seed)
    if len(pairs) == 0:
        raise ConfigError(f"{cfg.path}: field 'mesh': no pair of nearly parallel faces (within "
                          f"{np.degrees(fp.PAIR_TOLERANCE):.0f}°, closing axis within {np.degrees(MAX_TILT):.0f}° of "
                          f"horizontal) lies within the open hand's {max_width(judge.model.hand) * 100:.0f} cm; write "
                          f"the info WRTs by hand (docs/objects.md) or check the mesh's units and scale.")
    sites = spread_sites(fp.grasp_sites(pairs, SITE_RADIUS), MAX_SITES)
    kept, built = info_candidates(judge, sites)
    taken = {w.name for w in cfg.wrts if not (replace_info and w.kind in ("info", "sweep"))}
    stays = [w for w in cfg.wrts if w.kind not in ("info", "sweep") or not replace_info]
    sweep = sweep_suggestion(judge, _name("sweep_s", taken))
    # what the set already tells: the WRTs that stay (the new goal for the old one) and the sweep
    base_wrts = [w for w in stays if not (goal_s is not None and w.name == cfg.goal_wrt.name)]
    base = sum((judge.score(Suggestion(w, "")).weighted for w in base_wrts), np.zeros(3))
    base = base + sum((s.weighted for s in (sweep, goal_s) if s is not None), np.zeros(3))
    chosen = choose([judge.score(s) for s in to_score(kept, MAX_SCORED)], count, stays, base)
    for s in chosen:
        s.wrt = s.wrt.model_copy(update={"name": _name("info_s", taken)})
    out = chosen + ([sweep] if sweep is not None else []) + ([goal_s] if goal_s is not None else [])
    # §3.10.4 over the set the YAML will hold: the (new or kept) goal, the WRTs that stay, the suggested
    final = [w for w in stays if not (goal_s is not None and w.name == cfg.goal_wrt.name)] + [s.wrt for s in out]
    contacts = np.concatenate([nominal_contacts(gw.nominal_table(judge.model.scene, judge.model.hand, w), 0)
                               for w in final])
    cells = sufficiency_cells(cfg, level)
    dims = sufficiency.verdicts(cfg.goal, cells, sufficiency.explained(judge.model.sdf, contacts, cells))
    return SuggestReport(cfg.name, level, len(pairs), len(sites), built, len(kept), out, dims,
                         time.perf_counter() - t0)


def report_json(report: SuggestReport) -> dict:
    """The report as one JSON-able mapping."""
    return {
        "object": report.object, "uncertainty": report.uncertainty,
        "pairs": report.pairs, "sites": report.sites, "candidates": report.candidates, "kept": report.kept,
        "suggested": [{"name": s.wrt.name, "kind": s.wrt.kind, "faces": s.faces, "width": s.width,
                       "score": s.score, "added": s.added, "information": s.gain, "axis_information": s.axis_info,
                       "posterior_std": s.std,
                       "feasible_fraction": s.feasible_fraction, "start_clearance": s.start_clearance,
                       "comment": s.comment, "wrt": s.wrt.model_dump(mode="json", exclude_none=True),
                       **({"contacts": s.contacts} if s.contacts else {})} for s in report.suggested],
        "dimensions": [vars(d) for d in report.dimensions],
        "written": report.written, "replaced": report.replaced, "seconds": report.seconds,
    }

