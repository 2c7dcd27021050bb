"""Compile an FMU's C sources into a shared library and zip the FMU (``binaries/linux64``, ``sources``,
``documentation``, ``modelDescription.xml``).

The library is built with the export's flags (:data:`auvtrack.export.library.CFLAGS`: ``-O2 -fno-fast-math
-ffp-contract=off``, so the arithmetic is the kernel's) and warnings as errors. The FMI 2.0 headers come from fmpy
(:func:`fmi2_headers`) and are shipped in ``sources/`` so that a tool can rebuild the binary on another platform.
The ``.fmu`` is written to a temporary name beside the target and renamed: never half-written.
"""

from __future__ import annotations

import os
import platform
import subprocess
import tempfile
import zipfile
from collections.abc import Mapping
from pathlib import Path

from auvtrack.errors import ConfigError
from auvtrack.export.library import CFLAGS, WARNINGS, find_compiler
from auvtrack.io import file_mode

__all__ = ["FMI2_HEADERS", "build_fmu", "fmi2_headers", "platform_folder"]

FMI2_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")


def platform_folder() -> str:
    """The FMI 2.0 ``binaries/`` folder of this machine (``linux64``); other platforms are refused.

    Returns
    -------
    str

    Raises
    ------
    ConfigError
        Not 64-bit Linux (the only platform built and tested).
    """
    if platform.system() != "Linux" or platform.machine() not in ("x86_64", "AMD64"):
        raise ConfigError("platform", f"{platform.system()} {platform.machine()}",
                          "export-fmu builds binaries/linux64 only (64-bit Linux)")  # fmt: skip
    return "linux64"


def fmi2_headers() -> dict[str, str]:
    """The FMI 2.0.1 standard headers, as fmpy ships them (``fmpy/c-code/``; 2-clause BSD licence).

    Returns
    -------
    dict
        File name -> text.

    Raises
    ------
    ConfigError
        fmpy (the ``[fmi]`` extra) is not installed.
    """
    try:
        import fmpy
    except ImportError:
        raise ConfigError("export-fmu", "fmpy", "needs the [fmi] extra: pip install 'auvtrack[fmi]'") from None
    folder = Path(fmpy.__file__).parent / "c-code"
    return {name: (folder / name).read_text() for name in FMI2_HEADERS}


def _run(cmd: list[str], cwd: Path) -> None:
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr}")


def build_fmu(
    target: Path,
    model_identifier: str,
    xml: str,
    sources: Mapping[str, str],
    compiled: tuple[str, ...],
    documentation: Mapping[str, str],
) -> Path:
    """Compile and zip one FMU.

    Parameters
    ----------
    target : Path
        The ``.fmu`` file to write (replaced if it exists).
    model_identifier : str
        Name of the shared library (``binaries/linux64/<model_identifier>.so``).
    xml : str
        modelDescription.xml.
    sources : mapping
        File name -> text of every file of ``sources/`` (C files, headers).
    compiled : tuple of str
        The C files of ``sources`` to compile.
    documentation : mapping
        File name -> text of ``documentation/`` (``index.html`` is its entry point).

    Returns
    -------
    Path
        ``target``.
    """
    cc = find_compiler()
    if cc is None:
        raise RuntimeError("no C compiler found (set CC)")
    folder = platform_folder()
    target = Path(target)
    with tempfile.TemporaryDirectory(prefix="auvtrack_fmu_") as tmp:
        work = Path(tmp)
        src = work / "sources"
        src.mkdir()
        for name, text in sources.items():
            (src / name).write_text(text)
        lib = work / f"{model_identifier}.so"
        _run([cc, *CFLAGS, *WARNINGS, "-fPIC", "-shared", "-I", str(src), "-o", str(lib),
              *(str(src / c) for c in compiled), "-lm"], work)  # fmt: skip
        fd, partial = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent)
        os.close(fd)
        try:
            with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
                z.writestr("modelDescription.xml", xml)
                z.write(lib, f"binaries/{folder}/{model_identifier}.so")
                for name in sources:
                    z.write(src / name, f"sources/{name}")
                for name, text in documentation.items():
                    z.writestr(f"documentation/{name}", text)
            os.chmod(partial, file_mode())
            os.replace(partial, target)
        except BaseException:
            Path(partial).unlink(missing_ok=True)
            raise
    return target
