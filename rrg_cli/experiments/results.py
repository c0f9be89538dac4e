"""The results store: one Parquet file per trial, named by the trial's key.

Why Parquet: a record is one row with a nested column (the steps, a list of structs), which
Parquet keeps typed and compressed, and which a user reads with one line
(``pd.read_parquet("results/fig4_7")`` or ``pyarrow.dataset``). One file per trial makes the
store resumable without a lock: a trial is written to a hidden temporary file in the same
folder and moved into place with ``os.replace``, so a file is either complete or absent
(SIGKILL loses at most the trials still running), two writers of one key leave one file,
and a file that fails to read is a warned miss that reruns. ``_experiment.json`` beside the
records names the experiment and the keys of its current trials; records of older versions
of the config stay on disk and are left out of its reports.
"""

from __future__ import annotations

import json
import os
import secrets
import time
import warnings
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from ..core.errors import RrgError
from ..store.keys import SCHEMA_VERSIONS

RECORD_SCHEMA = SCHEMA_VERSIONS["trial"]
MANIFEST = "_experiment.json"  # "_": pyarrow.dataset and pandas skip it when reading the folder
_f64, _i32, _str = pa.float64(), pa.int32(), pa.string()
_vec = pa.list_(_f64)

STEP = pa.struct([
    ("index", _i32), ("wrt", _str), ("kind", _str), ("e", _vec), ("contacts", _i32), ("sensors", pa.list_(_str)),
    ("entropy", _f64), ("mean", _vec), ("cov", pa.list_(_vec)), ("p_goal", _f64),
    ("plan_seconds", _f64), ("execute_seconds", _f64), ("update_seconds", _f64), ("feasibility_seconds", _f64),
    ("zero_likelihood", pa.bool_()), ("values", pa.map_(_str, _f64)),
    ("risk", _f64), ("resolution", _str),  # R_τ at e; the grid the belief is on after the step
    ("p_grasp", _f64),  # a goal grasp's P(G) judged by its readings (what declares it); null otherwise
    # diagnostics read through the loop's observer (the belief after the step's update)
    ("true_pose", _vec), ("mls", _vec), ("p_goal_truth", _f64), ("p_box", _f64),
])

SCHEMA = pa.schema([
    ("key", _str), ("schema", _i32), ("experiment", _str), ("object", _str), ("strategy", _str),
    ("uncertainty", _str), ("horizon", _i32), ("leaf", _str), ("delta", _f64), ("backend", _str),
    ("seed", pa.int64()), ("threads", _i32), ("status", _str), ("error", _str),
    ("success", pa.bool_()), ("declared_success", pa.bool_()), ("outcome", _str), ("actions", _i32),
    ("seconds", _f64), ("true_pose", _vec), ("final_mls", _vec), ("details", _str), ("planner", _str),
    ("host", _str), ("finished", _f64), ("transition_source", _str), ("steps", pa.list_(STEP)),
])


class ResultsMissWarning(UserWarning):
    """A record file existed but could not be read; its trial runs again."""


class ResultStore:
    """The records of one experiment folder."""

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise RrgError(f"cannot create the results folder {self.folder}: {exc.strerror}; "
                           f"pass --results with a writable folder.") from None
        self._sweep_temporaries()

    def path(self, key: str) -> Path:
        return self.folder / f"{key[:20]}.parquet"

    def write(self, record: dict) -> Path:
        """Write one record atomically (temp file in the folder, then ``os.replace``)."""
        table = pa.Table.from_pylist([record], schema=SCHEMA)
        path = self.path(record["key"])
        # a leading dot: pyarrow.dataset and pandas skip it while it is being written
        tmp = self.folder / f".{path.stem}.{os.getpid()}.{secrets.token_hex(4)}.tmp"
        try:
            with open(tmp, "xb") as fh:  # 'x': never someone else's file; mode from the umask
                pq.write_table(table, fh)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        return path

    def status(self, key: str) -> str | None:
        """'ok' or 'failed' for a readable record of ``key``; None if absent or unreadable."""
        table = self._read(self.path(key), columns=["key", "status", "schema"])
        if table is None or table.num_rows != 1:
            return None
        row = table.to_pylist()[0]
        if row["key"] != key or row["schema"] != RECORD_SCHEMA:
            return None  # 20 hex digits of the name matched but not the key: another trial's
        return row["status"]

    def records(self, keys: list[str] | None = None) -> list[dict]:
        """Readable records, of ``keys`` only if given (in that order, missing ones skipped)."""
        paths = [self.path(k) for k in keys] if keys is not None else sorted(self.folder.glob("*.parquet"))
        wanted = set(keys) if keys is not None else None
        out = []
        for p in paths:
            table = self._read(p)
            if table is None:
                continue
            row = table.to_pylist()[0]
            if wanted is None or row["key"] in wanted:
                out.append(row)
        return out

    def write_manifest(self, info: dict) -> None:
        """``_experiment.json``: the experiment, its config and the keys of its trials."""
        path = self.folder / MANIFEST
        old = read_manifest(self.folder)
        if old and old.get("config") != info.get("config"):
            raise RrgError(f"{self.folder} holds the results of {old.get('config')}; pass --results with "
                           f"another folder for {info.get('config')}.")
        tmp = self.folder / f".manifest.{os.getpid()}.{secrets.token_hex(4)}.tmp"
        with open(tmp, "x") as fh:
            json.dump({**info, "written": time.time()}, fh, indent=1)
        os.replace(tmp, path)

    def _read(self, path: Path, columns: list[str] | None = None) -> pa.Table | None:
        if not path.is_file():
            return None
        try:
            return pq.read_table(path, columns=columns, schema=SCHEMA)
        except Exception as exc:  # truncated, foreign or of an older layout: a miss, never a crash
            warnings.warn(f"{path} cannot be read ({type(exc).__name__}); its trial will run again.",
                          ResultsMissWarning, stacklevel=2)
            return None

    def _sweep_temporaries(self) -> None:
        """Remove temporary files whose writer has died (a killed run's half-written record)."""
        for tmp in self.folder.glob(".*.tmp"):
            parts = tmp.name.split(".")  # '', stem, pid, random, 'tmp'
            pid = int(parts[2]) if len(parts) == 5 and parts[2].isdigit() else None
            if pid is not None and not _alive(pid):
                tmp.unlink(missing_ok=True)


def read_manifest(folder: str | Path) -> dict | None:
    path = Path(folder) / MANIFEST
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
