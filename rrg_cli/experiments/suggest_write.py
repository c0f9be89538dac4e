"""Writing what ``rrg wrts suggest`` found into the object's YAML (``--write``), through the
text edit of :mod:`rrg_cli.core.wrt_yaml` (the user's comments and order stay, the old file is
kept as ``object.yaml.bak``, nothing half-written is ever left)."""

from __future__ import annotations

from ..core.errors import InfeasibleError
from ..core.object_config import ObjectConfig
from .suggest import MIN_FEASIBLE, Suggestion, SuggestReport


def _comment(s: Suggestion) -> str:
    x, y, t = s.axis_info
    head = (f"Suggested by 'rrg wrts suggest' (score {s.score:.2f}: expected information x {x:.2f}, y {y:.2f}, "
            f"theta {t:.2f} nats at e0 x {s.feasible_fraction:.0%} feasible over the 95 % region):")
    return f"{head}\n{s.comment}."


def write_suggestions(cfg: ObjectConfig, report: SuggestReport, replace_info: bool = False) -> None:
    """Append the report's WRTs to ``cfg``'s YAML (a suggested goal replaces the goal WRT and
    the goal's contacts); with ``replace_info`` drop the info and sweep WRTs first. Sets
    ``report.written`` and ``report.replaced``; the old file stays as ``object.yaml.bak``."""
    from ..core.configio import load_model
    from ..core.wrt_yaml import edit_wrts, goal_contacts_lines, write_object_yaml

    path = cfg.path
    if replace_info and not any(s.wrt.kind == "info" for s in report.suggested):
        raise InfeasibleError(f"{path}: no info WRT passed the checks ({report.kept} of {report.candidates} grasps "
                              f"did, none feasible over {MIN_FEASIBLE:.0%} of the region), so --replace-info would "
                              f"leave none; the file is unchanged: keep the hand-written ones (drop --replace-info).")
    remove = {w.name for w in cfg.wrts if w.kind in ("info", "sweep")} if replace_info else set()
    dump = lambda w: w.model_dump(mode="json", exclude_none=True)  # noqa: E731
    add = [(dump(s.wrt), _comment(s)) for s in report.suggested if s.wrt.kind != "goal"]
    goals = [s for s in report.suggested if s.wrt.kind == "goal"]
    replace = {cfg.goal_wrt.name: (dump(goals[0].wrt), _comment(goals[0]))} if goals else {}
    text = edit_wrts(path.read_text(encoding="utf-8"), str(path), add, remove, replace)
    if goals:
        text = goal_contacts_lines(text, goals[0].contacts, "Contacts of the suggested goal grasp at the nominal "
                                                            "pose ('rrg wrts suggest')")
    write_object_yaml(path, text, lambda tmp: load_model(tmp, ObjectConfig, folder=str(path.parent.resolve())))
    report.written, report.replaced = str(path), sorted(remove)
