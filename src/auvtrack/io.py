"""File I/O at the edges: atomic writing, output paths that stay inside ``--out``, safe names, reading TOML.

A reader never sees a half-written output file (:func:`atomic_write`); every writer of the CLI and of campaigns
builds its paths with :func:`output_path`, so nothing is written outside the output directory whatever a name in a
user's file says; names that become file names must pass :func:`check_file_name`.
"""

from __future__ import annotations

import logging
import os
import re
import tempfile
import tomllib
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from auvtrack.errors import ConfigError, unknown_name

log = logging.getLogger(__name__)


def _process_umask() -> int:
    # os.umask can only be read by setting it: done once, at import, before any thread of ours writes files
    mask = os.umask(0)
    os.umask(mask)
    return mask


UMASK = _process_umask()


def file_mode(directory: bool = False) -> int:
    """The permission bits an ordinary new file (or directory) gets under the process's umask (read at import).

    ``mkstemp`` and ``mkdtemp`` create 0600 / 0700 entries; an output renamed into place from one should be
    readable like any file the user makes.

    Parameters
    ----------
    directory : bool
        For a directory (0777 before the umask) rather than a file (0666).
    """
    return (0o777 if directory else 0o666) & ~UMASK


def atomic_write(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp_path)`` on a temporary file beside ``path``, then rename it into place.

    If ``write`` raises, the temporary file is removed and ``path`` is left as it was.

    Parameters
    ----------
    path : str or Path
        Destination file; its directory is created if missing.
    write : callable
        ``write(tmp_path)`` writes the content to the temporary file ``tmp_path`` (a Path).

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    os.chmod(tmp_path, file_mode())
    try:
        write(tmp_path)
        os.replace(tmp_path, path)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
    log.info("wrote %s", path)
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically.

    Parameters
    ----------
    path : str or Path
        Destination file.
    text : str
        Content.

    Returns
    -------
    Path
        ``path``.
    """
    return atomic_write(path, lambda p: p.write_text(text))


MAX_TOML_BYTES = 16 * 2**20  # a scenario, library or campaign file is a few kB; anything this large is a mistake


def read_toml_file(path: str | Path, field: str) -> dict[str, Any]:
    """The data of a TOML file; a missing, non-text or malformed file is a :class:`ConfigError` on ``field``.

    Parameters
    ----------
    path : str or Path
        The TOML file.
    field : str
        Config field named in the error.

    Returns
    -------
    dict
        The parsed tables and values.
    """
    path = Path(path)
    try:
        with path.open("rb") as f:  # bounded: a device or a huge file is refused, not read into memory
            raw = f.read(MAX_TOML_BYTES + 1)
        if len(raw) > MAX_TOML_BYTES:
            raise ConfigError(field, str(path), f"larger than {MAX_TOML_BYTES // 2**20} MiB: not a scenario file")
        return tomllib.loads(raw.decode("utf-8"))
    except FileNotFoundError:
        raise ConfigError(field, str(path), "file not found") from None
    except IsADirectoryError:
        raise ConfigError(field, str(path), "is a directory, not a file") from None
    except OSError as exc:  # permission denied, an I/O error of the device: name the field and the file
        raise ConfigError(field, str(path), f"cannot be read: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(field, str(path), f"not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise ConfigError(field, str(path), "not a text file") from None
    except RecursionError:  # tomllib recurses once per nesting level: thousands of levels exhaust the stack
        raise ConfigError(field, str(path), "not readable: arrays or tables are nested too deeply") from None


def locate_data_file(
    source: str | Path, field: str, packaged: Callable[[str], Path | None], shipped: Callable[[], Iterable[str]]
) -> Path:
    """``source`` if it is a file, else the shipped file of that name (``packaged(name)``), else ConfigError.

    Parameters
    ----------
    source : str or Path
        A path, or the name of a shipped file.
    field : str
        Config field named in the error (and the kind of file in its message).
    packaged : callable
        ``packaged(name)``: the shipped file of that name, or ``None``.
    shipped : callable
        ``shipped()``: the names of the shipped files, listed in the error.

    Returns
    -------
    Path
        The file to read.
    """
    path = Path(source)
    if path.is_file():
        return path
    if path.is_dir():
        raise ConfigError(field, str(source), "is a directory, not a file")
    found = packaged(str(source))
    if found is None:
        unknown = unknown_name(field, str(source), shipped(), f"shipped {field}")
        raise ConfigError(field, str(source), f"no such file, and {unknown.reason}")
    return found


# a name that becomes (part of) a file name: one plain path component, portable across file systems
_FILE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,99}")


FILE_NAME_RULE = (
    "must be a plain file name: 1-100 letters, digits, '_', '.', '+', '-', starting with a letter or digit "
    "(no '/', '..' or spaces), since it names output files"
)


def is_file_name(value: object) -> bool:
    """``value`` is a plain file-name-safe token (:data:`FILE_NAME_RULE`).

    Allowed: 1 to 100 letters, digits, ``_ . + -``, starting with a letter or digit (so no ``/``, backslash,
    ``..``, spaces, hidden or empty names).
    """
    return isinstance(value, str) and _FILE_NAME.fullmatch(value) is not None and ".." not in value


def check_file_name(value: str, field: str = "name") -> str:
    """``value`` if :func:`is_file_name`, else :class:`ConfigError` on ``field``.

    Parameters
    ----------
    value : str
        Proposed file name (one path component).
    field : str
        Config field named in the error.
    """
    if not is_file_name(value):
        raise ConfigError(field, value, FILE_NAME_RULE)
    return value


def output_path(out: str | Path, *parts: str, field: str = "--out") -> Path:
    """``out / parts...``, after checking it stays inside the output directory ``out``.

    Each part must be one path component (no ``/``, backslash, ``.`` or ``..``: a name in a user's file never makes
    directories), and symbolic links are followed, so no link inside ``out`` can send a file elsewhere either.
    Raises :class:`ConfigError` on ``field`` otherwise.

    Parameters
    ----------
    out : str or Path
        The output directory.
    *parts : str
        Path components below it, each a plain name.
    field : str
        Config field (CLI option) named in the error.

    Returns
    -------
    Path
        ``out / parts...`` (not resolved).
    """
    root = Path(out)
    target = root.joinpath(*parts)
    for part in parts:
        if "/" in part or "\\" in part or part in ("", ".", ".."):
            raise ConfigError(field, str(target), "would not be a plain file name inside the output directory")
    base = root.resolve()
    real = target.resolve()
    if real == base or not real.is_relative_to(base):
        raise ConfigError(field, str(target), f"would be written outside the output directory {str(root)!r}")
    return target


def _nearest_existing(path: Path) -> Path:
    p = path.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


NAME_MAX_DEFAULT = 255  # bytes of a file name where the file system does not say (POSIX's usual NAME_MAX)


def name_limit(directory: str | Path) -> int:
    """The longest file name [bytes] a file in ``directory`` may have.

    Its file system's, or its nearest existing parent's when it does not exist yet (:data:`NAME_MAX_DEFAULT` where
    the file system does not say).

    Parameters
    ----------
    directory : str or Path
        Where the file would be written.
    """
    here = Path(directory).absolute()
    for candidate in (here, *here.parents):
        try:
            if candidate.is_dir():
                return int(os.pathconf(candidate, "PC_NAME_MAX"))
        except (OSError, ValueError, AttributeError):  # a name too long itself, or no pathconf: keep climbing
            continue
    return NAME_MAX_DEFAULT


def _check_name_lengths(path: Path, field: str) -> None:
    """Every component of ``path`` fits the file system's name limit (checked first: ``Path.exists`` would raise)."""
    limit = name_limit(path.parent)
    for part in path.parts:
        if len(os.fsencode(part)) > limit:
            raise ConfigError(field, str(path), f"a name in the path is longer than the file system's {limit} bytes")


def check_output_dir(path: str | Path, field: str = "--out") -> Path:
    """Check, before anything is written, that directory ``path`` exists or can be created.

    A file in its place or in place of one of its parents, a name longer than the file system allows, or a
    nearest existing directory this process cannot write is a :class:`ConfigError` on ``field`` (the user's
    argument: exit code 2 from the CLI, naming the option).

    Parameters
    ----------
    path : str or Path
        The output directory.
    field : str
        Config field (CLI option) named in the error.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    _check_name_lengths(path, field)
    if path.exists() and not path.is_dir():
        raise ConfigError(field, str(path), "not a directory")
    base = _nearest_existing(path)
    if not base.is_dir():
        raise ConfigError(field, str(path), f"cannot be created: {str(base)!r} is a file, not a directory")
    if not os.access(base, os.W_OK | os.X_OK):
        raise ConfigError(field, str(path), f"cannot be written ({str(base)!r} is not writable)")
    return path


def check_output_file(path: str | Path, field: str) -> Path:
    """Check, before anything is written, that file ``path`` can be written (its directory exists or can be made).

    Parameters
    ----------
    path : str or Path
        The output file.
    field : str
        Config field (CLI option) named in the error.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ConfigError
        If ``path`` is a directory, not a file name, below a file, has a name longer than the file system allows,
        or it (or its nearest existing directory) cannot be written.
    """
    path = Path(path)
    _check_name_lengths(path, field)
    if path.is_dir():
        raise ConfigError(field, str(path), "is a directory, not a file")
    if path.name in ("", ".", ".."):
        raise ConfigError(field, str(path), "is not a file name")
    base = _nearest_existing(path.parent)
    if not base.is_dir():
        raise ConfigError(field, str(path), f"cannot be created: {str(base)!r} is a file, not a directory")
    check_output_dir(path.parent, field)
    if path.exists() and not os.access(path, os.W_OK):
        raise ConfigError(field, str(path), "cannot be written (the file is not writable)")
    return path
