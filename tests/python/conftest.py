"""Where the Python tests find mtk: the module on PYTHONPATH (build/python), the mtk
command (MTK_BINARY) whose outputs they compare with, the samples and the shared corpus."""
import os
import pathlib
import subprocess

import pytest

SOURCE = pathlib.Path(os.environ.get("MTK_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
SAMPLES = SOURCE / "examples" / "data"
SHARED = pathlib.Path(os.environ.get("MTK_SHARED_DATA", SOURCE.parent / "shared" / "data"))
MTK = os.environ.get("MTK_BINARY", str(SOURCE / "build" / "bin" / "mtk"))


def run_mtk(*args):
    """Runs the mtk command; returns (status, stdout, stderr)."""
    done = subprocess.run([MTK, *map(str, args)], capture_output=True, text=True)
    return done.returncode, done.stdout, done.stderr


@pytest.fixture
def cli():
    def call(*args):
        status, out, err = run_mtk(*args)
        assert status == 0, err
        return out
    return call


@pytest.fixture
def sample():
    return lambda name: SAMPLES / name


@pytest.fixture
def shared():
    def path(relative):
        p = SHARED / relative
        if not p.exists():
            pytest.skip(f"{p} is not there (the shared corpus is optional)")
        return p
    return path
