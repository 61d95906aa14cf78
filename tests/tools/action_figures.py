#!/usr/bin/env python3
"""Recomputes `mtk eval vrnn --task action --save DIR` from its files in NumPy: the window
descriptors of every generated BVH (own BVH reader and forward kinematics, motion_figures),
the classifier's probabilities from the weights it saved, and each clip's label.

Usage: action_figures.py DIR  (prints JSON: per asked action, the share labelled with it)
"""
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import motion_figures as mf  # noqa: E402

FPS = mf.FPS
J = {name: i for i, name in enumerate(mf.RIG)}
HANDS = [J["LeftHand"], J["RightHand"]]
ANKLES = [J["LeftFoot"], J["RightFoot"]]
LEGS = [(J["LeftUpLeg"], J["LeftLeg"], J["LeftFoot"]), (J["RightUpLeg"], J["RightLeg"], J["RightFoot"])]


def descriptors(w):
    """The 16 descriptors of a window (frames x 19 x 3, metres, Y up, 30 fps)."""
    n = len(w)
    floor = mf.clip_floor(w)
    hips = w[:, J["Hips"]]
    v = np.diff(hips, axis=0) * FPS
    speed = np.hypot(v[:, 0], v[:, 2])
    across = w[:, J["LeftUpLeg"]] - w[:, J["RightUpLeg"]]
    heading = np.arctan2(-across[:, 2], across[:, 0])
    turn = np.abs(np.remainder(np.diff(heading) + np.pi, 2 * np.pi) - np.pi) * FPS
    ground_across = np.hypot(across[1:, 0], across[1:, 2])
    sideways = np.abs((v[:, 0] * across[1:, 0] + v[:, 2] * across[1:, 2]) / ground_across)
    rel = w - hips[:, None, :]
    hand_speed = np.linalg.norm(np.diff(rel[:, HANDS], axis=0), axis=-1).sum(axis=1) * FPS / 2
    foot_speed = np.linalg.norm(np.diff(rel[:, ANKLES], axis=0), axis=-1).sum(axis=1) * FPS / 2
    height = hips[:, 1] - floor
    lowest = w[:, mf.FEET, 1].min(axis=1) - floor
    trunk = w[:, J["Neck1"]] - hips
    tilt = np.arccos(np.clip(trunk[:, 1] / np.linalg.norm(trunk, axis=1), -1, 1))
    bend = 0
    for up, knee, foot in LEGS:
        chain = np.linalg.norm(w[:, knee] - w[:, up], axis=1) + np.linalg.norm(w[:, foot] - w[:, knee], axis=1)
        bend = bend + np.linalg.norm(w[:, foot] - w[:, up], axis=1) / chain / 2
    return np.array([
        speed.mean(), speed.std(), height.mean(), height.std(), np.abs(v[:, 1]).mean(), turn.mean(), sideways.mean(),
        hand_speed.mean(), foot_speed.mean(), (w[:, HANDS, 1] - hips[:, None, 1]).mean(),
        (w[:, HANDS, 1] - w[:, J["Neck1"], 1][:, None]).max(), np.percentile(w[:, ANKLES, 1] - floor, 90),
        (lowest > 0.08).mean(), tilt.mean(), np.linalg.norm(w[:, HANDS[0]] - w[:, HANDS[1]], axis=1).mean(), bend.mean()])


def clip_probabilities(p, c):
    """The mean class probabilities over a clip's windows."""
    weights = np.asarray(c["weights"]).reshape(len(c["actions"]), -1)
    mean, std = np.asarray(c["mean"]), np.asarray(c["stdev"])
    probabilities = []
    for first in range(0, len(p) - c["window"] + 1, c["hop"]):
        x = (descriptors(p[first:first + c["window"]]) - mean) / std
        s = weights[:, :-1] @ x + weights[:, -1]
        e = np.exp(s - s.max())
        probabilities.append(e / e.sum())
    return np.mean(probabilities, axis=0)


def figures(folder):
    saved = json.loads((Path(folder) / "classifier.json").read_text())
    c = saved["classifier"]
    asked, right, labels = {}, {}, []
    for entry in saved["files"]:
        probabilities = clip_probabilities(mf.rig_positions(Path(folder) / entry["file"]), c)
        label = c["actions"][int(np.argmax(probabilities))]
        labels.append({"file": entry["file"], "numpy": label, "mtk": entry["classified"],
                       "numpy_probabilities": probabilities, "mtk_probabilities": np.asarray(entry["probabilities"])})
        if entry["asked"] is not None:
            asked[entry["asked"]] = asked.get(entry["asked"], 0) + 1
            right[entry["asked"]] = right.get(entry["asked"], 0) + (label == entry["asked"])
    return {"accuracy": {a: right[a] / asked[a] for a in asked}, "labels": labels}


if __name__ == "__main__":
    print(json.dumps(figures(sys.argv[1])["accuracy"]))
