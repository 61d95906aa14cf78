"""Actions (`mtk synth vrnn --action`, `mtk train vrnn --actions`, `mtk eval vrnn --task
action`): the labels come from CMU's own trial descriptions by a script; the classifier's
figures are recomputed in NumPy from the BVH files the evaluation saved
(tests/tools/action_figures.py, its own descriptors, BVH reader and forward kinematics)."""
import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import SOURCE, run_mtk

sys.path.insert(0, str(SOURCE / "tests" / "tools"))
import action_figures  # noqa: E402
import motion_figures  # noqa: E402

TABLE = SOURCE / "plugins" / "vrnn" / "models" / "cmu_actions.tsv"
DATA = ["cmu-asf-amc", "cmu-bvh/acrnn-daz", "cmu-bvh/cgspeed-3dsmax", "cmu-bvh/cgspeed-daz", "cmu-bvh/cgspeed-motionbuilder",
        "cmu-bvh/other-conversion-30fps"]


def test_the_bundled_labels_are_what_the_script_makes_of_cmus_descriptions(shared, tmp_path):
    trials = shared("cmu-index/cmu_trials.tsv")
    out = tmp_path / "labels.tsv"
    subprocess.run(["/usr/bin/python3", SOURCE / "scripts" / "cmu_action_labels.py", trials, out], check=True, capture_output=True)
    assert out.read_text() == TABLE.read_text()
    rows = {line.split("\t")[0]: line.split("\t")[1] for line in TABLE.read_text().splitlines()[3:]}
    # CMU's descriptions as the index gives them: 01_01 "playground - forward jumps, turn around",
    # 07_01 "walk", 135_06 "Heiansyodan"; 02_04 "jump, balance" names two actions and has no label.
    assert rows["01_01"] == "jump" and rows["07_01"] == "walk" and rows["135_06"] == "martial_arts"
    assert "02_04" not in rows and "14_19" not in rows  # "laugh" names none


def test_asked_actions_are_generated_and_classified_as_numpy_classifies_their_files(shared, tmp_path):
    data = [a for d in DATA for a in ("--data", shared(d))]
    status, out, err = run_mtk("eval", "vrnn", "--task", "action", *data, "--samples", 8, "--threads", 2, "--save", tmp_path, "--json")
    assert status == 0, err
    report = json.loads(out)
    # The classifier is trustworthy on real motion it never saw.
    assert report["real_held_out_clips"] >= 10 and report["real_held_out_accuracy"] >= 0.8
    mine = {row["action"]: row for row in report["actions"]}
    numpy = action_figures.figures(tmp_path)
    for entry in numpy["labels"]:
        assert np.abs(entry["numpy_probabilities"] - entry["mtk_probabilities"]).max() < 1e-6, entry["file"]
        assert entry["numpy"] == entry["mtk"]
    for action, share in numpy["accuracy"].items():
        assert abs(mine[action]["accuracy"] - share) < 1e-12
    # Asking for an action makes it more likely than not asking.
    asked = np.mean([row["accuracy"] for row in report["actions"]])
    unasked = np.mean([row["unasked_share"] for row in report["actions"]])
    assert asked > unasked, (asked, unasked)
    for e in json.loads((tmp_path / "classifier.json").read_text())["real"]:
        assert (tmp_path / e["file"]).exists()


def test_an_asked_walk_walks_and_an_asked_dance_turns(cli, tmp_path):
    """Root speed and turning of what synth writes, by NumPy from the BVH files."""
    speed, turn = {}, {}
    for action in ("walk", "dance"):
        cli("synth", "vrnn", "--action", action, "--frames", 128, "--count", 16, "--seed", 3, "-o", tmp_path / f"{action}.bvh")
        s, t = [], []
        for f in sorted(tmp_path.glob(f"{action}_*.bvh")):
            p = motion_figures.rig_positions(f)
            d = action_figures.descriptors(p)
            s.append(d[0]), t.append(d[5])
        assert len(s) == 16
        speed[action], turn[action] = np.mean(s), np.mean(t)
    assert turn["dance"] > turn["walk"], turn


def test_bad_action_requests_are_refused_by_name(sample, tmp_path):
    out = tmp_path / "never.bvh"
    status, _, err = run_mtk("synth", "vrnn", "--action", "fly", "-o", out)
    assert status != 0 and "'fly'" in err and "walk" in err and "dance" in err, err
    status, _, err = run_mtk("synth", "vrnn", "--action", "walk", "--model", "cmu", "-o", out)
    assert status != 0 and "learned actions" in err, err
    assert not list(tmp_path.iterdir())
    cases = {
        "noheader.tsv": ("01_01\tjump\n", "noheader.tsv:1", "'key' and 'action'"),
        "twice.tsv": ("key\taction\n01_01\tjump\n01_01\twalk\n", "twice.tsv:3", "twice"),
        "name.tsv": ("key\taction\n01_01\tjump up\n", "name.tsv:2", "letters, digits"),
        "short.tsv": ("key\taction\n01_01\n", "short.tsv:2", "tab-separated"),
    }
    for name, (text, where, why) in cases.items():
        (tmp_path / name).write_text(text)
        status, _, err = run_mtk("train", "vrnn", "--data", sample(""), "--actions", tmp_path / name, "--epochs", 1,
                                 "-o", tmp_path / "m.vrnn")
        assert status != 0 and where in err and why in err, (name, err)
        assert not (tmp_path / "m.vrnn").exists()


@pytest.mark.parametrize("name", ["action"])
def test_the_bundled_action_model_records_its_labels(name):
    raw = (SOURCE / "plugins" / "vrnn" / "models" / f"{name}.vrnn").read_bytes()
    size = int.from_bytes(raw[12:16], "little")
    header = json.loads(raw[28:28 + size])
    actions = header["feature_actions"]
    assert set(actions) >= {"walk", "jump", "dance"}
    assert header["features"][-len(actions):] == [f"action_{a}" for a in actions]
    record = header["record"]["actions"]
    assert record["labels"] == "cmu_actions.tsv" and all(record["train_windows"][a] >= 8 for a in actions)
    assert len(header["start_actions"]) > 0 and set(header["start_actions"]) == set(range(len(actions)))


def test_guidance_one_is_the_model_alone_and_more_changes_the_motion(cli, tmp_path):
    def clip(name, *options):
        cli("synth", "vrnn", "--action", "dance", "--frames", 64, "--seed", 2, *options, "-o", tmp_path / name)
        return (tmp_path / name).read_bytes()
    alone = clip("alone.bvh")
    assert clip("one.bvh", "--guidance", 1) == alone and clip("zero.bvh", "--guidance", 0) == alone
    assert clip("three.bvh", "--guidance", 3) != alone
