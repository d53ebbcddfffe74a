"""Fixtures shared by the package's tests."""

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli() -> Path:
    """The command line of this checkout (built if it is not yet)."""
    path = Path(os.environ.get("GEDMD_CLI", ROOT / "target" / "release" / "granular-edmd"))
    if not path.exists():
        subprocess.run(["cargo", "build", "--release"], cwd=ROOT, check=True)
    return path
