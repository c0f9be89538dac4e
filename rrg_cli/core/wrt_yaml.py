"""Editing the ``wrts:`` list (and the goal's ``contacts:``) of an ``object.yaml`` as text, so
that everything the user wrote — comments, order, formatting — stays as it was.

The file is split into the lines before ``wrts:``, one chunk per list item (with the comment
and blank lines just above it) and the lines after the list. Items are removed or replaced
by name and new ones appended, each with a comment. :func:`write_object_yaml` keeps the old
file as ``object.yaml.bak``, writes the new text to a temporary file beside it, checks that it
loads as an object, and only then moves it into place (``os.replace``): a failure leaves the
user's file untouched.
"""

from __future__ import annotations

import os
import re
import shutil
from dataclasses import dataclass
from pathlib import Path

from .atomic import atomic_write

import yaml

from .errors import ConfigError

_TOP_KEY = re.compile(r"^[A-Za-z_][\w-]*\s*:")


@dataclass
class WrtsBlock:
    """``head`` lines up to and with ``wrts:``, the ``items`` (each its lines, name and kind),
    the item indent, and the ``tail`` lines after the list."""

    head: list[str]
    items: list[tuple[list[str], str, str]]
    indent: str
    tail: list[str]


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(round(v, 4) + 0.0)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_fmt(x)}" for k, x in v.items()) + "}"
    return str(v)


def wrt_lines(wrt: dict, comment: str, indent: str) -> list[str]:
    """A WRT (its JSON dump) as block-style YAML list-item lines under ``indent``, after a
    comment."""
    inner = indent + "  "
    out = [f"{indent}# {line}" for line in comment.splitlines()]
    out.append(f"{indent}- name: {wrt['name']}")
    out.append(f"{inner}kind: {wrt['kind']}")
    if wrt.get("rotation") is not None:
        out.append(f"{inner}rotation: {_fmt(float(wrt['rotation']))}")
    out.append(f"{inner}waypoints:")
    out += [f"{inner}  - {{xyz: {_fmt(list(w['xyz']))}, rpy: {_fmt(list(w['rpy']))}}}" for w in wrt["waypoints"]]
    for key in ("spread", "close", "open_angle"):
        out.append(f"{inner}{key}: {_fmt(wrt[key])}")
    return [line + "\n" for line in out]


def split_wrts(text: str, where: str) -> WrtsBlock:
    """The ``wrts:`` block of an object.yaml's text; ConfigError if it is not a block-style list
    whose items match what the YAML parser reads."""
    lines = text.splitlines(keepends=True)
    start = next((i for i, l in enumerate(lines) if re.match(r"^wrts\s*:\s*(#.*)?$", l)), None)
    if start is None:
        raise ConfigError(f"{where}: field 'wrts' is not a block list ('wrts:' on a line of its own, then one "
                          f"'- name: ...' item per WRT); write it so, then run 'rrg wrts suggest --write' again.")
    end = start + 1
    while end < len(lines) and not _TOP_KEY.match(lines[end]):
        end += 1
    # column-0 comments and blank lines just above the next top-level key belong to that key
    while end > start + 1 and (not lines[end - 1].strip() or lines[end - 1].startswith("#")):
        end -= 1
    body = lines[start + 1:end]
    first = next((l for l in body if l.lstrip().startswith("- ")), None)
    indent = first[: len(first) - len(first.lstrip())] if first else "  "
    chunks, pending = [], []
    for line in body:
        if line.startswith(indent + "- ") and not line.startswith(indent + " "):
            chunks.append(pending + [line])
            pending = []
        elif chunks and line.strip() and not line.lstrip().startswith("#"):
            chunks[-1].append(line)
        else:
            pending.append(line)
    parsed = (yaml.safe_load(text) or {}).get("wrts") or []
    if len(parsed) != len(chunks) or not all(isinstance(p, dict) for p in parsed):
        raise ConfigError(f"{where}: field 'wrts' could not be edited as text (its items are not one '- name: ...' "
                          f"block each); write it in block style, then run 'rrg wrts suggest --write' again.")
    items = [(c, str(p.get("name")), str(p.get("kind"))) for c, p in zip(chunks, parsed)]
    return WrtsBlock(lines[: start + 1], items, indent, pending + lines[end:])


def goal_contacts_lines(text: str, contacts: list[dict], comment: str) -> str:
    """``text`` with the ``contacts:`` list under the top-level ``goal:`` replaced by
    ``contacts`` (JSON dumps of RequiredContact, flow style), after a comment."""
    lines = text.splitlines(keepends=True)
    g = next((i for i, l in enumerate(lines) if re.match(r"^goal\s*:", l)), None)
    if g is None:
        raise ConfigError("the object YAML has no top-level 'goal:' block to put the new goal's contacts in.")
    end = g + 1
    while end < len(lines) and not _TOP_KEY.match(lines[end]):
        end += 1
    key = next((i for i in range(g + 1, end) if re.match(r"^\s+contacts\s*:", lines[i])), None)
    ind = re.match(r"^(\s*)", lines[key]).group(1) if key is not None else "  "
    new = [f"{ind}# {comment}\n", f"{ind}contacts:\n"]
    new += [f"{ind}  - {_fmt({k: v for k, v in c.items() if v is not None})}\n" for c in contacts]
    if key is None:
        while end > g + 1 and not lines[end - 1].strip():
            end -= 1
        return "".join(lines[:end] + new + lines[end:])
    stop = key + 1
    while stop < end and (not lines[stop].strip() or lines[stop].startswith((ind + " ", ind + "- "))):
        stop += 1
    while stop > key + 1 and not lines[stop - 1].strip():
        stop -= 1
    return "".join(lines[:key] + new + lines[stop:])


def edit_wrts(text: str, where: str, add: list[tuple[dict, str]], remove: set[str] = frozenset(),
              replace: dict[str, tuple[dict, str]] | None = None) -> str:
    """The text with the WRTs named in ``remove`` dropped (their comments too), those in
    ``replace`` swapped for the given (dump, comment), and ``add`` appended at the list's end."""
    block = split_wrts(text, where)
    replace = replace or {}
    body: list[str] = []
    for lines, name, _kind in block.items:
        if name in remove:
            continue
        if name in replace:
            wrt, comment = replace[name]
            lead = [l for l in lines[:1] if not l.strip()]
            body += lead + wrt_lines(wrt, comment, block.indent)
        else:
            body += lines
    for wrt, comment in add:
        body += wrt_lines(wrt, comment, block.indent)
    return "".join(block.head + body + block.tail)


def write_object_yaml(path: Path, text: str, validate) -> Path:
    """Replace ``path`` with ``text`` atomically, once ``validate(tmp_path)`` accepts it (it raises
    otherwise); the previous file is kept as ``<name>.bak``. -> the backup's path."""
    path = Path(path)
    backup = path.with_name(path.name + ".bak")

    def write(tmp: Path) -> None:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        validate(tmp)
        shutil.copy2(path, backup)  # only once the new text is known good

    atomic_write(path, write)
    return backup
