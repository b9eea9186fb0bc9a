"""Which seahelm made a result: the package's version and, run from a git checkout, its commit
(``.dirty`` when its tracked files differ from it), e.g. ``0.1.0+g2f76184``."""

from __future__ import annotations

import subprocess
from functools import cache
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

__all__ = ["code_version"]


@cache
def code_version() -> str:
    """This code's version (module docstring)."""
    try:
        release = version("seahelm")
    except PackageNotFoundError:  # run from a source tree that was never installed
        release = "unknown"
    here = Path(__file__).parent

    def git(*args: str) -> str:
        done = subprocess.run(
            ["git", "-C", str(here), *args], capture_output=True, text=True, timeout=10
        )
        return done.stdout.strip() if done.returncode == 0 else ""

    try:
        commit = git("rev-parse", "--short", "HEAD")
        dirty = bool(commit) and bool(git("status", "--porcelain", "--untracked-files=no", "."))
    except (OSError, subprocess.SubprocessError):  # no git on this machine
        commit, dirty = "", False
    return release + (f"+g{commit}" + (".dirty" if dirty else "") if commit else "")
