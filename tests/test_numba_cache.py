"""A non-editable install whose package directory is read-only still gets a warm second run (issue 14).

numba's ``cache=True`` first tries ``__pycache__`` beside the source; when that directory is not writable it
caches in the user's cache directory (``$XDG_CACHE_HOME/numba``, else ``~/.cache/numba``: numba's
``UserWideCacheLocator``), so auvtrack need not set ``NUMBA_CACHE_DIR``. This test holds numba to that: a
read-only package's compiled function is a cache miss in a first process and a cache hit in a second.
"""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys

import pytest

PROBE = (
    "import json, os, ropkg\n"
    "ropkg.f(1.0)\n"
    "s = ropkg.f.stats\n"
    "print(json.dumps({'writable': os.access(os.path.dirname(ropkg.__file__), os.W_OK),\n"
    "    'hits': sum(s.cache_hits.values()), 'misses': sum(s.cache_misses.values()), 'path': s.cache_path}))\n"
)


def _unprivileged() -> list[str]:
    """Command prefix that runs without the capability to write anywhere (root ignores file modes)."""
    if os.geteuid() != 0:
        return []
    setpriv = shutil.which("setpriv")
    if setpriv is None:
        pytest.skip("running as root without setpriv: cannot make a directory unwritable")
    caps = "-dac_override,-dac_read_search"
    return [setpriv, f"--bounding-set={caps}", f"--inh-caps={caps}"]


def test_read_only_package_caches_in_the_user_cache_dir(tmp_path):
    site = tmp_path / "site"
    pkg = site / "ropkg"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("from numba import njit\n\n\n@njit(cache=True)\ndef f(x):\n    return 2 * x + 1\n")
    cache = tmp_path / "xdg_cache"
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(PYTHONPATH=str(site), XDG_CACHE_HOME=str(cache), HOME=str(tmp_path / "home"))
    prefix = _unprivileged()
    for d in (pkg, site):
        d.chmod(stat.S_IRUSR | stat.S_IXUSR | stat.S_IRGRP | stat.S_IXGRP | stat.S_IROTH | stat.S_IXOTH)
    try:
        runs = []
        for _ in range(2):
            proc = subprocess.run([*prefix, sys.executable, "-c", PROBE], env=env, capture_output=True, text=True,
                                  timeout=300)  # fmt: skip
            assert proc.returncode == 0, proc.stderr
            runs.append(json.loads(proc.stdout.strip().splitlines()[-1]))
    finally:
        for d in (site, pkg):
            d.chmod(stat.S_IRWXU)
    if runs[0]["writable"]:
        pytest.skip("the package directory stayed writable")
    assert (runs[0]["hits"], runs[0]["misses"]) == (0, 1)
    assert (runs[1]["hits"], runs[1]["misses"]) == (1, 0)  # the second process is warm
    assert runs[0]["path"].startswith(str(cache / "numba"))
    assert not (pkg / "__pycache__").exists()
