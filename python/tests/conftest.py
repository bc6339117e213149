"""Shared fixtures of the Python tests (run by ctest: python/CMakeLists.txt sets PYTHONPATH to the
module built in build/python and SLUNG_CLI to the C++ program of the same build)."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"


def cli_path() -> str:
    path = os.environ.get("SLUNG_CLI", str(ROOT / "build" / "bin" / "slung"))
    if not os.path.exists(path):
        pytest.skip(f"the slung program is not built ({path}); run ctest or set SLUNG_CLI")
    return path


def run_cli(*args, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([cli_path(), *map(str, args)], capture_output=True, text=True, timeout=300, **kw)


@pytest.fixture(scope="session")
def gap():
    import slung

    return slung.load_scenario(EXAMPLES / "gap.yaml")


@pytest.fixture(scope="session")
def gap_plan(gap):
    import slung

    return slung.plan(gap)
