"""Joint positions in (.npy and .npz, the positions importer; Clip.from_positions): positions
made by an independent FK in NumPy, solved onto a skeleton by mtk, written as BVH and read
back by NumPy again."""
import io
import struct
import zipfile
import zlib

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
SMPL22_NAMES = ["pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2", "left_ankle", "right_ankle", "spine3",
                "left_foot", "right_foot", "neck", "left_collar", "right_collar", "head", "left_shoulder", "right_shoulder", "left_elbow",
                "right_elbow", "left_wrist", "right_wrist"]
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
    assert "smoothed" not in err  # a rigid skeleton's positions are left exactly as they are
    back, names = motion_figures.positions(out)
    assert back.shape == positions.shape
    back = back[:, [names.index(n) for n in SMPL22_NAMES]]  # BVH lists joints depth first
    error = np.linalg.norm(back - positions, axis=2)
    assert error.mean() <= 0.001 and error.max() <= 0.005, (error.mean(), error.max())
    # Bone lengths: the skeleton's, constant by construction; they are the layout's.
    offsets = motion_figures.read_bvh(out)[2][[names.index(n) for n in SMPL22_NAMES]]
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
        "nan": "no position in any frame",
        "pickled": "no 'motion' array",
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
        a[:, 5] = np.nan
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


def jerk(p, fps):
    return np.linalg.norm(np.diff(p, 3, axis=0), axis=2).mean() * fps ** 3


def rotation_steps(path, joints):
    """Degrees each joint's world orientation turns between frames, read back from the BVH.
    The first 10 frames are left out: CMU's trial snaps there from its calibration pose."""
    _, world_r, names = motion_figures.world_transforms(path)
    out = {}
    for name in joints:
        r = world_r[10:, names.index(name)]
        turn = np.einsum("fji,fjk->fik", r[:-1], r[1:])
        out[name] = np.degrees(np.arccos(np.clip((np.trace(turn, axis1=1, axis2=2) - 1) / 2, -1, 1)))
    return out


def test_noisy_positions_are_smoothed_to_within_a_centimetre(sample, tmp_path):
    """1 cm of Gaussian noise per coordinate (a pose estimator's), on a real run at CMU's 120 fps."""
    clean = smpl22_positions(sample, tmp_path)
    noisy = clean + np.random.default_rng(7).normal(0, 0.01, clean.shape)
    npy = tmp_path / "noisy.npy"
    np.save(npy, noisy)
    out = tmp_path / "noisy.bvh"
    status, _, err = run_mtk("convert", npy, out, "--opt", "in.fps=120")
    assert status == 0, err
    assert "smoothed" in err and "noise of 0.0" in err, err  # estimated from the bone lengths: about 0.01
    assert "feet held still" in err, err
    back, names = motion_figures.positions(out)
    back = back[:, [names.index(n) for n in SMPL22_NAMES]]
    error = np.linalg.norm(back - clean, axis=2).mean()
    raw = np.linalg.norm(noisy - clean, axis=2).mean()
    assert error <= 0.01 < raw, (error, raw)
    assert jerk(back, 120) <= 1.5 * jerk(clean, 120), (jerk(back, 120), jerk(clean, 120))
    # Bones keep one length through the clip: the output is a skeleton.
    assert np.ptp(np.linalg.norm(back[:, 1:] - back[:, SMPL22_PARENTS[1:]], axis=2), axis=0).max() < 1e-4
    # No flipped twist: hands and feet turn smoothly, frame to frame.
    for name, steps in rotation_steps(out, ["left_wrist", "right_wrist", "left_ankle", "right_ankle"]).items():
        assert steps.max() < 15, (name, steps.max())
    # Planted feet held still (feet=auto locks them on smoothed input): where the clean run's
    # toes stand, the output's slide less than with feet=off.
    status, _, err = run_mtk("convert", npy, tmp_path / "loose.bvh", "--opt", "in.fps=120", "--opt", "in.feet=off")
    assert status == 0 and "feet held still" not in err, err
    loose, loose_names = motion_figures.positions(tmp_path / "loose.bvh")
    loose = loose[:, [loose_names.index(n) for n in SMPL22_NAMES]]

    def toe_slide(p):
        slides = []
        for toe in (10, 11):  # left_foot, right_foot
            ground = np.percentile(clean[:, toe, 1], 5) + 0.05
            speed_clean = np.linalg.norm(np.diff(clean[:, toe][:, [0, 2]], axis=0), axis=1) * 120
            planted = (speed_clean < 0.6) & (clean[:-1, toe, 1] < ground)
            slides.append(np.linalg.norm(np.diff(p[:, toe][:, [0, 2]], axis=0), axis=1)[planted] * 120)
        return np.concatenate(slides).mean()

    assert toe_slide(back) < 0.8 * toe_slide(loose), (toe_slide(back), toe_slide(loose))
    # Without smoothing the error stays the noise's.
    status, _, err = run_mtk("convert", npy, tmp_path / "raw.bvh", "--opt", "in.fps=120", "--opt", "in.smooth=off")
    assert status == 0 and "smoothed" not in err, err
    back, names = motion_figures.positions(tmp_path / "raw.bvh")
    assert np.linalg.norm(back[:, [names.index(n) for n in SMPL22_NAMES]] - clean, axis=2).mean() > 0.012


def test_missing_points_are_filled_in_time(sample, tmp_path):
    clean = smpl22_positions(sample, tmp_path)
    holed = clean.copy()
    rng = np.random.default_rng(3)
    holed[rng.random(holed.shape[:2]) < 0.05] = np.nan  # 5 % of the points
    holed[40:52, 20] = np.nan  # the left wrist for 0.1 s
    npy = tmp_path / "holed.npy"
    np.save(npy, holed)
    status, _, err = run_mtk("convert", npy, tmp_path / "holed.bvh", "--opt", "in.fps=120")
    assert status == 0, err
    missing = int(np.isnan(holed[..., 0]).sum())
    assert f"{missing} missing points" in err, err
    back, names = motion_figures.positions(tmp_path / "holed.bvh")
    error = np.linalg.norm(back[:, [names.index(n) for n in SMPL22_NAMES]] - clean, axis=2)
    assert error.mean() < 0.002 and error[40:52, 20].max() < 0.05, (error.mean(), error[40:52, 20].max())


# Each named layout's tree as its own project documents it (file column order; -1 the root;
# "pelvis"/"neck" the midpoints of the hips and the shoulders where a layout has none).
LAYOUTS = {
    "smpl24": ([-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21], {}),
    "smplh52": ([-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19]
                + [p for wrist in (20, 21) for f in range(5) for p in (wrist, 22 + (wrist - 20) * 15 + 3 * f,
                                                                        23 + (wrist - 20) * 15 + 3 * f)], {}),
    "h36m17": ([-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 9, 8, 11, 12, 8, 14, 15], {}),
    "coco17": ([18, 0, 0, 0, 0, 18, 18, 5, 6, 7, 8, 17, 17, 11, 12, 13, 14], {17: (11, 12, -1), 18: (5, 6, 17)}),
    "blazepose33": ([34, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 34, 34, 11, 12, 13, 14, 15, 16, 15, 16, 15, 16, 33, 33, 23, 24, 25, 26, 27, 28,
                     27, 28], {33: (23, 24, -1), 34: (11, 12, 33)}),
    "body25": ([1, 8, 1, 2, 3, 1, 5, 6, -1, 8, 9, 10, 8, 12, 13, 0, 0, 15, 16, 14, 14, 14, 11, 11, 11], {}),
    "kinect25": ([-1, 0, 20, 2, 20, 4, 5, 6, 20, 8, 9, 10, 0, 12, 13, 14, 0, 16, 17, 18, 1, 7, 6, 11, 10], {}),
}


def random_rotations(rng, frames, joints):
    """Smoothly varying local rotations (frames, joints, 3, 3): a random axis per joint, a sine angle."""
    axis = rng.normal(size=(joints, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    angle = 0.6 * np.sin(np.linspace(0, 3, frames)[:, None] + rng.uniform(0, 6, joints))
    k = np.zeros((joints, 3, 3))
    k[:, [2, 0, 1], [1, 2, 0]] = axis
    k[:, [1, 2, 0], [2, 0, 1]] = -axis
    return np.eye(3) + np.sin(angle)[..., None, None] * k + (1 - np.cos(angle))[..., None, None] * (k @ k)


def layout_positions(layout, frames=40, seed=0):
    """(frames, columns, 3) by NumPy FK of a random skeleton on the layout's tree; midpoint
    joints get a mirrored pair of children, so they are the midpoint the layout says."""
    parents, midpoints = LAYOUTS[layout]
    columns = len(parents)
    every = parents + [m[2] for m in midpoints.values()]
    rng = np.random.default_rng(seed)
    offsets = rng.uniform(-0.3, 0.3, (len(every), 3))
    for k, (a, b, _) in midpoints.items():
        offsets[b] = -offsets[a]
    rotations = random_rotations(rng, frames, len(every))
    world_r = np.zeros((frames, len(every), 3, 3))
    world_p = np.zeros((frames, len(every), 3))
    done = set()
    while len(done) < len(every):
        for j, p in enumerate(every):
            if j in done or (p >= 0 and p not in done):
                continue
            if p < 0:
                world_r[:, j] = rotations[:, j]
                world_p[:, j] = np.array([0, 1, 0]) + np.linspace(0, 1, frames)[:, None] * [1, 0, 0.5]
            else:
                world_r[:, j] = world_r[:, p] @ rotations[:, j]
                world_p[:, j] = world_p[:, p] + np.einsum("fij,j->fi", world_r[:, p], offsets[j])
            done.add(j)
    for k, (a, b, _) in midpoints.items():
        assert np.allclose(world_p[:, k], 0.5 * (world_p[:, a] + world_p[:, b]))
    return world_p[:, :columns]


@pytest.mark.parametrize("layout", sorted(LAYOUTS))
def test_every_layout_solves_its_own_tree(layout, tmp_path):
    positions = layout_positions(layout)
    npy = tmp_path / f"{layout}.npy"
    np.save(npy, positions)
    out = tmp_path / f"{layout}.bvh"
    status, _, err = run_mtk("convert", npy, out, "--opt", f"in.layout={layout}", "--opt", "in.fps=30")
    assert status == 0, err
    back, names = motion_figures.positions(out)
    midpoints = LAYOUTS[layout][1]
    assert len(names) == len(positions[0]) + len(midpoints)
    assert all(m in names for m in (["pelvis", "neck"] if midpoints else []))
    # Every file column comes back where it was, by the name the layout gives it.
    import mtk
    clip = mtk.Clip.from_positions(positions, layout=layout, fps=30)
    solved = clip.positions()
    # Clip.from_positions and the file give the same skeleton.
    assert np.allclose(solved[:, [clip.joint_names.index(n) for n in names]], back, atol=1e-5)
    columns = column_names(layout)
    error = np.linalg.norm(solved[:, [clip.joint_names.index(n) for n in columns]] - positions, axis=2)
    assert error.max() < 1e-9, error.max()


def column_names(layout):
    """The file columns' names, as mtk reports them: read back from a one-frame solve."""
    import mtk
    parents, midpoints = LAYOUTS[layout]
    clip = mtk.Clip.from_positions(layout_positions(layout, frames=2), layout=layout, fps=30)
    # The skeleton is the columns in depth-first order plus the midpoints; recover the file
    # order from the positions, which are distinct per column.
    p = layout_positions(layout, frames=2)[0]
    solved = clip.positions()[0]
    return [clip.joint_names[int(np.argmin(np.linalg.norm(solved - q, axis=1)))] for q in p]


def test_a_confidence_channel_marks_missing_points(tmp_path):
    positions = layout_positions("coco17", frames=30)
    confidence = np.ones(positions.shape[:2] + (1,))
    confidence[10:14, 9] = 0.1  # the left wrist, unsure for four frames
    npy = tmp_path / "coco.npy"
    np.save(npy, np.concatenate([positions, confidence], axis=2))
    out = tmp_path / "coco.bvh"
    status, _, err = run_mtk("convert", npy, out, "--opt", "in.layout=coco17", "--opt", "in.fps=30")
    assert status == 0, err
    assert "4 missing points (4 below confidence 0.3" in err, err
    # A layout without a confidence channel refuses a fourth column.
    np.save(npy, np.zeros((3, 24, 4)))
    status, _, err = run_mtk("convert", npy, out, "--opt", "in.layout=smpl24")
    assert status != 0 and "fourth channel" in err, err


def test_mtk_npz_reads_back_as_positions(sample, tmp_path):
    """mtk's own .npz export (positions, parents, joint_names, fps, metres_per_unit, up)
    reads back: the same joints at the same places, at the same rate and unit."""
    npz = tmp_path / "run.npz"
    status, _, err = run_mtk("convert", sample("09_06.bvh"), npz)
    assert status == 0, err
    out = tmp_path / "back.bvh"
    status, _, err = run_mtk("convert", npz, out)
    assert status == 0, err
    assert "taken at" not in err  # the archive's own fps
    with np.load(npz) as arrays:
        positions, names_in = arrays["positions"], list(arrays["joint_names"])
        fps = float(arrays["fps"])
    back, names = motion_figures.positions(out)
    back = back[:, [names.index(n) for n in names_in]]
    scale = motion_figures.read_bvh(out)[2]  # offsets, for the unit check below
    assert np.abs(back - positions).max() < 1e-4 * np.abs(positions).max()
    assert abs(motion_figures.read_bvh(out)[5] - 1 / fps) < 1e-9 and scale.shape[0] == len(names)
    status, info, _ = run_mtk("info", npz)
    assert "format:      positions" in info and "120 fps" in info


def test_clip_from_positions_takes_any_parent_order():
    import mtk
    # A chain given leaf first: 2 -> 0 -> 1 (root 2).
    positions = np.array([[[0.0, 1, 0], [0, 1.5, 0], [0, 0.5, 0]], [[0.1, 1, 0], [0.1, 1.4, 0.3], [0.1, 0.5, 0]]])  # bones of 0.5 in both
    clip = mtk.Clip.from_positions(positions, parents=[2, 0, -1], joint_names=["mid", "tip", "root"], fps=25)
    assert clip.joint_names == ["root", "mid", "tip"] and clip.fps == 25
    assert np.allclose(clip.positions(), positions[:, [2, 0, 1]])
    with pytest.raises(mtk.BadInputError, match="both have no parent"):
        mtk.Clip.from_positions(positions, parents=[-1, 0, -1], joint_names=["a", "b", "c"])
    with pytest.raises(mtk.BadInputError, match="one tree"):
        mtk.Clip.from_positions(positions, parents=[1, 0, -1], joint_names=["a", "b", "c"])
    with pytest.raises(mtk.UsageError, match="together"):
        mtk.Clip.from_positions(positions, parents=[2, 0, -1])


def npz_bytes(**arrays):
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    return buffer.getvalue()


@pytest.mark.parametrize("case", ["no_positions", "parents_alone", "ambiguous", "bomb", "damaged", "budget"])
def test_bad_archives_are_refused_with_the_file_named(case, tmp_path):
    path = tmp_path / f"{case}.npz"
    args = []
    if case == "no_positions":
        path.write_bytes(npz_bytes(rotations=np.zeros((2, 3, 4))))
        wants = "no 'positions' array (it holds: rotations)"
    elif case == "parents_alone":
        path.write_bytes(npz_bytes(positions=np.zeros((2, 3, 3)), parents=np.array([-1, 0, 1])))
        wants = "without 'joint_names'"
    elif case == "ambiguous":
        path.write_bytes(npz_bytes(positions=np.zeros((2, 17, 3))))
        wants = "17 joints fit h36m17 and coco17"
    elif case == "bomb":
        # 64 MB of zeros deflate to 64 KB; the directory claims they inflate to 1 KB.
        data = zipfile.ZipFile(io.BytesIO(npz_bytes(positions=np.zeros((4, 22, 3)))))
        member = b"\x93NUMPY" + b"\0" * (64 << 20)
        stored = zlib.compressobj(9, zlib.DEFLATED, -15)
        deflated = stored.compress(member) + stored.flush()
        name = b"positions.npy"
        crc = zlib.crc32(member)
        local = struct.pack("<IHHHHHIIIHH", 0x04034b50, 20, 0, 8, 0, 33, crc, len(deflated), 1024, len(name), 0) + name
        central = struct.pack("<IHHHHHHIIIHHHHHII", 0x02014b50, 20, 20, 0, 8, 0, 33, crc, len(deflated), 1024, len(name), 0, 0, 0, 0,
                              0, 0) + name
        end = struct.pack("<IHHHHIIH", 0x06054b50, 0, 0, 1, 1, len(central), len(local) + len(deflated), 0)
        path.write_bytes(local + deflated + central + end)
        del data
        wants = "do not inflate to the 1024 bytes"
    elif case == "damaged":
        raw = bytearray(npz_bytes(positions=np.arange(22 * 3 * 50, dtype=float).reshape(50, 22, 3)))
        raw[200] ^= 0xFF  # inside the deflated data
        path.write_bytes(bytes(raw))
        wants = "positions.npy"
    elif case == "budget":
        path.write_bytes(npz_bytes(positions=np.zeros((40000, 22, 3))))
        args = ["--opt", "in.max_memory=1"]
        wants = "over the memory budget"
    out = tmp_path / "out.bvh"
    status, _, err = run_mtk("convert", path, out, *args)
    assert status != 0 and wants in err and path.name in err, err
    assert "Traceback" not in err and not out.exists()


def test_mdm_results_read_sample_by_sample(sample, tmp_path):
    """MDM's results.npy: np.save of a dict (a pickle) with 'motion' (samples, 22, 3, frames)
    padded to the longest, 'lengths' and 'text'; each sample reads as its own clip."""
    run = smpl22_positions(sample, tmp_path)[::6]  # 120 fps to HumanML3D's 20
    frames = len(run)
    motion = np.zeros((2, 22, 3, frames), dtype=np.float32)
    motion[0] = run.transpose(1, 2, 0)
    motion[1, :, :, : frames - 5] = (run[5:] * [-1, 1, 1]).transpose(1, 2, 0)  # mirrored, shorter
    results = tmp_path / "results.npy"
    np.save(results, {"motion": motion, "text": ["a person runs", "a person runs, mirrored"], "lengths": np.array([frames, frames - 5]),
                      "num_samples": 2, "num_repetitions": 1}, allow_pickle=True)
    for k, expected in enumerate([run, run[5:] * [-1, 1, 1]]):
        out = tmp_path / f"sample{k}.bvh"
        status, _, err = run_mtk("convert", results, out, "--opt", f"in.sample={k}")
        assert status == 0, err
        assert f"2 samples; read sample {k}" in err and "a person runs" in err, err
        back, names = motion_figures.positions(out)
        back = back[:, [names.index(n) for n in SMPL22_NAMES]]
        assert back.shape == expected.shape  # the sample's own length, not the padding
        assert np.abs(back - expected).max() < 1e-5  # float32 in the file
        assert abs(motion_figures.read_bvh(out)[5] - 1 / 20) < 1e-6
    # Python reads them all at once, each at its own length with its prompt.
    import mtk
    clips = mtk.read_samples(results)
    assert [len(c) for c in clips] == [frames, frames - 5]
    assert [dict(c.properties)["text"] for c in clips] == ["a person runs", "a person runs, mirrored"]
    assert len(mtk.read_samples(sample("09_06.bvh"))) == 1
    status, _, err = run_mtk("convert", results, tmp_path / "none.bvh", "--opt", "in.sample=2")
    assert status != 0 and "sample 2 of 2" in err and not (tmp_path / "none.bvh").exists(), err


def test_a_pickle_that_calls_code_is_refused_and_nothing_runs(tmp_path):
    import pickle

    witness = tmp_path / "ran"

    class Payload:
        def __reduce__(self):
            import os
            return (os.system, (f"touch {witness}",))

    body = pickle.dumps({"motion": Payload()}, protocol=3)
    header = "{'descr': '|O', 'fortran_order': False, 'shape': (), }"
    header += " " * (63 - (len(header) + 10) % 64) + "\n"
    path = tmp_path / "results.npy"
    path.write_bytes(b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header.encode() + body)
    out = tmp_path / "out.bvh"
    status, _, err = run_mtk("convert", path, out)
    assert status != 0 and "results.npy" in err and "system" in err and "calls nothing" in err, err
    assert not witness.exists() and not out.exists()


# SMPL-H's kintree (the body's 22 joints, then 15 per hand: three per finger from the wrist).
SMPLH_PARENTS = LAYOUTS["smplh52"][0]


def synthetic_body_model(path, rng, vertices=60, shapes=16):
    """A body model of SMPL-H's layout (the real ones may not be shipped): a random template,
    shape directions and a joint regressor whose rows are convex weights over vertices."""
    template = rng.normal(0, 0.3, (vertices, 3)) + [0, 0.9, 0]
    shapedirs = rng.normal(0, 0.01, (vertices, 3, shapes))
    regressor = rng.random((52, vertices)) * (rng.random((52, vertices)) < 0.2)
    regressor /= regressor.sum(axis=1, keepdims=True)
    kintree = np.array([[2 ** 32 - 1] + SMPLH_PARENTS[1:], list(range(52))], dtype=np.uint32)  # as the SMPL-H files store it
    np.savez(path, v_template=template, shapedirs=shapedirs, J_regressor=regressor, kintree_table=kintree,
             weights=rng.random((vertices, 52)), f=np.zeros((1, 3), dtype=np.uint32))
    return template, shapedirs, regressor


def axis_angle_matrices(aa):
    angle = np.linalg.norm(aa, axis=-1, keepdims=True)
    axis = aa / np.maximum(angle, 1e-12)
    k = np.zeros(aa.shape[:-1] + (3, 3))
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -axis[..., 2], axis[..., 1], -axis[..., 0]
    k = k - np.swapaxes(k, -1, -2)
    s, c = np.sin(angle)[..., None], np.cos(angle)[..., None]
    return np.eye(3) + s * k + (1 - c) * (k @ k)


def test_amass_motion_on_a_body_model_matches_numpy_fk(tmp_path):
    rng = np.random.default_rng(11)
    model = tmp_path / "model.npz"
    template, shapedirs, regressor = synthetic_body_model(model, rng)
    frames = 50
    betas = rng.normal(0, 1, 16)
    t = np.linspace(0, 2, frames)[:, None]
    poses = 0.4 * np.sin(3 * t + rng.uniform(0, 6, 156))
    trans = np.concatenate([t, 0 * t, 0.1 * np.sin(t)], axis=1)
    amass = tmp_path / "walk_poses.npz"
    np.savez(amass, poses=poses, trans=trans, betas=betas, gender=np.array("female"), mocap_framerate=np.array(120.0),
             dmpls=np.zeros((frames, 8)))
    out = tmp_path / "walk.bvh"
    status, _, err = run_mtk("convert", amass, out, "--opt", f"in.body_model={model}")
    assert status == 0, err
    assert "AMASS SMPL-H motion" in err and "52 joints, 16 betas, 50 frames at 120 fps" in err, err
    # NumPy: joints from the shaped template, then FK with the root at trans + J[0].
    shaped = template + shapedirs @ betas
    rest = regressor @ shaped
    local = axis_angle_matrices(poses.reshape(frames, 52, 3))
    world_r = np.zeros((frames, 52, 3, 3))
    expected = np.zeros((frames, 52, 3))
    for j, p in enumerate(SMPLH_PARENTS):
        if p < 0:
            world_r[:, j] = local[:, j]
            expected[:, j] = trans + rest[0]
        else:
            world_r[:, j] = world_r[:, p] @ local[:, j]
            expected[:, j] = expected[:, p] + np.einsum("fij,j->fi", world_r[:, p], rest[j] - rest[p])
    import mtk
    clip = mtk.read(amass, body_model=str(model))
    assert clip.up == "z" and clip.fps == 120 and clip.joint_names[:2] == ["pelvis", "left_hip"] and clip.joint_names[22] == "left_index1"
    assert np.abs(clip.positions() - expected).max() < 1e-9
    # The file written (BVH keeps AMASS's axes): the same joints at the same places, up to
    # BVH's printed digits.
    back, names = motion_figures.positions(out)
    back = back[:, [names.index(n) for n in clip.joint_names]]
    assert np.abs(back - expected).max() < 1e-4, np.abs(back - expected).max()


@pytest.mark.parametrize("case", ["no_model", "pickle_model", "missing_key", "other_model"])
def test_amass_without_a_usable_body_model_says_what_it_needs(case, tmp_path):
    rng = np.random.default_rng(2)
    amass = tmp_path / "motion.npz"
    np.savez(amass, poses=np.zeros((4, 156)), trans=np.zeros((4, 3)), betas=np.zeros(16), gender=np.array("male"),
             mocap_framerate=np.array(60.0))
    model = tmp_path / "model.npz"
    synthetic_body_model(model, rng)
    args = []
    if case == "no_model":
        wants = "needs the SMPL-H body model of that gender"
    elif case == "pickle_model":
        args = ["--opt", f"in.body_model={tmp_path / 'model.pkl'}"]
        wants = "is a Python pickle"
    elif case == "missing_key":
        with np.load(model) as m:
            arrays = {k: m[k] for k in m.files if k != "J_regressor"}
        np.savez(model, **arrays)
        args = ["--opt", f"in.body_model={model}"]
        wants = "the body model has no 'J_regressor'"
    else:  # an SMPL (24-joint) motion on the SMPL-H model
        np.savez(amass, poses=np.zeros((4, 72)), trans=np.zeros((4, 3)), mocap_framerate=np.array(60.0))
        args = ["--opt", f"in.body_model={model}"]
        wants = "it is another model than the motion's"
    out = tmp_path / "out.bvh"
    status, _, err = run_mtk("convert", amass, out, *args)
    assert status != 0 and wants in err and ("model.npz" if case == "missing_key" else "motion.npz") in err, err
    assert "Traceback" not in err and not out.exists()


def test_amass_round_trip_keeps_poses_trans_and_shape(tmp_path):
    """AMASS in, AMASS out (--to amass): the same rotations, translation, betas, gender and rate,
    directly and through a BVH (whose Euler text keeps the rotations to 1e-6)."""
    rng = np.random.default_rng(5)
    model = tmp_path / "model.npz"
    synthetic_body_model(model, rng)
    frames = 30
    t = np.linspace(0, 1, frames)[:, None]
    poses = 0.5 * np.sin(2 * t + rng.uniform(0, 6, 156))
    trans = np.concatenate([t, 0.9 + 0 * t, 0.2 * t], axis=1)
    betas = rng.normal(0, 1, 10)
    source = tmp_path / "dance_poses.npz"
    np.savez(source, poses=poses, trans=trans, betas=betas, gender=np.array("male"), mocap_framerate=np.array(60.0))
    out = tmp_path / "back.npz"
    status, _, err = run_mtk("convert", source, out, "--to", "amass", "--opt", f"in.body_model={model}")
    assert status == 0, err
    assert "not read from AMASS" not in err, err
    with np.load(out) as back:
        assert back["poses"].shape == (frames, 156) and str(back["gender"]) == "male" and float(back["mocap_framerate"]) == 60
        assert np.allclose(back["trans"], trans, atol=1e-12) and np.allclose(back["betas"], betas, atol=1e-15)
        assert np.allclose(axis_angle_matrices(back["poses"].reshape(frames, 52, 3)), axis_angle_matrices(poses.reshape(frames, 52, 3)),
                           atol=1e-12)
    # Through a BVH, which keeps AMASS's Z up but cannot say so (in.up=z says it): the shape is
    # not in a BVH either, so mtk says so and writes the mean shape.
    bvh = tmp_path / "dance.bvh"
    status, _, err = run_mtk("convert", source, bvh, "--opt", f"in.body_model={model}")
    assert status == 0, err
    status, _, err = run_mtk("convert", bvh, out, "--to", "amass", "--opt", "in.up=z")
    assert status == 0 and "not read from AMASS" in err, err
    with np.load(out) as back:
        assert np.allclose(axis_angle_matrices(back["poses"].reshape(frames, 52, 3)), axis_angle_matrices(poses.reshape(frames, 52, 3)),
                           atol=1e-5)
        assert np.allclose(back["trans"], trans, atol=1e-5) and not back["betas"].any()


def test_amass_out_needs_the_smpl_joints(sample, tmp_path):
    out = tmp_path / "out.npz"
    status, _, err = run_mtk("convert", sample("09_06.bvh"), out, "--to", "amass")
    assert status != 0 and "no pelvis, left_hip" in err and "retarget" in err, err
    assert not out.exists()


def test_mtk_positions_csv_reads_back_with_its_hierarchy(sample, tmp_path):
    """mtk's CSV (time, <Joint>.x/.y/.z; rotations too here, skipped) and the hierarchy file
    beside it read back: the same joints at the same places, at the CSV's rate."""
    csv = tmp_path / "run.csv"
    status, _, err = run_mtk("convert", sample("09_06.bvh"), csv, "--opt", "rotations=quaternion")
    assert status == 0 and (tmp_path / "run_hierarchy.csv").exists(), err
    out = tmp_path / "back.bvh"
    status, _, err = run_mtk("convert", csv, out)
    assert status == 0 and "run_hierarchy.csv" in err, err
    source, names = motion_figures.positions(sample("09_06.bvh"))
    back, back_names = motion_figures.positions(out)
    assert back_names == names  # the same tree, in the same order
    assert np.abs(back - source).max() < 1e-5 * np.abs(source).max()  # six digits in the CSV
    assert abs(motion_figures.read_bvh(out)[5] - 1 / 120) < 1e-9
    # Without its hierarchy it needs a layout; a cell that is not a number is named by line.
    (tmp_path / "run_hierarchy.csv").unlink()
    status, _, err = run_mtk("convert", csv, tmp_path / "none.bvh")
    assert status != 0 and "no layout has 43 joints" in err and not (tmp_path / "none.bvh").exists(), err
    lines = csv.read_text().splitlines()
    fields = lines[5].split(",")
    fields[1] = "1.2.3"  # hip.x
    lines[5] = ",".join(fields)
    (tmp_path / "bad.csv").write_text("\n".join(lines) + "\n")
    status, _, err = run_mtk("convert", tmp_path / "bad.csv", tmp_path / "bad.bvh")
    assert status != 0 and "bad.csv:6" in err and "hip.x: '1.2.3' is not a number" in err, err
    assert not (tmp_path / "bad.bvh").exists()
