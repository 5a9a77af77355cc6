"""Runs one of the repository's scripts as a user would, on loopback and a
domain of the calling test module's own."""

import os
import subprocess
import sys
from pathlib import Path

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def run_script(name: str, *args, cwd, domain: int) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(SCRIPTS / name), *map(str, args)],
        cwd=cwd,
        env=dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=str(domain)),
        capture_output=True,
        text=True,
        timeout=120,  # fails a test whose run hangs
    )
