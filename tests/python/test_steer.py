"""Steered generation (`mtk synth vrnn --prime --target`, `--path`; `mtk eval vrnn --task
inbetween`) measured on the files mtk writes, read back by NumPy with its own BVH parser and
forward kinematics (tests/tools/motion_figures.py)."""
import json
import struct
import sys

import numpy as np
import pytest

from conftest import SOURCE, run_mtk

sys.path.insert(0, str(SOURCE / "tests" / "tools"))
import motion_figures  # noqa: E402

HIPS = motion_figures.HIPS


def model_record(name="steer"):
    """The training record in a bundled model's JSON header (after the 28-byte prefix)."""
    raw = (SOURCE / "plugins" / "vrnn" / "models" / f"{name}.vrnn").read_bytes()
    size = struct.unpack_from("<I", raw, 12)[0]
    return json.loads(raw[28:28 + size])["record"]


def held_out_bvh(shared):
    """Held-out trials of the steer model in the daz conversion (its joints: hip, abdomen, ...)."""
    shared("cmu-bvh/cgspeed-daz")
    out = []
    for source in model_record()["split"]["test"]:
        path = (SOURCE / source).resolve()
        if "cgspeed-daz" in source and path.exists():
            out.append(path)
    assert out, "the steer model holds out no daz trial"
    return out


def to_30fps_metres(cli, path, out):
    cli("convert", path, out, "--filter", "resample:fps=30", "--filter", "units:to=m")
    return out


def cut(cli, path, out, start, end):
    cli("convert", path, out, "--filter", f"trim:start={start},end={end}")
    return out


def on_rig(cli, path, out):
    """A clip as the rig's joints name it (retargeted, not refitted: its own bone lengths)."""
    cli("convert", path, out, "--filter", "retarget:map=auto", "--filter", "units:to=m")
    return motion_figures.rig_positions(out)


def heading(p):
    """Yaw of the body (frames): the hips-to-shoulders frame's forward on the ground."""
    left, right = p[:, motion_figures.LEFT_ARM], p[:, motion_figures.RIGHT_ARM]
    across = left - right
    forward = np.stack([-across[:, 2], np.zeros(len(p)), across[:, 0]], axis=1)  # across x up
    return np.arctan2(forward[:, 0], forward[:, 2])


def test_inbetween_arrives_at_the_target_of_a_clip_it_never_saw(cli, shared, tmp_path):
    # A held-out walk: 10 frames of context, 30 generated, the 41st frame the target.
    chosen = None
    for source in held_out_bvh(shared):
        whole = to_30fps_metres(cli, source, tmp_path / "whole.bvh")
        p = on_rig(cli, whole, tmp_path / "whole_rig.bvh")
        for a in range(0, len(p) - 41, 20):
            if np.linalg.norm(p[a + 40, HIPS, [0, 2]] - p[a + 9, HIPS, [0, 2]]) > 0.8:
                chosen = (whole, p, a)
                break
        if chosen:
            break
    assert chosen, "no held-out daz trial moves 0.8 m in a second"
    whole, real, a = chosen
    past = cut(cli, whole, tmp_path / "past.bvh", a, a + 10)
    target = cut(cli, whole, tmp_path / "target.bvh", a + 40, a + 41)
    out = tmp_path / "between.bvh"
    cli("synth", "vrnn", "--prime", past, "--target", target, "--frames", 30, "--keep-prime=false", "-o", out, "--seed", 3)
    made = motion_figures.rig_positions(out)
    assert made.shape == (30, 19, 3)
    goal = real[a + 40]
    # The last generated frame is one frame before the target: within 8 cm of it (mean
    # joint; the rig's bone lengths differ from the subject's by a few cm), its hips within 6.
    last_error = np.linalg.norm(made[-1] - goal, axis=1).mean()
    assert last_error < 0.10, last_error
    assert np.linalg.norm(made[-1, HIPS] - goal[HIPS]) < 0.06
    turn = (heading(made[-1:])[0] - heading(goal[None])[0] + np.pi) % (2 * np.pi) - np.pi
    assert abs(turn) < np.radians(15), np.degrees(turn)
    # It started from the past: the first frame continues the last context frame.
    assert np.linalg.norm(made[0, HIPS] - real[a + 9, HIPS]) < 0.10
    # And it travelled: the first frame is far from the target.
    assert np.linalg.norm(made[0, HIPS, [0, 2]] - goal[HIPS, [0, 2]]) > 0.6
    # The best of 4 draws arrives as well.
    best = tmp_path / "best.bvh"
    cli("synth", "vrnn", "--prime", past, "--target", target, "--frames", 30, "--keep-prime=false", "-o", best, "--seed", 3,
        "--candidates", 4)
    other = motion_figures.rig_positions(best)
    assert np.linalg.norm(other[-1] - goal, axis=1).mean() < 0.10
    # Choosing among 16 draws picks other transitions than the first draw for some of 3
    # clips (the seed fixes which: the chance that draw 0 wins all three is 1 in 4,096).
    cli("synth", "vrnn", "--prime", past, "--target", target, "--frames", 30, "-o", tmp_path / "one.bvh", "--seed", 3, "--count", 3)
    cli("synth", "vrnn", "--prime", past, "--target", target, "--frames", 30, "-o", tmp_path / "many.bvh", "--seed", 3, "--count", 3,
        "--candidates", 16)
    assert any(np.abs(motion_figures.rig_positions(tmp_path / f"one_{i:03d}.bvh")
                      - motion_figures.rig_positions(tmp_path / f"many_{i:03d}.bvh")).max() > 1e-3 for i in range(3))


def test_path_is_followed_along_x(cli, tmp_path):
    # A straight line along +X at 1 m/s for 4 s, from (3, -1): the body starts there, facing it.
    path = tmp_path / "path.csv"
    path.write_text("t,x,z\n" + "".join(f"{t / 10:.1f},{3 + t / 10:.3f},-1\n" for t in range(41)))
    out = tmp_path / "walk.bvh"
    cli("synth", "vrnn", "--path", path, "--frames", 120, "--count", 4, "-o", out, "--seed", 5)
    for i in range(4):
        p = motion_figures.rig_positions(tmp_path / f"walk_{i:03d}.bvh")
        root = p[:, HIPS]
        assert np.abs(root[0, [0, 2]] - [3, -1]).max() < 0.05  # it starts on the first row
        off = np.abs(root[:, 2] + 1)
        # Within a quarter metre of the line on average (the aim is 0.15: see the model card).
        assert off.mean() < 0.25 and off.max() < 0.5, (off.mean(), off.max())
        # It walks the way the path goes (the model card: slower than the path asks).
        assert root[-1, 0] - root[0, 0] > 1.0, root[-1, 0] - root[0, 0]


def quaternions(r):
    """(..., 3, 3) rotation matrices as (..., 4) quaternions w, x, y, z."""
    w = np.sqrt(np.maximum(0, 1 + r[..., 0, 0] + r[..., 1, 1] + r[..., 2, 2])) / 2
    x = np.sqrt(np.maximum(0, 1 + r[..., 0, 0] - r[..., 1, 1] - r[..., 2, 2])) / 2
    y = np.sqrt(np.maximum(0, 1 - r[..., 0, 0] + r[..., 1, 1] - r[..., 2, 2])) / 2
    z = np.sqrt(np.maximum(0, 1 - r[..., 0, 0] - r[..., 1, 1] + r[..., 2, 2])) / 2
    x = np.copysign(x, r[..., 2, 1] - r[..., 1, 2])
    y = np.copysign(y, r[..., 0, 2] - r[..., 2, 0])
    z = np.copysign(z, r[..., 1, 0] - r[..., 0, 1])
    return np.stack([w, x, y, z], axis=-1)


def rig_transforms(path):
    p, r, names = motion_figures.world_transforms(path)
    index = [names.index(n) for n in motion_figures.RIG]
    return p[:, index], quaternions(r[:, index])


def npss(real, made):
    """Gopalakrishnan et al.: (frames, tracks) each; power spectra over time."""
    pr, pm = np.abs(np.fft.fft(real, axis=0)) ** 2, np.abs(np.fft.fft(made, axis=0)) ** 2
    total = pr.sum(axis=0)
    keep = total > 0
    cr = np.cumsum(pr[:, keep] / total[keep], axis=0)
    sm = pm[:, keep].sum(axis=0)
    cm = np.cumsum(np.where(sm > 0, pm[:, keep] / np.where(sm > 0, sm, 1), 0), axis=0)
    emd = np.abs(cr - cm).sum(axis=0)
    return float((emd * total[keep]).sum() / total[keep].sum())


def test_inbetween_protocol_figures_and_baselines_are_those_of_its_files(shared, tmp_path):
    data = shared("cmu-bvh/cgspeed-daz")
    status, out, err = run_mtk("eval", "vrnn", "--task", "inbetween", "--data", data, "--threads", 2, "--save", tmp_path, "--json")
    assert status == 0, err
    report = json.loads(out)
    for row in report["lengths"]:
        L = row["frames"]
        names = sorted(f.name for f in (tmp_path / "real").glob(f"*_{L:02d}.bvh"))
        assert len(names) == row["windows"] > 0
        sums = {m: np.zeros(3) for m in ("vrnn", "zero_velocity", "interpolation")}
        for name in names:
            pr, qr = rig_transforms(tmp_path / "real" / name)
            assert len(pr) == 10 + L + 4
            # Quaternions on one hemisphere, continuous in time, as the protocol takes them.
            for t in range(11, len(qr)):
                qr[t] *= np.where((qr[t] * qr[t - 1]).sum(-1, keepdims=True) < 0, -1, 1)
            for method in sums:
                pm, qm = rig_transforms(tmp_path / method / name)
                assert len(pm) == 10 + L
                assert np.abs(pm[:10] - pr[:10]).max() < 1e-3  # the context is the real clip's
                if method == "zero_velocity":
                    assert np.abs(pm[10:] - pr[9]).max() < 1e-3
                if method == "interpolation":  # the root moves on the straight line to the target
                    u = (np.arange(1, L + 1) / (L + 1))[:, None]
                    assert np.abs(pm[10:, HIPS] - ((1 - u) * pr[9, HIPS] + u * pr[10 + L, HIPS])).max() < 1e-3
                qm = qm[10:10 + L] * np.where((qm[10:10 + L] * qr[10:10 + L]).sum(-1, keepdims=True) < 0, -1, 1)
                position = np.linalg.norm(pm[10:] - pr[10:10 + L], axis=-1).mean()
                l2q = np.sqrt(((qm - qr[10:10 + L]) ** 2).sum(axis=(1, 2))).mean()
                sums[method] += [position, l2q, npss(qr[10:10 + L].reshape(L, -1), qm.reshape(L, -1))]
        for method, s in sums.items():
            mine = row[method]
            numpy = s / len(names)
            for k, key in enumerate(("position_m", "l2q", "npss")):
                assert abs(mine[key] - numpy[k]) <= 0.01 * abs(numpy[k]) + 1e-5, (L, method, key, mine[key], numpy[k])


def test_steering_refuses_bad_input(cli, shared, sample, tmp_path):
    source = held_out_bvh(shared)[0]
    past = cut(cli, source, tmp_path / "past.bvh", 0, 40)
    other = sample("01_01.amc")  # CMU's ASF skeleton, not the daz conversion's
    out = tmp_path / "never.bvh"
    status, _, err = run_mtk("synth", "vrnn", "--prime", past, "--target", other, "--frames", 20, "-o", out)
    assert status != 0 and "another skeleton" in err and other.name in err, err
    status, _, err = run_mtk("synth", "vrnn", "--target", past, "--frames", 20, "-o", out)
    assert status != 0 and "--prime" in err, err
    cases = {
        "missing.csv": ("t,x\n0,0\n1,1\n", "missing.csv:1", "'z'"),
        "backwards.csv": ("t,x,z\n0,0,0\n1,1,0\n1,2,0\n", "backwards.csv:4", "increase"),
        "fast.csv": ("t,x,z\n0,0,0\n0.5,6,0\n", "fast.csv:3", "m/s"),
        "text.csv": ("t,x,z\n0,0,0\n1,one,0\n", "text.csv:3", "not a finite number"),
        "short.csv": ("t,x,z\n0,0,0\n", "short.csv", "two rows"),
    }
    for name, (text, where, why) in cases.items():
        (tmp_path / name).write_text(text)
        status, _, err = run_mtk("synth", "vrnn", "--path", tmp_path / name, "--frames", 30, "-o", out)
        assert status != 0 and where in err and why in err, (name, err)
    assert not out.exists() and not list(tmp_path.glob("never*"))
    status, _, err = run_mtk("synth", "vrnn", "--path", tmp_path / "missing.csv", "--model", "cmu", "-o", out)
    assert status != 0 and "steer" in err, err


def test_steering_benchmark_reports_both_tasks(cli):
    report = json.loads(cli("bench", "vrnn-steer", "--repeat", 3, "--frames", 15))
    assert report["benchmark"] == "vrnn-steer" and report["frames"] == 15 and report["threads"] == 1
    assert report["ms_inbetween"] > 0 and report["ms_path_10s"] > 0
    assert abs(report["path_times_real_time"] - 10000 / report["ms_path_10s"]) < 0.1 * report["path_times_real_time"]
