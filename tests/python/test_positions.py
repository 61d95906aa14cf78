"""Joint positions in (.npy, the positions importer): positions made by an independent FK in
NumPy, solved onto a skeleton by mtk, written as BVH and read back by NumPy again."""
import numpy as np
import pytest

from conftest import run_mtk
from test_steer import motion_figures

SMPL22_PARENTS = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19]
# A T-pose of SMPL's first 22 joints, metres, Y up, facing +Z (left is +X).
SMPL22_OFFSETS = np.array([
    [0, 0.93, 0], [0.06, -0.09, 0], [-0.06, -0.09, 0], [0, 0.11, -0.02], [0.04, -0.38, 0], [-0.04, -0.38, 0],
    [0, 0.14, 0.01], [-0.01, -0.40, -0.04], [0.01, -0.40, -0.04], [0, 0.06, 0.02], [0.02, -0.06, 0.12], [-0.02, -0.06, 0.12],
    [0, 0.21, -0.03], [0.08, 0.12, -0.01], [-0.08, 0.12, -0.01], [0, 0.09, 0.05], [0.12, 0.05, -0.02], [-0.12, 0.05, -0.02],
    [0.26, -0.01, -0.03], [-0.26, -0.01, -0.03], [0.25, 0.01, 0.0], [-0.25, 0.01, 0.0]])
# Which joint of the daz conversion of CMU 09_06 lends each SMPL joint its local rotation.
DAZ_FOR_SMPL22 = ["hip", "lThigh", "rThigh", "abdomen", "lShin", "rShin", "chest", "lFoot", "rFoot", "chest", "lFoot", "rFoot",
                  "neck", "lCollar", "rCollar", "head", "lShldr", "rShldr", "lForeArm", "rForeArm", "lHand", "rHand"]


def smpl22_positions(sample, tmp_path):
    """(frames, 22, 3): real rotations (CMU 09_06, a run) on an SMPL-shaped skeleton, by NumPy FK."""
    metres = tmp_path / "run_m.bvh"
    status, _, err = run_mtk("convert", sample("09_06.bvh"), metres, "--filter", "units:to=m")
    assert status == 0, err
    world_p, world_r, names = motion_figures.world_transforms(metres)
    parents = motion_figures.read_bvh(metres)[1]
    frames = len(world_p)
    local = []
    for name in DAZ_FOR_SMPL22:
        j = names.index(name)
        p = parents[j]
        local.append(world_r[:, j] if p < 0 else np.einsum("fji,fjk->fik", world_r[:, p], world_r[:, j]))
    r = np.zeros((frames, 22, 3, 3))
    out = np.zeros((frames, 22, 3))
    for k, parent in enumerate(SMPL22_PARENTS):
        if parent < 0:
            r[:, k] = local[k]
            out[:, k] = world_p[:, names.index("hip")]
        else:
            r[:, k] = r[:, parent] @ local[k]
            out[:, k] = out[:, parent] + np.einsum("fij,j->fi", r[:, parent], SMPL22_OFFSETS[k])
    return out


def test_clean_positions_come_back_within_a_millimetre(sample, tmp_path):
    positions = smpl22_positions(sample, tmp_path)
    npy = tmp_path / "joints.npy"
    np.save(npy, positions)
    out = tmp_path / "joints.bvh"
    status, _, err = run_mtk("convert", npy, out, "--opt", "in.fps=30")
    assert status == 0, err
    assert "smpl22" in err and "solved" in err
    back, names = motion_figures.positions(out)
    assert back.shape == positions.shape
    smpl = ["pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2", "left_ankle", "right_ankle", "spine3",
            "left_foot", "right_foot", "neck", "left_collar", "right_collar", "head", "left_shoulder", "right_shoulder", "left_elbow",
            "right_elbow", "left_wrist", "right_wrist"]
    back = back[:, [names.index(n) for n in smpl]]  # BVH lists joints depth first
    error = np.linalg.norm(back - positions, axis=2)
    assert error.mean() <= 0.001 and error.max() <= 0.005, (error.mean(), error.max())
    # Bone lengths: the skeleton's, constant by construction; they are the layout's.
    offsets = motion_figures.read_bvh(out)[2][[names.index(n) for n in smpl]]
    assert np.allclose(np.linalg.norm(offsets[1:], axis=1), np.linalg.norm(SMPL22_OFFSETS[1:], axis=1), atol=1e-5)
    # The frame rate asked for, and the layout's own (HumanML3D's 20) without it.
    assert abs(motion_figures.read_bvh(out)[5] - 1 / 30) < 1e-6
    status, _, err = run_mtk("convert", npy, tmp_path / "at20.bvh")
    assert status == 0 and "20 fps" in err, err
    assert abs(motion_figures.read_bvh(tmp_path / "at20.bvh")[5] - 1 / 20) < 1e-6


def write_npy_header(path, descr, shape, fortran=False, payload=b""):
    header = "{'descr': '%s', 'fortran_order': %s, 'shape': %s, }" % (descr, fortran, shape)
    header += " " * (63 - (len(header) + 10) % 64) + "\n"
    path.write_bytes(b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header.encode() + payload)


@pytest.mark.parametrize("case", ["two_columns", "thirteen_joints", "nan", "pickled", "fortran", "short", "unknown_layout"])
def test_bad_positions_are_refused_with_the_file_named(case, tmp_path):
    path = tmp_path / f"{case}.npy"
    wants = {
        "two_columns": "(frames, joints, 3)",
        "thirteen_joints": "no layout has 13 joints",
        "nan": "not a finite position",
        "pickled": "never unpickles",
        "fortran": "Fortran order",
        "short": "needs",
        "unknown_layout": "unknown layout",
    }[case]
    args = []
    if case == "two_columns":
        np.save(path, np.zeros((4, 22, 2)))
    elif case == "thirteen_joints":
        np.save(path, np.zeros((4, 13, 3)))
    elif case == "nan":
        a = np.random.default_rng(1).normal(size=(4, 22, 3))
        a[2, 5] = np.nan
        np.save(path, a)
    elif case == "pickled":
        np.save(path, np.array([{"motion": 1}], dtype=object), allow_pickle=True)
    elif case == "fortran":
        np.save(path, np.asfortranarray(np.zeros((4, 22, 3))))
    elif case == "short":
        write_npy_header(path, "<f8", (4, 22, 3), payload=b"\0" * 100)
    elif case == "unknown_layout":
        np.save(path, np.zeros((4, 22, 3)))
        args = ["--opt", "in.layout=coco99"]
    out = tmp_path / "out.bvh"
    status, _, err = run_mtk("convert", path, out, *args)
    assert status != 0 and wants in err and path.name in err, err
    assert not out.exists()
