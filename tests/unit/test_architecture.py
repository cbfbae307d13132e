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


def test_onboard_imports_only_numpy_in_a_fresh_interpreter():
    """Issue 17 item 6: a flight computer importing ``airdrop.onboard`` loads numpy and the
    standard library only; the package's top level is lazy (PEP 562), so none of numba, scipy,
    xarray, pandas or matplotlib, and no other airdrop module, comes along."""
    code = ("import sys, airdrop.onboard\n"
            "heavy = sorted({m.split('.')[0] for m in sys.modules} & "
            "{'numba', 'scipy', 'xarray', 'pandas', 'matplotlib', 'netCDF4', 'shapely'})\n"
            "ours = sorted(m for m in sys.modules if m.startswith('airdrop') and m not in "
            "('airdrop', 'airdrop._version') and not m.startswith('airdrop.onboard'))\n"
            "print(heavy, ours)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "[] []", r.stdout


def test_lazy_top_level_names_resolve():
    import airdrop
    import airdrop.montecarlo  # imports the submodule airdrop/simulate.py

    assert callable(airdrop.simulate) and airdrop.simulate.__name__ == "simulate"
    for name in airdrop.__all__:
        assert getattr(airdrop, name) is not None, name
    assert airdrop.weather.read_wind is not None  # a subpackage as an attribute
    with pytest.raises(AttributeError):
        airdrop.no_such_name
