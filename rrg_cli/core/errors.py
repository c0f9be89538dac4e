"""User-facing errors: one clear sentence naming the file/field and the fix.

The CLI prints ``str(error)`` and exits with ``error.exit_code``; a traceback only with ``--debug``.
"""

from __future__ import annotations


class RrgError(Exception):
    """An error caused by the user's input or environment, with a one-sentence message.

    The message is kept on one line: characters that are not printable (a newline in a YAML
    key, a tab in a file name) appear escaped, as in a Python string literal.
    """

    exit_code = 2

    def __init__(self, message: str = "", *args):
        text = str(message)
        if not text.isprintable():
            text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
        super().__init__(text, *args)


class ConfigError(RrgError):
    """A YAML file is missing, malformed or fails validation."""


class MeshError(RrgError):
    """A mesh file is missing, unreadable or unusable."""


class CacheError(RrgError):
    """A cache artifact cannot be written (a corrupt one is a miss, never this)."""


class InfeasibleError(RrgError):
    """No trajectory can be executed at the requested pose."""


class ModelError(RrgError):
    """A model file (e.g. ``.pomdp``) is malformed."""


class DriverError(RrgError):
    """A robot driver cannot be reached, refuses rrg, breaks the wire protocol or fails mid-trial."""
