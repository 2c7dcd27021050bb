"""Atomic file writing: a reader never sees a half-written output file."""

from __future__ import annotations

import os
import tempfile
import tomllib
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from auvtrack.errors import ConfigError


def atomic_write(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp_path)`` on a temporary file beside ``path``, then rename it into place.

    If ``write`` raises, the temporary file is removed and ``path`` is left as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp_path, 0o666 & ~umask)  # mkstemp creates 0600; outputs should be readable like any file
    try:
        write(tmp_path)
        os.replace(tmp_path, path)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically."""
    return atomic_write(path, lambda p: p.write_text(text))


def read_toml_file(path: str | Path, field: str) -> dict[str, Any]:
    """The data of a TOML file; a missing, non-text or malformed file is a :class:`ConfigError` on ``field``."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(field, str(path), "file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(field, str(path), f"not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise ConfigError(field, str(path), "not a text file") from None


def locate_data_file(
    source: str | Path, field: str, packaged: Callable[[str], Path | None], shipped: Callable[[], Iterable[str]]
) -> Path:
    """``source`` if it is a file, else the shipped file of that name (``packaged(name)``), else ConfigError."""
    path = Path(source)
    if path.is_file():
        return path
    found = packaged(str(source))
    if found is None:
        raise ConfigError(field, str(source), f"no such file or shipped {field} (shipped: {', '.join(shipped())})")
    return found
