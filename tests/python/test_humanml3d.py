"""The HumanML3D exporter (263 features per frame): checked value by value against the
dataset's own formula (motion_representation.ipynb's process_file, written again here in
NumPy from its code) on a real clip, and against the dataset's own sample when the
HumanML3D repository has been fetched."""
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import run_mtk
from test_positions import smpl22_positions

RAW_OFFSETS = np.array([[0, 0, 0], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, -1, 0], [0, 1, 0], [0, -1, 0], [0, -1, 0],
                        [0, 1, 0], [0, 0, 1], [0, 0, 1], [0, 1, 0], [1, 0, 0], [-1, 0, 0], [0, 0, 1], [0, -1, 0], [0, -1, 0],
                        [0, -1, 0], [0, -1, 0], [0, -1, 0], [0, -1, 0]], dtype=float)
CHAINS = [[0, 2, 5, 8, 11], [0, 1, 4, 7, 10], [0, 3, 6, 9, 12, 15], [9, 14, 17, 19, 21], [9, 13, 16, 18, 20]]
PARENTS = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19]
# The target skeleton's bone lengths (sample 000021), read off the dataset's new_joints/012314.npy.
TARGET = np.array([0, 0.1030740, 0.1098834, 0.1315682, 0.3936232, 0.3901882, 0.1431902, 0.4324330, 0.4256434, 0.0573647,
                   0.1433818, 0.1494191, 0.2193600, 0.1374868, 0.1433828, 0.1030392, 0.1316140, 0.1229844, 0.2568399, 0.2630919,
                   0.2660118, 0.2698763])


def qmul(q, r):
    w0, x0, y0, z0 = np.moveaxis(q, -1, 0)
    w1, x1, y1, z1 = np.moveaxis(r, -1, 0)
    return np.stack([w0 * w1 - x0 * x1 - y0 * y1 - z0 * z1, w0 * x1 + x0 * w1 + y0 * z1 - z0 * y1,
                     w0 * y1 - x0 * z1 + y0 * w1 + z0 * x1, w0 * z1 + x0 * y1 - y0 * x1 + z0 * w1], axis=-1)


def qinv(q):
    return q * [1, -1, -1, -1]


def qrot(q, v):
    u = q[..., 1:]
    uv = np.cross(u, v)
    return v + 2 * (q[..., :1] * uv + np.cross(u, uv))


def qbetween(v0, v1):
    v = np.cross(v0, v1)
    w = np.sqrt((v0 ** 2).sum(-1, keepdims=True) * (v1 ** 2).sum(-1, keepdims=True)) + (v0 * v1).sum(-1, keepdims=True)
    q = np.concatenate([w, v], axis=-1)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def gaussian_filter1d_nearest(x, sigma):
    radius = int(4 * sigma + 0.5)
    k = np.arange(-radius, radius + 1)
    w = np.exp(-0.5 * k ** 2 / sigma ** 2)
    w /= w.sum()
    padded = np.concatenate([np.repeat(x[:1], radius, 0), x, np.repeat(x[-1:], radius, 0)])
    return np.stack([(w[:, None] * padded[i:i + 2 * radius + 1]).sum(0) for i in range(len(x))])


def ik(joints, smooth):
    """Skeleton.inverse_kinematics_np with face_joint_idx [2, 1, 17, 16] (its l_hip is 2)."""
    across = unit((joints[:, 1] - joints[:, 2]) + (joints[:, 17] - joints[:, 16]))
    forward = np.cross([0, 1, 0], across)
    if smooth:
        forward = gaussian_filter1d_nearest(forward, 20)
    forward = unit(forward)
    root = qbetween(forward, np.tile([0.0, 0, 1], (len(forward), 1)))
    root[0] = [1, 0, 0, 0]
    quat = np.zeros(joints.shape[:-1] + (4,))
    quat[:, 0] = root
    for chain in CHAINS:
        r = root
        for a, b in zip(chain[:-1], chain[1:]):
            local = qmul(qinv(r), qbetween(np.tile(RAW_OFFSETS[b], (len(joints), 1)), unit(joints[:, b] - joints[:, a])))
            quat[:, b] = local
            r = qmul(r, local)
    return quat


def fk(quat, root_pos, offsets):
    joints = np.zeros(quat.shape[:-1] + (3,))
    joints[:, 0] = root_pos
    for chain in CHAINS:
        r = quat[:, 0]
        for a, b in zip(chain[:-1], chain[1:]):
            r = qmul(r, quat[:, b])
            joints[:, b] = qrot(r, np.tile(offsets[b], (len(quat), 1))) + joints[:, a]
    return joints


def matrix(q):
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
                     2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
                     2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1).reshape(q.shape[:-1] + (3, 3))


def process_file(positions):
    """motion_representation.ipynb's process_file, feet_thre 0.002, in float64."""
    src_len = np.linalg.norm(positions[0, 1:] - positions[0, PARENTS[1:]], axis=1)
    scale = (TARGET[5] + TARGET[8]) / (src_len[4] + src_len[7])  # joints 5 and 8
    quat = ik(positions, smooth=False)
    positions = fk(quat, positions[:, 0] * scale, RAW_OFFSETS * TARGET[:, None])
    positions[:, :, 1] -= positions.min(axis=0).min(axis=0)[1]
    first = positions[0].copy()
    positions = positions - first[0] * [1, 0, 1]
    across = unit((first[2] - first[1]) + (first[17] - first[16]))
    forward = unit(np.cross([0, 1, 0], across))
    face = qbetween(forward[None], np.array([[0.0, 0, 1]]))
    positions = qrot(np.broadcast_to(face, positions.shape[:-1] + (4,)), positions)
    global_positions = positions.copy()
    step = lambda j: ((positions[1:, j] - positions[:-1, j]) ** 2).sum(-1)  # noqa: E731
    feet_l = np.stack([step(7), step(10)], 1) < 0.002
    feet_r = np.stack([step(8), step(11)], 1) < 0.002
    quat = ik(positions, smooth=True)
    m = matrix(quat)
    cont6d = np.concatenate([m[..., 0], m[..., 1]], axis=-1)
    r_rot = quat[:, 0]
    velocity = qrot(r_rot[1:], positions[1:, 0] - positions[:-1, 0])
    r_velocity = qmul(r_rot[1:], qinv(r_rot[:-1]))
    local = positions.copy()
    local[..., 0] -= local[:, 0:1, 0]
    local[..., 2] -= local[:, 0:1, 2]
    local = qrot(np.repeat(r_rot[:, None], 22, axis=1), local)
    root_data = np.concatenate([np.arcsin(r_velocity[:, 2:3]), velocity[:, [0, 2]], local[:-1, 0, 1:2]], axis=-1)
    local_vel = qrot(np.repeat(r_rot[:-1, None], 22, axis=1), global_positions[1:] - global_positions[:-1])
    return np.concatenate([root_data, local[:-1, 1:].reshape(len(local) - 1, -1), cont6d[:-1, 1:].reshape(len(local) - 1, -1),
                           local_vel.reshape(len(local) - 1, -1), feet_l, feet_r], axis=-1)


def test_features_follow_the_datasets_formula_on_a_real_clip(sample, tmp_path):
    """A real run (CMU 09_06) on an SMPL-shaped skeleton, at 20 fps: mtk reads the positions,
    solves them onto a skeleton and writes the features; NumPy computes them from the same
    positions by the dataset's formula."""
    positions = smpl22_positions(sample, tmp_path)[::6]
    npy = tmp_path / "run20.npy"
    np.save(npy, positions)
    out = tmp_path / "run20_features.npy"
    status, _, err = run_mtk("convert", npy, out, "--to", "humanml3d")
    assert status == 0, err
    features = np.load(out)
    assert features.dtype == np.float32 and features.shape == (len(positions) - 1, 263)
    expected = process_file(positions)
    assert np.abs(features - expected).max() < 1e-4, np.abs(features - expected).max(axis=0).argmax()
    assert features[:, -4:].sum() > 0  # the run's feet touch down
    # The clip at another rate is taken at 20 fps first.
    status, _, err = run_mtk("convert", npy, tmp_path / "at30.npy", "--to", "humanml3d", "--opt", "in.fps=30")
    assert status == 0, err
    assert len(np.load(tmp_path / "at30.npy")) == round((len(positions) - 1) * 20 / 30)


HUMANML3D_REPO = Path(os.environ.get("MTK_HUMANML3D_REPO", "/work/.mirror/EricGuo5513+HumanML3D/repo"))


def git_blob(path):
    return subprocess.run(["git", "--git-dir", str(HUMANML3D_REPO), "show", f"HEAD:{path}"], capture_output=True, check=True).stdout


@pytest.mark.skipif(not HUMANML3D_REPO.exists(), reason="the HumanML3D repository is not fetched here")
def test_features_match_the_datasets_own_sample(tmp_path):
    """The dataset ships one clip's joints (new_joints/012314.npy) and its features
    (new_joint_vecs/012314.npy). mtk, from the joints, gives the features; the rows whose
    smoothing window (a Gaussian of 20 frames, 80 each side) stays inside the 170 frames
    shipped are equal to float32 precision (the dataset computed them on 171 frames)."""
    (tmp_path / "joints.npy").write_bytes(git_blob("HumanML3D/new_joints/012314.npy"))
    (tmp_path / "vecs.npy").write_bytes(git_blob("HumanML3D/new_joint_vecs/012314.npy"))
    out = tmp_path / "mine.npy"
    status, _, err = run_mtk("convert", tmp_path / "joints.npy", out, "--to", "humanml3d")
    assert status == 0, err
    mine, theirs = np.load(out), np.load(tmp_path / "vecs.npy")
    assert mine.shape == (169, 263) and theirs.shape == (170, 263)
    assert np.abs(mine[:90] - theirs[:90]).max() < 2e-5
    assert np.abs(mine - theirs[:169]).max() < 0.05


def test_a_clip_off_the_smpl_rig_is_refused_with_the_joints_named(sample, tmp_path):
    out = tmp_path / "features.npy"
    status, _, err = run_mtk("convert", sample("09_06.bvh"), out, "--to", "humanml3d")
    assert status != 0 and "no pelvis, left_hip" in err and "retarget" in err, err
    assert not out.exists()


def test_a_clip_with_no_facing_direction_is_refused(tmp_path):
    npy = tmp_path / "collapsed.npy"
    np.save(npy, np.zeros((5, 22, 3)))  # every joint at one point: no bone has a direction
    out = tmp_path / "features.npy"
    status, _, err = run_mtk("convert", npy, out, "--to", "humanml3d")
    assert status != 0 and "not defined for this clip" in err and "collapsed.npy" in err, err
    assert not out.exists()
