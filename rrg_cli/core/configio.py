"""Loading YAML into validated models, with errors that name the file, the field and the fix."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated, TypeVar

import yaml
from pydantic import BaseModel, ConfigDict, StringConstraints, ValidationError

from .errors import ConfigError

M = TypeVar("M", bound=BaseModel)


class Strict(BaseModel):
    """Base for config models: unknown keys are errors (a typo must not pass silently), and
    every float, however nested, must be finite (a NaN mass or waypoint would flow silently
    into the physics and into Ω)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


# A name that becomes part of a file name (artifacts, run folders): no separators, no '..'.
SafeName = Annotated[str, StringConstraints(pattern=r"^[A-Za-z0-9_-]+$", max_length=100)]


def project_root() -> Path:
    """The folder holding ``configs/`` and ``objects/`` (override with ``RRG_ROOT``)."""
    env = os.environ.get("RRG_ROOT")
    if env:
        return Path(env)
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / "configs").is_dir() and (parent / "objects").is_dir():
            return parent
    return Path.cwd()


def read_yaml(path: Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: file not found; check the path or create it.")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: byte {exc.start} is not UTF-8 text; save the file as UTF-8 YAML.") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot be read ({exc.strerror}); check the file's permissions.") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "invalid YAML"
        raise ConfigError(f"{path}:{where}: {problem}; fix the YAML syntax there.") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level; write 'key: value' pairs.")
    return data


def _short(value, limit: int = 40) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def describe_validation_error(path: Path, exc: ValidationError) -> str:
    """One sentence for the first validation problem (the rest follow in brackets)."""
    errors = exc.errors()
    first = errors[0]
    # a union's members appear in the location as tags ("literal['a','b']", "tuple[float, ...]"):
    # the user wrote the field, not the member
    field = ".".join(str(p) for p in first["loc"] if not (isinstance(p, str) and "[" in p)) or "(top level)"
    msg = first["msg"]
    if first["type"] == "extra_forbidden":
        fix = "remove it or correct its spelling"
        msg = "unknown field"
    elif first["type"] == "missing":
        fix = "add it"
        msg = "required field is missing"
    elif first["type"] == "string_pattern_mismatch":
        fix = "use only letters, digits, '_' and '-' (it becomes part of file names)"
        msg = f"{_short(first['input'])} is not a plain name"
    elif first["type"] == "finite_number":
        fix = "give a finite number"
        msg = f"{_short(first['input'])} is not a finite number"
    else:
        fix = "correct its value"
    more = f" (and {len(errors) - 1} more problem(s))" if len(errors) > 1 else ""
    return f"{path}: field '{field}': {msg}; {fix}{more}."


def load_model(file: Path, model: type[M], **extra) -> M:
    """Read YAML at ``file`` into ``model``; ``extra`` keys are merged in before validation."""
    data = read_yaml(file)
    data.update(extra)
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(describe_validation_error(Path(file), exc)) from None
