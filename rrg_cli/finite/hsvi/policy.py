"""The alpha-vector policy a solve returns, its files (SARSOP ``.policy`` XML, HDF5) and its
evaluation by simulation."""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...core.atomic import atomic_write
from ...core.errors import ModelError


@dataclass(frozen=True, eq=False)
class AlphaPolicy:
    """A value function max_i α_i·b with one action per vector.

    vectors: (n, S) float; actions: (n,) int; action_names: the model's action names.
    """

    vectors: np.ndarray
    actions: np.ndarray
    action_names: tuple[str, ...]

    def value(self, belief: np.ndarray) -> float:
        return float(np.max(self.vectors @ belief))

    def decide(self, belief: np.ndarray) -> tuple[int, dict]:
        """The action of the maximising vector, and ``info`` (value, vector index, name)."""
        scores = self.vectors @ belief
        i = int(np.argmax(scores))
        a = int(self.actions[i])
        return a, {"value": float(scores[i]), "alpha": i, "action_name": self.action_names[a]}


def _atomic_write(path: Path, write) -> Path:
    """:func:`atomic_write`, a folder that cannot be written being one sentence."""
    try:
        return atomic_write(path, write)
    except OSError as exc:
        raise ModelError(f"{path}: cannot be written ({exc.strerror}); choose a folder you can write to.") from None


POLICY_SUFFIXES = (".policy", ".xml", ".h5", ".hdf5")


def check_policy_path(path: Path) -> None:
    """Raise ModelError unless ``path`` names a policy file type and a folder that can be written
    (checked before a solve, so that a long solve is not lost to a typo)."""
    path = Path(path)
    if path.suffix.lower() not in POLICY_SUFFIXES:
        raise ModelError(f"{path}: unknown policy file type {path.suffix!r}; name it .policy (SARSOP XML) or .h5.")
    folder = next((p for p in path.absolute().parents if p.exists()), None)
    if folder is None or not folder.is_dir() or not os.access(folder, os.W_OK):
        raise ModelError(f"{path}: cannot be written (no writable folder {folder}); choose a folder you can write to.")


def write_policy(policy: AlphaPolicy, path: Path, model_name: str = "") -> Path:
    """Write the policy by extension: ``.policy`` (or ``.xml``) as SARSOP's XML, ``.h5``/``.hdf5``
    as HDF5 (datasets ``vectors`` (n, S), ``actions`` (n,), attribute ``action_names``)."""
    path = Path(path)
    ext = path.suffix.lower()
    if ext in (".policy", ".xml"):
        return _atomic_write(path, lambda tmp: Path(tmp).write_text(policy_xml(policy, model_name)))
    if ext in (".h5", ".hdf5"):
        import h5py

        def write(tmp):
            with h5py.File(tmp, "w") as f:
                f.create_dataset("vectors", data=policy.vectors)
                f.create_dataset("actions", data=np.asarray(policy.actions, np.int64))
                f.attrs["action_names"] = list(policy.action_names)
                f.attrs["format"] = "rrg alpha-vector policy"

        return _atomic_write(path, write)
    raise ModelError(f"{path}: unknown policy file type {path.suffix!r}; name it .policy (SARSOP XML) or .h5.")


def policy_xml(policy: AlphaPolicy, model_name: str = "") -> str:
    """SARSOP's ``.policy`` format: one ``<Vector action="a" obsValue="0">`` per alpha vector
    (dense, ``numObsValue="1"``: a flat POMDP has no fully observed part)."""
    n, S = policy.vectors.shape
    lines = ['<?xml version="1.0" encoding="ISO-8859-1"?>',
             f'<Policy version="0.1" type="value" model="{model_name}" '
             'xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="policyx.xsd">',
             f'<AlphaVector vectorLength="{S}" numObsValue="1" numVectors="{n}">']
    for a, v in zip(policy.actions, policy.vectors):
        lines.append(f'<Vector action="{int(a)}" obsValue="0">' + " ".join(repr(float(x)) for x in v) + " </Vector>")
    lines += ["</AlphaVector>", "</Policy>", ""]
    return "\n".join(lines)


def read_policy(path: Path, action_names: tuple[str, ...] | None = None) -> AlphaPolicy:
    """Read a ``.policy`` XML (SARSOP's dense ``Vector`` and sparse ``SparseVector`` elements)
    or an HDF5 policy written by :func:`write_policy`."""
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"{path}: file not found; check the path.")
    if path.suffix.lower() in (".h5", ".hdf5"):
        import h5py

        with h5py.File(path, "r") as f:
            V, act = np.asarray(f["vectors"], float), np.asarray(f["actions"], np.int64)
            names = tuple(str(x) for x in f.attrs.get("action_names", ()))
        return AlphaPolicy(V, act, action_names or names)
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ModelError(f"{path}: not a readable .policy XML ({exc}); give a SARSOP policy file.") from None
    block = root.find("AlphaVector")
    if block is None:
        raise ModelError(f"{path}: no <AlphaVector> element; give a SARSOP policy file.")
    S = int(block.get("vectorLength"))
    V, act = [], []
    for el in block:
        v = np.zeros(S)
        if el.tag == "Vector":
            v[:] = np.array(el.text.split(), float)
        elif el.tag == "SparseVector":
            for e in el.findall("Entry"):
                i, x = e.text.split()
                v[int(i)] = float(x)
        else:
            continue
        V.append(v)
        act.append(int(el.get("action")))
    A = max(act) + 1 if act else 0
    return AlphaPolicy(np.array(V).reshape(len(V), S), np.array(act, np.int64),
                       action_names or tuple(str(a) for a in range(A)))


def simulate(policy: AlphaPolicy, model, n: int, seed: int = 0, tol: float = 1e-3) -> dict:
    """The policy's discounted reward in ``n`` simulations of ``model`` from its start belief:
    mean, standard error and the 95 % interval (normal, 1.96 standard errors).

    Each run tracks the belief by Bayes' rule and acts by the policy; runs are cut at the horizon
    H where γ^H·max|R|/(1 − γ) ≤ ``tol`` (what the cut can miss). The n runs go in step together,
    their beliefs one (n, S) array. R is the expected reward R(a, s).
    """
    rng = np.random.default_rng(seed)
    g = float(model.discount)
    S, A, Z = model.shape
    rmax = float(np.abs(model.R).max()) or 1.0
    H = int(math.ceil(math.log(tol * (1 - g) / rmax) / math.log(g))) if g < 1 else 1000
    B = np.repeat(model.start[None], n, axis=0)
    s = rng.choice(S, size=n, p=model.start)
    total = np.zeros(n)
    TT = [t.T.tocsr() for t in model.Ts]
    Tc = [t.tocsr() for t in model.Ts]
    Oc = [o.tocsr() for o in model.Os]
    for t in range(H):
        act = policy.actions[(B @ policy.vectors.T).argmax(1)]
        total += g ** t * model.R[act, s]
        for a in np.unique(act):
            rows = np.flatnonzero(act == a)
            s[rows] = _draw_rows(Tc[a], s[rows], rng)
            z = _draw_rows(Oc[a], s[rows], rng)
            pred = np.asarray(TT[a] @ B[rows].T).T
            like = Oc[a][:, z].toarray().T                       # (m, S): P(z_j | s')
            post = pred * like
            mass = post.sum(1, keepdims=True)
            B[rows] = np.where(mass > 0, post / np.where(mass > 0, mass, 1.0), pred)
    mean = float(total.mean())
    se = float(total.std(ddof=1) / math.sqrt(n)) if n > 1 else float("nan")
    return {"runs": n, "seed": seed, "horizon": H, "mean": mean, "stderr": se,
            "ci95": [mean - 1.96 * se, mean + 1.96 * se]}


def _draw_rows(M, rows: np.ndarray, rng) -> np.ndarray:
    """One column drawn from each row rows[j] of the CSR matrix M (rows are distributions)."""
    out = np.empty(len(rows), np.int64)
    u = rng.random(len(rows))
    for j, r in enumerate(rows):
        lo, hi = M.indptr[r], M.indptr[r + 1]
        c = np.cumsum(M.data[lo:hi])
        k = min(int(np.searchsorted(c, u[j] * c[-1], side="right")), hi - lo - 1)
        out[j] = M.indices[lo + k]
    return out
