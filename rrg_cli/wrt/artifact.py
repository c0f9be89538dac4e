"""The Ω artifact of one (object, WRT, grid, hand, sensor model): paired write/read (stage "omega")."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.object_config import GridSpec
from ..store import names
from ..store.h5 import open_artifact, read_json_attr, write_array, write_artifact, write_json_attr
from .clusters import ClusterSet
from .omega import OmegaTable

STAGE = "omega"

_TABLE_ARRAYS = ("cells", "stop_pose", "stop_chord", "contact_point", "sensor", "contact_pos",
                 "contact_nrm", "reported_pos", "reported_nrm", "finger_angle")
_CLUSTER_ARRAYS = ("initial", "labels", "canonical", "loglik", "level_mass", "entropy", "std")


@dataclass(frozen=True)
class OmegaArtifact:
    table: OmegaTable
    clusters: ClusterSet
    path: Path
    key: str


@dataclass(frozen=True)
class SkippedWRT:
    """A WRT left out of planning, as its (group-less) Ω artifact records it."""

    wrt: str
    kind: str
    reason: str
    cells: int
    path: Path
    key: str


def write_skipped(path: Path, key: str, wrt: str, kind: str, reason: str, cells: int, config: dict) -> None:
    with write_artifact(path, STAGE, key, config) as f:
        f.attrs[names.OMEGA_SKIPPED] = reason
        f.attrs[names.OMEGA_WRT] = wrt
        f.attrs[names.OMEGA_KIND] = kind
        f.attrs[names.OMEGA_CELLS] = int(cells)


def write_omega(path: Path, key: str, table: OmegaTable, clusters: ClusterSet, config: dict) -> None:
    with write_artifact(path, STAGE, key, config) as f:
        g = f.create_group(names.OMEGA_TABLE)
        g.attrs[names.OMEGA_WRT] = table.wrt
        g.attrs[names.OMEGA_KIND] = table.kind
        g.attrs[names.OMEGA_E0] = np.asarray(table.e0, float)
        write_json_attr(g, names.OMEGA_GRID, table.grid.model_dump(mode="json"))
        for a in _TABLE_ARRAYS:
            write_array(g, a, getattr(table, a))
        c = f.create_group(names.OMEGA_CLUSTERS)
        c.attrs[names.CLUSTERS_INITIAL] = clusters.clusters_initial
        c.attrs[names.CLUSTERS_PRUNED] = clusters.clusters_pruned
        c.attrs[names.CLUSTERS_FINAL] = clusters.clusters_final
        for a in _CLUSTER_ARRAYS:
            write_array(c, a, getattr(clusters, a))


def read_omega(path: Path, key: str) -> OmegaArtifact | SkippedWRT | None:
    """The artifact at ``path`` if it is complete and made from ``key`` (a skipped WRT's record
    is one too); else None (a miss)."""
    f = open_artifact(path, STAGE, key)
    if f is None:
        return None
    try:
        with f:
            if names.OMEGA_SKIPPED in f.attrs:
                return SkippedWRT(wrt=str(f.attrs[names.OMEGA_WRT]), kind=str(f.attrs[names.OMEGA_KIND]),
                                  reason=str(f.attrs[names.OMEGA_SKIPPED]), cells=int(f.attrs[names.OMEGA_CELLS]),
                                  path=Path(path), key=key)
            g, c = f[names.OMEGA_TABLE], f[names.OMEGA_CLUSTERS]
            table = OmegaTable(
                wrt=str(g.attrs[names.OMEGA_WRT]),
                kind=str(g.attrs[names.OMEGA_KIND]),
                e0=np.asarray(g.attrs[names.OMEGA_E0]),
                grid=GridSpec.model_validate(read_json_attr(g, names.OMEGA_GRID)),
                **{a: g[a][()] for a in _TABLE_ARRAYS},
            )
            clusters = ClusterSet(
                clusters_initial=int(c.attrs[names.CLUSTERS_INITIAL]),
                clusters_pruned=int(c.attrs[names.CLUSTERS_PRUNED]),
                **{a: c[a][()] for a in _CLUSTER_ARRAYS},
            )
    except (KeyError, ValueError, OSError) as exc:
        import warnings

        from ..store.h5 import CacheMissWarning

        warnings.warn(f"{path}: cache file not usable ({exc}); recomputing it.", CacheMissWarning, stacklevel=2)
        return None
    return OmegaArtifact(table=table, clusters=clusters, path=Path(path), key=key)
