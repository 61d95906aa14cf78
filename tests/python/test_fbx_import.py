"""mtk's own FBX importer, checked from outside: every transform term on small ASCII files
whose answer NumPy computes from the FBX SDK's formula, curves (linear, constant, cubic with
weighted user tangents) against a NumPy Bezier, the reference values other applications
give for real Maya and MotionBuilder curves, takes, the files of mtk's own writer and of
Blender, and bad files."""
import io
import json
import os
import pathlib
import shutil
import subprocess
import tarfile
import warnings

import numpy as np
import pytest

import mtk
from conftest import SOURCE, run_mtk

TICKS = 46186158000
DATA = SOURCE / "tests" / "data" / "fbx"


# ---------------------------------------------------------------------------------------
# A small ASCII FBX writer for the tests, and the FBX SDK's transform in NumPy.

def _vec(v):
    return ",".join(repr(float(x)) for x in v)


def fbx_text(models, curves=(), stacks=(("Take 001", 0.0, 1.0),), fps_mode=11, unit=1.0, axes=(1, 1, 2, 1, 0, 1), current=None,
             extra_objects=(), extra_links=()):
    """models: (id, name, type, parent id or 0, {property: value}); curves: (stack index,
    model id, property, component, times s, values, flags, data (4 floats per key)).
    Times in seconds; TimeMode 11 is 24 fps."""
    up, up_sign, front, front_sign, coord, coord_sign = axes
    out = ["; FBX 7.4.0 project file", "FBXHeaderExtension:  {", "\tFBXVersion: 7400", "}",
           "GlobalSettings:  {", "\tProperties70:  {",
           f'\t\tP: "UpAxis", "int", "Integer", "",{up}', f'\t\tP: "UpAxisSign", "int", "Integer", "",{up_sign}',
           f'\t\tP: "FrontAxis", "int", "Integer", "",{front}', f'\t\tP: "FrontAxisSign", "int", "Integer", "",{front_sign}',
           f'\t\tP: "CoordAxis", "int", "Integer", "",{coord}', f'\t\tP: "CoordAxisSign", "int", "Integer", "",{coord_sign}',
           f'\t\tP: "UnitScaleFactor", "double", "Number", "",{unit!r}', f'\t\tP: "TimeMode", "enum", "", "",{fps_mode}',
           "\t}", "}", "Objects:  {"]
    links = []
    for mid, name, kind, parent, props in models:
        out.append(f'\tModel: {mid}, "Model::{name}", "{kind}" {{')
        out.append("\t\tProperties70:  {")
        for key, value in props.items():
            if isinstance(value, (int, float)):
                out.append(f'\t\t\tP: "{key}", "enum", "", "",{value}')
            else:
                out.append(f'\t\t\tP: "{key}", "Vector3D", "Vector", "A",{_vec(value)}')
        out.append("\t\t}")
        out.append("\t}")
        links.append(f'\tC: "OO",{mid},{parent}')
    next_id = 900000
    for s, (name, start, stop) in enumerate(stacks):
        out += [f'\tAnimationStack: {800000 + s}, "AnimStack::{name}", "" {{', "\t\tProperties70:  {",
                f'\t\t\tP: "LocalStart", "KTime", "Time", "",{round(start * TICKS)}',
                f'\t\t\tP: "LocalStop", "KTime", "Time", "",{round(stop * TICKS)}', "\t\t}", "\t}",
                f'\tAnimationLayer: {810000 + s}, "AnimLayer::Base", "" {{', "\t}"]
        links.append(f'\tC: "OO",{810000 + s},{800000 + s}')
    nodes = {}
    for stack, mid, prop, component, times, values, flags, data in curves:
        key = (stack, mid, prop)
        if key not in nodes:
            nodes[key] = next_id
            next_id += 1
            out += [f'\tAnimationCurveNode: {nodes[key]}, "AnimCurveNode::x", "" {{', "\t}"]
            links.append(f'\tC: "OO",{nodes[key]},{810000 + stack}')
            links.append(f'\tC: "OP",{nodes[key]},{mid}, "{prop}"')
        cid = next_id
        next_id += 1
        bits = np.asarray(data, dtype=np.float32).view(np.int32)
        out += [f'\tAnimationCurve: {cid}, "AnimCurve::", "" {{', "\t\tDefault: 0", "\t\tKeyVer: 4009",
                f"\t\tKeyTime: *{len(times)} {{", "\t\t\ta: " + ",".join(str(round(t * TICKS)) for t in times), "\t\t}",
                f"\t\tKeyValueFloat: *{len(values)} {{", "\t\t\ta: " + ",".join(repr(float(v)) for v in values), "\t\t}",
                f"\t\tKeyAttrFlags: *{len(flags)} {{", "\t\t\ta: " + ",".join(str(f) for f in flags), "\t\t}",
                f"\t\tKeyAttrDataFloat: *{len(bits)} {{", "\t\t\ta: " + ",".join(str(int(b)) for b in bits), "\t\t}",
                f"\t\tKeyAttrRefCount: *{len(flags)} {{", "\t\t\ta: " + ",".join("1" for _ in flags), "\t\t}", "\t}"]
        links.append(f'\tC: "OP",{cid},{nodes[key]}, "d|{"XYZ"[component]}"')
    out += list(extra_objects)
    links += list(extra_links)
    out.append("}")
    if current:
        out += ["Takes:  {", f'\tCurrent: "{current}"', "}"]
    out += ["Connections:  {"] + links + ["}"]
    return "\n".join(out) + "\n"


def rot(axis, degrees):
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    m = np.eye(4)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def euler(v, order=0):
    """FBX RotationOrder: 0 XYZ ... 5 ZYX, named by the axis applied first."""
    names = ["XYZ", "XZY", "YZX", "YXZ", "ZXY", "ZYX"][order]
    m = np.eye(4)
    for axis in names:  # the first named axis is applied first: rightmost
        k = "XYZ".index(axis)
        m = rot(k, v[k]) @ m
    return m


def translate(v):
    m = np.eye(4)
    m[:3, 3] = v
    return m


def scale(v):
    return np.diag([*v, 1.0])


def local_matrix(p):
    g = lambda k, d=(0, 0, 0): np.asarray(p.get(k, d), dtype=float)
    r = euler(g("Lcl Rotation"), int(p.get("RotationOrder", 0)))
    return (translate(g("Lcl Translation")) @ translate(g("RotationOffset")) @ translate(g("RotationPivot"))
            @ euler(g("PreRotation")) @ r @ np.linalg.inv(euler(g("PostRotation"))) @ translate(-g("RotationPivot"))
            @ translate(g("ScalingOffset")) @ translate(g("ScalingPivot")) @ scale(g("Lcl Scaling", (1, 1, 1)))
            @ translate(-g("ScalingPivot")))


def world_positions(models):
    """The FBX SDK's world transform of each model (InheritType 1: the plain product)."""
    world = {0: np.eye(4)}
    out = {}
    for mid, name, kind, parent, props in models:
        world[mid] = world[parent] @ local_matrix(props)
        out[name] = world[mid][:3, 3]
    return out


def write(tmp_path, text, name="scene.fbx"):
    path = tmp_path / name
    path.write_text(text)
    return path


# ---------------------------------------------------------------------------------------
# Transforms

CHAIN = [
    (1, "hips", "LimbNode", 0, {"Lcl Translation": (10, 90, -5), "Lcl Rotation": (20, -35, 50), "RotationOrder": 4,
                                "PreRotation": (-90, 0, 15), "PostRotation": (5, 10, -20),
                                "RotationOffset": (1, 2, 3), "RotationPivot": (0.5, -1, 2),
                                "ScalingOffset": (-2, 1, 0.5), "ScalingPivot": (1, 1, -1), "Lcl Scaling": (1.5, 1.5, 1.5)}),
    (2, "spine", "LimbNode", 1, {"Lcl Translation": (0, 12, 1), "Lcl Rotation": (10, 0, -30), "RotationOrder": 2,
                                 "PreRotation": (0, 45, 0)}),
    (3, "head", "LimbNode", 2, {"Lcl Translation": (0, 20, 0), "Lcl Rotation": (0, 70, 5), "RotationOrder": 5}),
    (4, "head_end", "LimbNode", 3, {"Lcl Translation": (0, 9, 0)}),
]


def test_every_transform_term_places_the_joints_where_the_fbx_formula_does(tmp_path):
    path = write(tmp_path, fbx_text(CHAIN, stacks=()))
    clip = mtk.read(path)
    expected = world_positions(CHAIN)
    got = clip.positions()[0]
    for name in ("hips", "spine", "head"):
        np.testing.assert_allclose(got[clip.joint_index(name)], expected[name], atol=1e-9, err_msg=name)
    # The leaf "_end" model becomes the head's end site, at the place the formula gives.
    assert "head_end" not in clip.joint_names
    assert clip.source_format == "fbx" and clip.unit == "cm"


def test_units_and_a_z_up_axis_system_come_to_y_up_in_the_files_unit(tmp_path):
    # 3ds Max's axes (Z up, front -Y) in inches: the clip is Y up, in inches.
    path = write(tmp_path, fbx_text(CHAIN, stacks=(), unit=2.54, axes=(2, 1, 1, -1, 0, 1)))
    clip = mtk.read(path)
    assert clip.up == "y" and clip.metres_per_unit == pytest.approx(0.0254) and clip.unit == "in"
    to_y_up = np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], dtype=float)
    expected = world_positions(CHAIN)
    for name in ("hips", "spine", "head"):
        np.testing.assert_allclose(clip.positions()[0][clip.joint_index(name)], to_y_up @ expected[name], atol=1e-9)


def test_a_scaled_parent_moves_its_children_and_a_static_null_is_folded_away(tmp_path):
    models = [(9, "Armature", "Null", 0, {"Lcl Rotation": (-90, 0, 0), "Lcl Scaling": (100, 100, 100)}),
              (1, "hips", "LimbNode", 9, {"Lcl Translation": (0.1, 0.9, 0)}),
              (2, "knee", "LimbNode", 1, {"Lcl Translation": (0, -0.45, 0.02), "Lcl Rotation": (30, 0, 0)}),
              (3, "ankle", "LimbNode", 2, {"Lcl Translation": (0, -0.42, 0)})]
    clip = mtk.read(write(tmp_path, fbx_text(models, stacks=())))
    assert clip.joint_names == ["hips", "knee", "ankle"]  # the Null's transform is in the hips'
    expected = world_positions(models)
    for name in clip.joint_names:
        np.testing.assert_allclose(clip.positions()[0][clip.joint_index(name)], expected[name], atol=1e-9)


# ---------------------------------------------------------------------------------------
# Curves

LINEAR, CONSTANT, CUBIC_USER = 0x4, 0x2, 0x8 | 0x400


def bezier(p0, p1, p2, p3, x):
    """y at time x on the Bezier of (time, value) control points, as the FBX SDK evaluates."""
    out = []
    for t in x:
        coefficients = [-p0[0] + 3 * p1[0] - 3 * p2[0] + p3[0], 3 * p0[0] - 6 * p1[0] + 3 * p2[0], -3 * p0[0] + 3 * p1[0], p0[0] - t]
        roots = np.roots(coefficients)
        s = [r.real for r in roots if abs(r.imag) < 1e-9 and -1e-9 <= r.real <= 1 + 1e-9][0]
        out.append((1 - s) ** 3 * p0[1] + 3 * (1 - s) ** 2 * s * p1[1] + 3 * (1 - s) * s ** 2 * p2[1] + s ** 3 * p3[1])
    return np.array(out)


def test_linear_constant_and_weighted_cubic_keys_evaluate_as_the_sdk_does(tmp_path):
    models = [(1, "root", "LimbNode", 0, {})]
    weights = np.array([int(0.25 * 10000) | (int(0.5 * 10000) << 16)], dtype=np.int32).view(np.float32)[0]
    curves = [
        # x: linear 0 -> 12 over 0.5 s, then constant (held) 12 until a jump to 3 at 1 s.
        (0, 1, "Lcl Translation", 0, [0, 0.5, 1.0], [0, 12, 3], [LINEAR, CONSTANT, LINEAR], [0, 0, 0, 0] * 3),
        # y: one cubic segment, user slopes 30/s out of the first key and -5/s into the second,
        # weights 0.25 (out) and 0.5 (in).
        (0, 1, "Lcl Translation", 1, [0, 1.0], [0, 10], [CUBIC_USER | 0x1000000 | 0x2000000, LINEAR], [30, -5, weights, 0, 0, 0, 0, 0]),
    ]
    clip = mtk.read(write(tmp_path, fbx_text(models, curves)))
    assert len(clip) == 25 and clip.fps == 24
    x = clip.positions()[:, 0, 0]
    y = clip.positions()[:, 0, 1]
    t = np.arange(25) / 24
    np.testing.assert_allclose(x, np.where(t <= 0.5, 24 * t, np.where(t < 1 - 1e-9, 12, 3)), atol=1e-6)
    expected = bezier((0, 0), (0.25, 30 * 0.25), (1 - 0.5, 10 + 5 * 0.5), (1, 10), t)
    np.testing.assert_allclose(y, expected, atol=1e-6)


def _reference_curve(path, reference, first):
    clip = mtk.read(path, fps=24)
    x = clip.positions()[:, clip.joint_index("pCube1"), 0]
    ref = np.array(reference[first:first + len(x)])
    return x[:len(ref)], ref


# ufbx's reference values: pCube1's X translation at 24 fps as Maya and MotionBuilder give it.
MAYA_INTERPOLATION = [
    -8.653366, -8.602998, -8.464664, -8.257528, -8.00075, -7.713489, -7.414906, -7.124163, -6.86042,
    -6.642837, -6.490576, -6.388305, -6.306414, -6.242637, -6.19471, -6.160368, -6.137348, -6.123385,
    -6.116215, -6.113573, -6.113196, -5.969524, -5.825851, -5.682179, -5.538507, -5.394835, -5.251163,
    -5.107491, -4.963819, -4.820146, -4.676474, -4.532802, -4.38913, -4.245458, -4.101785, -3.958113, -4.1529,
    -4.347686, -4.542472, -4.737258, -4.932045, -5.126832, -5.321618, -5.516404, -5.71119, -5.905977, -5.767788,
    -5.315578, -4.954943, -4.83559, -4.856855, -4.960766, -5.118543, -4.976541, -4.885909, -4.865979, -4.93845,
    -5.099224, -5.270246, -5.359269, -5.349404, -5.261964, -5.118543, -5.264501, -5.33535, -5.285445, -5.058857,
    -4.69383, -4.357775, -4.124978, -3.981697, -3.904232, -3.875225, -3.875225, -3.875225, -3.875225, -3.875225,
    -3.875225, -3.875225, -2.942738, -2.942738, -2.942738, -2.942738, -2.942738, -2.942738, -2.942738, -2.942738,
    -2.942738, -1.243537, -1.243537, -1.243537, -1.243537, -1.243537, -1.243537, -1.243537, 5.603338]
MOTIONBUILDER_TCB = [
    0.000000, -0.839699, -2.648148, -4.546875, -5.657407, -5.101273, -2.000000, -1.805556, -1.222222,
    -0.250000, 1.111111, 2.861111, 5.000000, 6.862268, 7.870370, 8.156250, 7.851851, 7.089120,
    6.000000, 4.716435, 3.370370, 2.093750, 1.018518, 0.276620, 0.000000, 2.407407, 3.481481,
    4.000000, 4.740741, 6.481482, 10.000000, 7.193704, 5.340741, 4.290000, 3.890371, 3.990741,
    4.440001, 5.087037, 5.780741, 6.370000, 6.703704, 6.630741, 6.000000, 4.702963, 2.951704,
    1.076000, -0.594370, -1.729629, -2.000000, -0.186167, 2.875667, 4.000000, 3.947917, 2.680556,
    0.875000, -0.791667, -1.642361, -1.000000, -0.069444, 2.354167, 4.000000]


@pytest.mark.parametrize("name", ["maya_interpolation_modes_7500_binary.fbx", "maya_interpolation_modes_7500_ascii.fbx",
                                  "maya_interpolation_modes_6100_binary.fbx", "maya_interpolation_modes_6100_ascii.fbx"])
def test_maya_cubic_linear_and_stepped_keys_match_mayas_values(name):
    # FBX 7 curves and FBX 6 takes (a key list of time, value, mode, parameters) alike.
    # The take starts at frame 1. ufbx samples just after each frame time, so on the two
    # frames that sit exactly on a "constant next" key it has already stepped; mtk gives the
    # key's own value there, as a key's time should.
    x, ref = _reference_curve(DATA / name, MAYA_INTERPOLATION, 0)
    on_step_keys = np.zeros(len(x), bool)
    on_step_keys[[88, 95]] = True
    assert np.abs(x - ref)[~on_step_keys].max() < 1e-3
    assert np.abs(x - ref)[on_step_keys].min() > 0.5


def test_motionbuilder_tcb_keys_match_motionbuilders_values():
    x, ref = _reference_curve(DATA / "motionbuilder_tangent_tcb_7700_ascii.fbx", MOTIONBUILDER_TCB, 0)
    assert len(x) == len(ref) and np.abs(x - ref).max() < 1e-3


# ---------------------------------------------------------------------------------------
# Takes

def two_takes(tmp_path, current=None):
    models = [(1, "root", "LimbNode", 0, {})]
    curves = [(0, 1, "Lcl Translation", 0, [0, 1], [0, 24], [LINEAR, LINEAR], [0, 0, 0, 0] * 2),
              (1, 1, "Lcl Translation", 0, [0, 0.5], [0, -100], [LINEAR, LINEAR], [0, 0, 0, 0] * 2)]
    return write(tmp_path, fbx_text(models, curves, stacks=(("Walk", 0, 1), ("Run", 0, 0.5)), current=current))


def test_a_take_is_chosen_by_name_and_listed(tmp_path, cli):
    path = two_takes(tmp_path)
    walk, run = mtk.read(path), mtk.read(path, take="Run")
    assert (len(walk), walk.name) == (25, "Walk") and (len(run), run.name) == (13, "Run")
    assert run.positions()[-1, 0, 0] == pytest.approx(-100)
    assert "Walk (1 s), Run (0.5 s)" in cli("info", path)
    # The take the file was saved with is the default.
    assert mtk.read(two_takes(tmp_path, current="Run")).name == "Run"
    status, out, err = run_mtk("convert", path, tmp_path / "out.bvh", "--opt", "take=Jump")
    assert status != 0 and "take 'Jump' is not in the file" in err and "'Walk', 'Run'" in err
    assert not (tmp_path / "out.bvh").exists()


# ---------------------------------------------------------------------------------------
# Real writers: mtk's own, and Blender

def world_metres(clip):
    p = clip.positions() * clip.metres_per_unit
    return p if clip.up == "y" else p @ np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], dtype=float).T


def compare(source, back):
    names = [n for n in source.joint_names if n in back.joint_names]
    a = world_metres(source)[:, [source.joint_index(n) for n in names]]
    b = world_metres(back)[:, [back.joint_index(n) for n in names]]
    assert a.shape == b.shape, (a.shape, b.shape)
    height = np.ptp(a[0, :, 1])
    return names, np.linalg.norm(a - b, axis=-1).max() / height


@pytest.mark.parametrize("fmt", ["binary", "ascii"])
@pytest.mark.parametrize("name,options", [("09_06.bvh", {}), ("09_06.bvh", {"up": "z"}), ("07_01.amc", {})])
def test_mtks_own_fbx_reads_back_at_every_joint_and_frame(tmp_path, sample, cli, fmt, name, options):
    source = mtk.read(sample(name), **options)
    out = tmp_path / "back.fbx"
    cli("convert", sample(name), out, "--opt", f"format={fmt}", *sum((["--opt", f"{k}={v}"] for k, v in options.items()), []))
    back = mtk.read(out)
    names, error = compare(source, back)
    assert len(names) == len(source.joint_names) and len(back) == len(source) and back.fps == pytest.approx(source.fps)
    assert error < 1e-6, error  # the writer's curves hold floats


def blender_fbx(tmp_path, source, simplify):
    if not shutil.which("blender"):
        pytest.skip("Blender not installed (Debian package blender)")
    out = tmp_path / f"blender_{simplify}.fbx"
    script = SOURCE / "tests" / "tools" / "blender_export_fbx.py"
    subprocess.run(["blender", "-b", "--factory-startup", "--python", script, "--", source, out, str(simplify)],
                   check=True, capture_output=True, cwd=tmp_path)
    return out


def test_blenders_fbx_keeps_the_root_motion_and_every_joint(tmp_path, shared):
    # The issue's case: CMU 02_01 through Blender (scale 0.01, baked keys). Assimp loses the
    # hips' translation here; mtk's reader keeps every joint at every frame.
    bvh = shared("cmu-bvh/cgspeed-daz/02/02_01.bvh")
    source = mtk.read(bvh)
    back = mtk.read(blender_fbx(tmp_path, bvh, 0))
    names, error = compare(source, back)
    assert len(names) == len(source.joint_names) == len(back.joint_names) and len(back) == len(source)
    assert error < 1e-4, error
    travel = np.linalg.norm(world_metres(back)[-1, 0] - world_metres(back)[0, 0])
    assert travel > 2.5


@pytest.mark.parametrize("source,simplify", [("cmu-bvh/cgspeed-daz/02/02_01.bvh", 1.0), ("gltf/CesiumMan.gltf", 0.0)])
def test_blenders_fbx_reads_as_blenders_own_importer_reads_it(tmp_path, shared, source, simplify):
    # With Blender's default key reduction the file no longer holds the source exactly, and
    # a skinned glTF (CesiumMan: an armature object, bones reoriented) comes out 0.5 mm
    # from Assimp's reading of the glTF by Blender's own conversion; either way mtk's
    # evaluation of the FBX must agree with Blender's own FBX importer.
    fbx = blender_fbx(tmp_path, shared(source), simplify)
    frames = list(range(0, len(mtk.read(fbx)), 3))
    check = SOURCE / "tests" / "tools" / "blender_check.py"
    done = subprocess.run(["blender", "-b", "--factory-startup", "--python", check, "--", fbx, *map(str, frames)],
                          capture_output=True, text=True, cwd=tmp_path)
    report = json.loads(next(l for l in done.stdout.splitlines() if l.startswith("MTK_BLENDER "))[12:])
    clip = mtk.read(fbx)
    p = world_metres(clip)
    height = np.ptp(p[0, :, 1])
    worst = 0
    assert set(report["heads"]) >= set(clip.joint_names)
    for name, heads in report["heads"].items():
        if name not in clip.joint_names:
            continue
        q = p[frames, clip.joint_index(name)]
        blender = np.asarray(heads)  # Blender: Z up
        worst = max(worst, np.linalg.norm(np.stack([q[:, 0], -q[:, 2], q[:, 1]], -1) - blender, axis=-1).max())
    assert worst / height < 1e-4, worst


def test_the_bind_pose_comes_from_the_bindpose_else_the_clusters(tmp_path):
    # Two bones whose Lcl pose (bent) is not the pose they were bound in (straight, apart).
    models = [(1, "Hips", "LimbNode", 0, {"Lcl Translation": (0, 1, 0), "Lcl Rotation": (0, 0, 30)}),
              (2, "Leg", "LimbNode", 1, {"Lcl Translation": (0, -0.5, 0), "Lcl Rotation": (40, 0, 0)}),
              (3, "Foot", "LimbNode", 2, {"Lcl Translation": (0, -0.4, 0)})]
    hips_bind = translate((0.2, 1.1, 0.0)) @ rot(1, 90)
    leg_bind = translate((0.2, 0.6, 0.05)) @ rot(1, 90) @ rot(0, -10)
    leg_cluster = translate((9, 9, 9))  # the BindPose speaks for Leg: it wins
    foot_cluster = translate((0.25, 0.15, 0.1)) @ rot(1, 90)  # only a cluster speaks for Foot
    pose = ['\tPose: 700000, "Pose::BIND_POSES", "BindPose" {', '\t\tType: "BindPose"', "\t\tNbPoseNodes: 2"]
    for mid, m in ((1, hips_bind), (2, leg_bind)):
        pose += ["\t\tPoseNode:  {", f"\t\t\tNode: {mid}", "\t\t\tMatrix: *16 {",
                 "\t\t\t\ta: " + ",".join(repr(float(v)) for v in np.asarray(m).T.reshape(-1)), "\t\t\t}", "\t\t}"]
    pose.append("\t}")
    clusters, links = [], []
    for cid, mid, m in ((710000, 2, leg_cluster), (710001, 3, foot_cluster)):
        clusters += [f'\tDeformer: {cid}, "SubDeformer::", "Cluster" {{', "\t\tTransformLink: *16 {",
                     "\t\t\ta: " + ",".join(repr(float(v)) for v in np.asarray(m).T.reshape(-1)), "\t\t}", "\t}"]
        links.append(f'\tC: "OO",{mid},{cid}')
    path = tmp_path / "bound.fbx"
    path.write_text(fbx_text(models, extra_objects=pose + clusters, extra_links=links))
    bound = mtk.read(path, pose="bind")
    assert len(bound) == 1
    p = bound.positions()[0]
    np.testing.assert_allclose(p[bound.joint_index("Hips")], hips_bind[:3, 3], atol=1e-9)
    np.testing.assert_allclose(p[bound.joint_index("Leg")], leg_bind[:3, 3], atol=1e-9)
    np.testing.assert_allclose(p[bound.joint_index("Foot")], foot_cluster[:3, 3], atol=1e-9)
    world = bound.rotations(space="world", order="wxyz")[0]
    for name, m in (("Hips", hips_bind), ("Leg", leg_bind)):
        w, x, y, z = world[bound.joint_index(name)]
        r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        np.testing.assert_allclose(r, m[:3, :3], atol=1e-9)
    # The take is the Lcl pose, elsewhere.
    assert np.linalg.norm(mtk.read(path).positions()[0, 1] - leg_bind[:3, 3]) > 0.05
    plain = tmp_path / "plain.fbx"
    plain.write_text(fbx_text(models))
    status, _, err = run_mtk("info", plain, "--opt", "pose=bind")
    assert status != 0 and "no bind pose in this file (no BindPose and no skin clusters)" in err


def test_blenders_bind_pose_is_blenders_rest_pose(tmp_path, shared):
    # CesiumMan through Blender: the armature's rest pose, as Blender's own FBX importer
    # rebuilds it from the file, is where mtk's --opt pose=bind puts every bone.
    fbx = blender_fbx(tmp_path, shared("gltf/CesiumMan.gltf"), 0.0)
    check = SOURCE / "tests" / "tools" / "blender_check.py"
    done = subprocess.run(["blender", "-b", "--factory-startup", "--python", check, "--", fbx],
                          capture_output=True, text=True, cwd=tmp_path)
    report = json.loads(next(l for l in done.stdout.splitlines() if l.startswith("MTK_BLENDER "))[12:])
    worst = {}
    for pose in ("bind", "take"):
        clip = mtk.read(fbx, pose=pose)
        p = clip.positions()[0] * clip.metres_per_unit
        worst[pose] = max(np.linalg.norm(np.array([p[clip.joint_index(n), 0], -p[clip.joint_index(n), 2], p[clip.joint_index(n), 1]]) -
                                         np.asarray(h)) for n, h in report["rest_heads"].items() if n in clip.joint_names)
    assert worst["bind"] < 1e-5, worst  # 3.2e-7 m measured
    assert worst["take"] > 0.1, worst   # the take's first frame is another pose


# ---------------------------------------------------------------------------------------
# Bad files

@pytest.mark.parametrize("damage,message", [
    (lambda b: b[: len(b) // 2], "at byte"),
    (lambda b: b[:30], "at byte"),
])
def test_a_cut_binary_file_is_refused_with_its_place(tmp_path, sample, cli, damage, message):
    good = tmp_path / "good.fbx"
    cli("convert", sample("09_06.bvh"), good, "--opt", "mesh=none")
    bad = tmp_path / "bad.fbx"
    bad.write_bytes(damage(good.read_bytes()))
    status, out, err = run_mtk("convert", bad, tmp_path / "out.bvh")
    assert status == 2 and "bad.fbx" in err and message in err
    assert not (tmp_path / "out.bvh").exists()


def test_ascii_arrays_that_lie_about_their_length_and_deep_nesting_are_refused(tmp_path):
    text = fbx_text([(1, "root", "LimbNode", 0, {})],
                    [(0, 1, "Lcl Translation", 0, [0, 1], [0, 1], [LINEAR, LINEAR], [0, 0, 0, 0] * 2)])
    lying = write(tmp_path, text.replace("KeyTime: *2", "KeyTime: *5"), "lying.fbx")
    status, _, err = run_mtk("info", lying)
    line = next(i for i, l in enumerate(text.splitlines(), 1) if "KeyTime:" in l)
    assert status == 2 and f"lying.fbx:{line}:" in err and "states 5 elements but holds 2" in err
    deep = write(tmp_path, "; FBX 7.4.0 project file\n" + "A: {\n" * 100 + "}\n" * 100, "deep.fbx")
    status, _, err = run_mtk("info", deep)
    assert status == 2 and "nested more than 64 deep" in err


def test_a_deflated_array_that_inflates_past_its_stated_size_is_refused(tmp_path, sample, cli):
    # mtk's writer stores arrays raw; this file gets one deflated array whose stream holds
    # more elements than its header states (a zip bomb in miniature).
    import struct
    import zlib
    good = tmp_path / "good.fbx"
    cli("convert", sample("09_06.bvh"), good, "--opt", "mesh=none")
    data = bytearray(good.read_bytes())
    at = data.find(b"KeyTime")
    assert at > 0
    p = at + len("KeyTime")
    assert data[p:p + 1] == b"l"
    count, encoding, stored = struct.unpack_from("<III", data, p + 1)
    bomb = zlib.compress(bytes(stored * 64))
    assert len(bomb) <= stored
    bomb = bomb + b"\0" * (stored - len(bomb))
    data[p + 1:p + 13] = struct.pack("<III", count, 1, stored)
    data[p + 13:p + 13 + stored] = bomb
    bad = tmp_path / "bomb.fbx"
    bad.write_bytes(bytes(data))
    status, _, err = run_mtk("info", bad)
    assert status == 2 and "bomb.fbx" in err and "inflates to more than" in err


def test_every_file_of_ufbxs_corpus_reads_or_is_refused_by_name(tmp_path):
    # ufbx's 1,455 FBX files (Maya, 3ds Max, MotionBuilder, Blender, ZBrush exports, its
    # synthetic edge cases and its fuzz finds), from the fetched repository when present.
    repo = pathlib.Path(os.environ.get("MTK_UFBX_REPO", "/work/.mirror/ufbx+ufbx/repo"))
    if not repo.exists():
        pytest.skip(f"{repo} is not there (fetch github:ufbx/ufbx to run this)")
    archive = subprocess.run(["git", "-C", repo, "archive", "HEAD", "data"], check=True, capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(tmp_path, members=[m for m in tar.getmembers() if m.name.endswith(".fbx")])
    files = sorted((tmp_path / "data").rglob("*.fbx"))
    assert len(files) > 1000
    read, refused = 0, []
    for path in files:
        try:
            with warnings.catch_warnings():  # files without a frame rate say so; not the point here
                warnings.simplefilter("ignore")
                clip = mtk.read(path)
            assert len(clip) >= 1 and clip.source_format == "fbx"
            read += "fuzz" not in path.name and "fuzz" not in path.parent.name
        except mtk.Error as error:
            assert path.name in str(error), error
            if "fuzz" not in path.name and "fuzz" not in path.parent.name:
                refused.append((path.name, str(error)))
    # What a real file may be refused for: no motion in it (a static mesh: no skeleton and
    # no animation), FBX 2000-5800, big-endian, a take longer than the memory budget.
    # Beyond those only ufbx's deliberately broken synthetic files (5 of them).
    expected = ("no skeleton and no animation", "no Model objects", "binary FBX version", "big-endian", "memory budget")
    other = [(name, message) for name, message in refused if not any(e in message for e in expected)]
    assert len(other) <= 5 and all(name.startswith("synthetic_") for name, _ in other), other
    assert read >= 240, read  # of its 707 real files; the rest hold no motion
