"""Layers import only downward (STYLE.md): checked by import-linter's contract in pyproject."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_import_contracts_hold():
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent)) or \
        shutil.which("lint-imports")
    if exe is None:
        pytest.fail("import-linter is not installed (pip install -e '.[test]')")
    r = subprocess.run([exe, "--no-cache"], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_core_imports_nothing_of_the_package():
    for f in (ROOT / "src/airdrop/core").glob("*.py"):
        text = f.read_text()
        assert "from airdrop" not in text and "import airdrop" not in text, f
        assert "from .." not in text, f
