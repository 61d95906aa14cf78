"""`mtk eval vrnn` against a computation of its own figures outside mtk: NumPy reads the BVH
files the evaluation measured (`--save`), with its own BVH parser and forward kinematics
(tests/tools/motion_figures.py), and every figure must agree within 5 %."""
import json
import math
import sys

import numpy as np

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


def test_bundled_model_writes_motion_as_smooth_and_planted_as_real(tmp_path):
    # 8 clips as a user gets them (`mtk synth vrnn --count 8`), read back by NumPy. The
    # bounds are 1.2x the jerk of the model's 132 training windows of real CMU motion
    # (model card: all joints 233 m/s^3, spine and head 135, arms 237) and their skating
    # (0.062); floating at most the held-out clips' 0.007 + 0.05. Before 2026-12-20 the
    # bundled model wrote jerk 343, 222 and 383 for this seed (with the same clean-up);
    # the one after it 236, 153 and 257, skating 0.060, but floated in 0.094 of the frames,
    # its feet put down where they happened to stand; this one, which predicts its
    # contacts, 215, 149 and 215, skating 0.041, floating 0.018.
    status, _, err = run_mtk("synth", "vrnn", "--frames", 128, "--count", 8, "--seed", 3, "-o", tmp_path / "g.bvh", "-q")
    assert status == 0, err
    clips = [motion_figures.rig_positions(f) for f in sorted(tmp_path.glob("g_*.bvh"))]
    assert len(clips) == 8
    windows = [w for p in clips for w in motion_figures.windows_of(p, last=True)]
    figures = motion_figures.statistics(windows, [np.zeros((128, 1))] * len(windows))
    assert figures["jerk"] < 1.2 * 233, figures["jerk"]
    assert figures["jerk_spine_head"] < 1.2 * 135, figures["jerk_spine_head"]
    assert figures["jerk_arms"] < 1.2 * 237, figures["jerk_arms"]
    assert figures["foot_skating"] <= 0.062, figures["foot_skating"]
    assert figures["penetration"] <= 0.01, figures["penetration"]
    assert figures["floating"] <= 0.007 + 0.05, figures["floating"]
    # Not smooth by standing still: real training windows move 0.75 m/s on average.
    assert figures["speed"] > 0.6, figures["speed"]
