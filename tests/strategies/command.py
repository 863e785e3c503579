"""The fibrillar command, run as a user runs it: the installed script, or ``python -m fibrillar.cli``."""

import shutil
import subprocess
import sys


def fibrillar(*args: str, cwd=None, timeout: float = 120) -> subprocess.CompletedProcess:
    """``fibrillar ARGS`` in a fresh process, its output captured as text."""
    exe = shutil.which("fibrillar")
    command = [exe] if exe else [sys.executable, "-m", "fibrillar.cli"]
    return subprocess.run([*command, *args], capture_output=True, text=True, cwd=cwd, timeout=timeout)
