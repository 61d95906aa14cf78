"""`mtk eval vrnn` against a computation of its own figures outside mtk: NumPy reads the BVH
files the evaluation measured (`--save`), with its own BVH parser and forward kinematics
(tests/tools/motion_figures.py), and every figure must agree within 5 %."""
import json
import math
import sys

from conftest import SOURCE, run_mtk

sys.path.insert(0, str(SOURCE / "tests" / "tools"))
import motion_figures  # noqa: E402

SETS = ["cmu-asf-amc", "cmu-bvh/acrnn-daz", "cmu-bvh/cgspeed-3dsmax", "cmu-bvh/cgspeed-daz", "cmu-bvh/cgspeed-motionbuilder",
        "cmu-bvh/other-conversion-30fps"]


def leaves(tree, path=""):
    if isinstance(tree, dict):
        for key, value in tree.items():
            yield from leaves(value, f"{path}/{key}")
    else:
        yield path, tree


def test_eval_figures_are_those_of_the_files_it_wrote(shared, tmp_path):
    data = [a for s in SETS for a in ("--data", shared(s))]
    status, out, err = run_mtk("eval", "vrnn", *data, "--samples", 48, "--long_samples", 6, "--long_frames", 400, "--threads", 2,
                               "--save", tmp_path, "--json")
    assert status == 0, err
    reported = json.loads(out)
    assert len(list((tmp_path / "generated").glob("*.bvh"))) == 48
    assert len(list((tmp_path / "long").glob("*.bvh"))) == 6
    assert reported["test_clips"] == len(list((tmp_path / "real").glob("*.bvh"))) > 0
    outside = motion_figures.figures(tmp_path)
    compared = 0
    for path, value in leaves(outside):
        keys = path.strip("/").split("/")
        mine = reported
        for k in keys:
            mine = mine[k]
        assert math.isfinite(mine), path
        # Within 5 %, or 1e-4 for shares near zero (a penetration share of 0.0003).
        assert abs(mine - value) <= max(0.05 * abs(value), 1e-4), f"{path}: mtk {mine}, NumPy {value}"
        compared += 1
    assert compared >= 90, compared
    # The figures the targets are stated in are among those compared.
    for key in ("jerk", "jerk_legs", "jerk_spine_head", "jerk_arms", "speed", "jerk_per_speed", "jerk_per_speed_above_real_p75",
                "high_frequency", "diversity"):
        assert key in outside["ratios"] and key in outside["long_horizon"]["ratios"], key
    for key in ("foot_skating", "floating", "penetration"):
        assert key in outside["generated"] and key in outside["real"], key
