"""Helpers shared by several test modules (imported by name: pytest puts ``tests/`` on the path)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any


def assert_user_error(proc: subprocess.CompletedProcess[str], *words: str) -> None:
    """The command failed as a user error: exit 2, one line on stderr holding every word."""
    assert proc.returncode == 2, proc.stdout + proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    for w in words:
        assert w in lines[0], lines[0]


def local_cluster(distributed: Any, *, processes: bool) -> Any:
    """A Dask LocalCluster of two one-thread workers over loopback TCP, no dashboard."""
    return distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=processes,
        protocol="tcp",
        host="127.0.0.1",
        dashboard_address=None,
    )


def run_cli(
    *args: str, cwd: Path | None = None, timeout_s: float = 300
) -> subprocess.CompletedProcess[str]:
    """``python -m oapp_sumo ARGS`` as a user runs it, output captured."""
    return subprocess.run(
        [sys.executable, "-m", "oapp_sumo.cli.main", *args],
        capture_output=True,
        text=True,
        timeout=timeout_s,
        cwd=cwd,
    )
