"""The figures of `mtk eval vrnn` computed outside mtk: a BVH reader and forward kinematics
of its own, in NumPy, on the files mtk wrote. The definitions are the model card's
(plugins/vrnn/models/README.md, "Measured on the files"); a test compares these numbers
with mtk's within 5 %.

    mtk eval vrnn --data ... --save FOLDER --json > mtk.json
    /usr/bin/python3 tests/tools/motion_figures.py FOLDER
"""
import json
import pathlib
import sys

import numpy as np

FPS = 30.0
WINDOW = 128
# The rig's joints in its order (ops/include/mtk/ops/feature_rig.hpp).
RIG = ["Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase",
       "Spine", "Spine1", "Neck1", "Head", "LeftArm", "LeftForeArm", "LeftHand", "RightArm", "RightForeArm", "RightHand"]
HIPS, LEFT_ARM, RIGHT_ARM = RIG.index("Hips"), RIG.index("LeftArm"), RIG.index("RightArm")
LEGS = [RIG.index(n) for n in ["LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase"]]
SPINE = [RIG.index(n) for n in ["Hips", "Spine", "Spine1", "Neck1", "Head"]]
ARMS = [RIG.index(n) for n in ["LeftArm", "LeftForeArm", "LeftHand", "RightArm", "RightForeArm", "RightHand"]]
FEET = [RIG.index(n) for n in ["LeftFoot", "LeftToeBase", "RightFoot", "RightToeBase"]]


def read_bvh(path):
    """Joint names, parents, offsets, channel lists, the motion rows and the frame time."""
    tokens = pathlib.Path(path).read_text().split()
    names, parents, offsets, channels = [], [], [], []
    stack, i, end_site = [], 1, False  # after HIERARCHY
    while tokens[i] != "MOTION":
        t = tokens[i]
        if t in ("ROOT", "JOINT"):
            names.append(tokens[i + 1])
            parents.append(stack[-1] if stack else -1)
            channels.append([])
            i += 2
        elif t == "End":
            end_site = True
            i += 2
        elif t == "{":
            stack.append(-2 if end_site else len(names) - 1)
            i += 1
        elif t == "}":
            stack.pop()
            end_site = False
            i += 1
        elif t == "OFFSET":
            if not end_site:
                offsets.append([float(v) for v in tokens[i + 1:i + 4]])
            i += 4
        elif t == "CHANNELS":
            n = int(tokens[i + 1])
            channels[-1] = tokens[i + 2:i + 2 + n]
            i += 2 + n
        else:
            raise ValueError(f"{path}: unexpected {t!r}")
    frames = int(tokens[i + 2])
    frame_time = float(tokens[i + 5])
    values = np.array(tokens[i + 6:], dtype=float).reshape(frames, -1)
    return names, parents, np.array(offsets), channels, values, frame_time


def axis_rotation(axis, degrees):
    """Rotation matrices (n, 3, 3) about one axis."""
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    m = np.zeros(a.shape + (3, 3))
    i, j = {"X": (1, 2), "Y": (2, 0), "Z": (0, 1)}[axis]
    k = 3 - i - j
    m[:, k, k] = 1
    m[:, i, i], m[:, i, j], m[:, j, i], m[:, j, j] = c, -s, s, c
    return m


def positions(path):
    """World joint positions (frames, joints, 3) and the joint names, in the file's units."""
    p, _, names = world_transforms(path)
    return p, names


def world_transforms(path):
    """World joint positions (frames, joints, 3), rotation matrices (frames, joints, 3, 3)
    and the joint names, in the file's units."""
    names, parents, offsets, channels, values, _ = read_bvh(path)
    frames = values.shape[0]
    world_r = np.zeros((len(names), frames, 3, 3))
    world_p = np.zeros((len(names), frames, 3))
    column = 0
    for j, chans in enumerate(channels):
        local_p = np.tile(offsets[j], (frames, 1))
        local_r = np.tile(np.eye(3), (frames, 1, 1))
        for c in chans:
            v = values[:, column]
            column += 1
            if c.endswith("position"):
                local_p[:, "XYZ".index(c[0])] = v
            else:  # first listed outermost, as BVH composes them
                local_r = local_r @ axis_rotation(c[0], v)
        if parents[j] < 0:
            world_r[j], world_p[j] = local_r, local_p
        else:
            p = parents[j]
            world_r[j] = world_r[p] @ local_r
            world_p[j] = world_p[p] + np.einsum("fij,fj->fi", world_r[p], local_p)
    return np.transpose(world_p, (1, 0, 2)), np.transpose(world_r, (1, 0, 2, 3)), names


def rig_positions(path):
    """The 19 rig joints of a file, in rig order (metres, Y up)."""
    p, names = positions(path)
    return p[:, [names.index(n) for n in RIG]]


def clip_floor(p):
    """The 5th percentile of the foot joints' heights over the clip."""
    return float(np.percentile(p[:, FEET, 1], 5))


def windows_of(p, last=False):
    """(window, floor) pairs: whole 128-frame windows of a clip (hop 128), or only its last."""
    if len(p) < WINDOW:
        return []
    floor = clip_floor(p)
    if last:
        return [(p[-WINDOW:], floor)]
    return [(p[k:k + WINDOW], floor) for k in range(0, len(p) - WINDOW + 1, WINDOW)]


def jerk(w, joints):
    d3 = w[3:] - 3 * w[2:-1] + 3 * w[1:-2] - w[:-3]
    return np.linalg.norm(d3[:, joints], axis=-1).mean() * FPS ** 3


def speed(w):
    return np.linalg.norm(np.diff(w, axis=0), axis=-1).mean() * FPS


def high_frequency(w):
    """(energy at >= 5 Hz, all energy) of root-relative coordinates, mean removed, DC out."""
    rel = (w - w[:, [HIPS]]).reshape(len(w), -1)
    rel = rel - rel.mean(axis=0)
    spectrum = (np.abs(np.fft.rfft(rel, axis=0)) ** 2)[1:len(w) // 2 + 1]
    hz = np.arange(1, len(w) // 2 + 1) * FPS / len(w)
    return spectrum[hz >= 5.0].sum(), spectrum.sum()


def ground(w, floor):
    """Skating foot-joint pairs of frames, all pairs, frames floating and below, frames."""
    y = w[:, FEET, 1] - floor
    near = y < 0.05
    horizontal = np.linalg.norm(np.diff(w[:, FEET][:, :, [0, 2]], axis=0), axis=-1) * FPS
    skate = near[1:] & near[:-1] & (horizontal > 0.5)
    low = y.min(axis=1)
    return skate.sum(), skate.size, (low > 0.05).sum(), (low < -0.02).sum(), len(w)


def paper_features(w):
    """The paper's 58 features per frame (plugins/vrnn/src/features.hpp): hips height, the 18
    other joints in the body frame, the body's displacement and yaw from the previous frame."""
    up = np.array([0.0, 1.0, 0.0])
    floor = w[0, :, 1].min()
    frames = len(w)
    rotations = np.zeros((frames, 3, 3))
    origins = np.zeros((frames, 3))
    previous_x = np.array([-1.0, 0.0, 0.0])
    for t in range(frames):
        left, right = w[t, LEFT_ARM] - w[t, HIPS], w[t, RIGHT_ARM] - w[t, HIPS]
        ex = np.cross(np.cross(left, right), up)
        norm = np.linalg.norm(ex)
        ex = ex / norm if norm > 1e-9 else previous_x
        rotations[t] = np.stack([ex, up, np.cross(up, ex)], axis=1)
        origins[t] = [w[t, HIPS, 0], floor, w[t, HIPS, 2]]
        previous_x = ex
    out = np.zeros((frames, 58))
    out[:, 0] = w[:, HIPS, 1] - origins[:, 1]
    local = np.einsum("fji,fkj->fki", rotations, w[:, 1:] - origins[:, None, :])
    out[:, 1:55] = local.reshape(frames, -1)
    d_rotation = np.einsum("fji,fjk->fik", rotations[:-1], rotations[1:])
    d_origin = np.einsum("fji,fj->fi", rotations[:-1], origins[1:] - origins[:-1])
    out[1:, 55] = d_origin[:, 0]
    out[1:, 56] = d_origin[:, 2]
    out[1:, 57] = np.arctan2(d_rotation[:, 0, 2], d_rotation[:, 0, 0])
    return out


def frechet(a, b):
    mu_a, mu_b = a.mean(axis=0), b.mean(axis=0)
    ca, cb = np.cov(a, rowvar=False), np.cov(b, rowvar=False)
    vals, vecs = np.linalg.eigh(ca)
    root_a = vecs @ np.diag(np.sqrt(np.clip(vals, 0, None))) @ vecs.T
    vals = np.linalg.eigvalsh(root_a @ cb @ root_a)
    return float(((mu_a - mu_b) ** 2).sum() + np.trace(ca) + np.trace(cb) - 2 * np.sqrt(np.clip(vals, 0, None)).sum())


GROUPS = {"legs": LEGS, "spine_head": SPINE, "arms": ARMS, "": list(range(len(RIG)))}


def statistics(windows, features):
    """The figures of (window, floor) pairs and their standardized features."""
    out = {"windows": len(windows)}
    for group, joints in GROUPS.items():
        out["jerk_" + group if group else "jerk"] = float(np.mean([jerk(w, joints) for w, _ in windows]))
    speeds = np.array([speed(w) for w, _ in windows])
    out["speed"] = float(speeds.mean())
    per_speed = np.array([jerk(w - w[:, [HIPS]], GROUPS[""]) for w, _ in windows]) / speeds
    out["jerk_per_speed"] = {"median": float(np.median(per_speed)), "p25": float(np.percentile(per_speed, 25)),
                             "p75": float(np.percentile(per_speed, 75))}
    out["_per_speed"] = per_speed
    high = np.array([high_frequency(w) for w, _ in windows]).sum(axis=0)
    out["high_frequency_share"] = float(high[0] / high[1])
    g = np.array([ground(w, floor) for w, floor in windows]).sum(axis=0)
    out["foot_skating"], out["floating"], out["penetration"] = float(g[0] / g[1]), float(g[2] / g[4]), float(g[3] / g[4])
    half = max(1, len(features) // 2)
    out["diversity"] = float(np.mean([np.linalg.norm(features[i] - features[i + half], axis=1).mean()
                                      for i in range(len(features) - half)]))
    return out


def ratios(g, r):
    out = {k: g[k] / r[k] for k in ("jerk", "jerk_legs", "jerk_spine_head", "jerk_arms", "speed", "diversity")}
    out["jerk_per_speed"] = g["jerk_per_speed"]["median"] / r["jerk_per_speed"]["median"]
    out["jerk_per_speed_above_real_p75"] = float(np.mean(g["_per_speed"] > r["jerk_per_speed"]["p75"]))
    out["high_frequency"] = g["high_frequency_share"] / r["high_frequency_share"]
    return out


def figures(folder):
    """`mtk eval vrnn --json`'s motion figures of the files `--save FOLDER` kept."""
    folder = pathlib.Path(folder)
    def clips(name):
        return [rig_positions(f) for f in sorted((folder / name).glob("*.bvh"))]
    real = [w for p in clips("real") for w in windows_of(p)]
    train = [w for p in clips("train") for w in windows_of(p)]
    generated = [w for p in clips("generated") for w in windows_of(p, last=True)]
    long = [w for p in clips("long") for w in windows_of(p, last=True)]
    train_f = [paper_features(w) for w, _ in train]
    stacked = np.concatenate(train_f)
    mean, std = stacked.mean(axis=0), stacked.std(axis=0)
    std[~(std > 1e-8)] = 1
    standard = lambda ws: [(paper_features(w) - mean) / std for w, _ in ws]
    real_f, gen_f = standard(real), standard(generated)
    train_s = [(f - mean) / std for f in train_f]
    base = frechet(np.concatenate(real_f), np.concatenate(train_s))
    out = {"real": statistics(real, real_f), "training": statistics(train, train_s), "generated": statistics(generated, gen_f)}
    out["ratios"] = ratios(out["generated"], out["real"])
    out["ratios_to_training"] = ratios(out["generated"], out["training"])
    out["frechet"] = frechet(np.concatenate(gen_f), np.concatenate(real_f))
    out["frechet_baseline"] = base
    out["frechet_ratio"] = out["frechet"] / base
    if long:
        long_f = standard(long)
        last = statistics(long, long_f)
        out["long_horizon"] = {"last_window": last, "ratios": ratios(last, out["real"]),
                               "ratios_to_training": ratios(last, out["training"])}
        out["long_horizon"]["frechet"] = frechet(np.concatenate(long_f), np.concatenate(real_f))
        out["long_horizon"]["frechet_ratio"] = out["long_horizon"]["frechet"] / base
    for part in (out["real"], out["training"], out["generated"], out.get("long_horizon", {}).get("last_window", {})):
        part.pop("_per_speed", None)
    return out


def main(argv):
    print(json.dumps(figures(argv[1]), indent=1, sort_keys=True))


if __name__ == "__main__":
    main(sys.argv)
