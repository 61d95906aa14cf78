"""examples/python/corpus_job.py on a Dask LocalCluster of 2 worker processes: the same
files, byte for byte, as the CLI's folder conversion, and a corrupt file reported, not fatal."""
import json
import os
import shutil
import subprocess
import sys

import pytest

from conftest import SHARED, SOURCE, run_mtk

pytest.importorskip("dask.distributed")


def corpus(tmp_path, sample):
    root = tmp_path / "corpus"
    (root / "cmu").mkdir(parents=True)
    for name in ("01.asf", "01_01.amc", "07.asf", "07_01.amc", "09_06.bvh"):
        shutil.copy(sample(name), root / "cmu" / name)
    shared = SHARED / "cmu-bvh" / "cgspeed-daz" / "02"
    if shared.is_dir():
        shutil.copytree(shared, root / "shared-02")
    (root / "broken").mkdir()
    (root / "broken" / "corrupt.bvh").write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 zero 0\n")
    return root


def files_under(root):
    return sorted(p.relative_to(root) for p in root.rglob("*") if p.is_file())


def run_job(*args):
    env = dict(os.environ)
    return subprocess.run([sys.executable, str(SOURCE / "examples" / "python" / "corpus_job.py"), *map(str, args), "--quiet"],
                          capture_output=True, text=True, env=env, timeout=600)


@pytest.mark.parametrize("to", ["bvh", "npz"])
def test_the_dask_job_writes_what_the_cli_writes(tmp_path, sample, to):
    root = corpus(tmp_path, sample)
    status, _, cli_err = run_mtk("convert", root, tmp_path / "cli", "--to", to, "-j", "2")
    assert status == 2 and "corrupt.bvh:4:12" in cli_err
    done = run_job(root, tmp_path / "dask", "--to", to, "--workers", "2", "--summary", tmp_path / "summary.json")
    assert done.returncode == 2, done.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["failed"] == 1 and "corrupt.bvh:4:12: expected OFFSET value" in summary["failures"][0]
    assert summary["converted"] == summary["files"] - 1 >= 3
    outputs = files_under(tmp_path / "cli")
    assert files_under(tmp_path / "dask") == outputs and len(outputs) == summary["converted"]
    for relative in outputs:
        assert (tmp_path / "dask" / relative).read_bytes() == (tmp_path / "cli" / relative).read_bytes(), relative


def test_the_dask_job_extracts_features(tmp_path, sample):
    import numpy as np
    import mtk
    root = corpus(tmp_path, sample)
    done = run_job(root, tmp_path / "features", "--features", "--workers", "2")
    assert done.returncode == 2 and "corrupt.bvh" in done.stderr
    walk = np.load(tmp_path / "features" / "cmu" / "07_01.npy")
    np.testing.assert_array_equal(walk, mtk.features(mtk.read(sample("07_01.amc"))))


def test_clips_cross_dask_workers(sample):
    import numpy as np
    import mtk
    from dask.distributed import Client, LocalCluster
    clip = mtk.read(sample("07_01.amc"))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, Client(cluster) as client:
        slowed = client.submit(lambda c: c.apply("resample", fps=30), clip).result()
        lowest = client.gather(client.map(lambda c: float(c.positions()[..., 1].min()), [clip, slowed]))
    assert slowed.frames == 79 and slowed.fps == 30
    np.testing.assert_allclose(lowest[0], clip.positions()[..., 1].min())
