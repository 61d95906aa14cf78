"""mtk from Python, as a researcher uses it: the same files and numbers as the CLI."""
import gc
import json
import math
import sys
import threading
import time
import warnings

import pathlib

import numpy as np
import pytest

import mtk


def quat_mul(a, b):
    """Hamilton product of (..., 4) quaternions stored (x, y, z, w)."""
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def quat_rotate(q, v):
    """Rotates (..., 3) vectors by (..., 4) xyzw quaternions."""
    u, w = q[..., :3], q[..., 3:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def numpy_fk(clip):
    """World positions from the clip's own arrays, written out here: checks that offsets,
    parents, local rotations and root translation mean what the docs say."""
    local = clip.rotations("local")
    offsets, parents = clip.offsets, clip.parents
    frames, joints = local.shape[:2]
    world_rot = np.zeros_like(local)
    world_pos = np.zeros((frames, joints, 3))
    translated = {0: clip.root_translation()}
    for j in range(joints):
        t = translated.get(j, np.broadcast_to(offsets[j], (frames, 3)))
        p = parents[j]
        if p < 0:
            world_rot[:, j], world_pos[:, j] = local[:, j], t
        else:
            world_rot[:, j] = quat_mul(world_rot[:, p], local[:, j])
            world_pos[:, j] = world_pos[:, p] + quat_rotate(world_rot[:, p], t)
    return world_pos, world_rot


def test_reading_gives_the_clip_the_cli_describes(sample):
    clip = mtk.read(sample("07_01.amc"))
    assert (clip.fps, clip.frames, len(clip)) == (120.0, 316, 316)
    assert clip.duration == pytest.approx(315 / 120)
    assert clip.joint_names[:3] == ["root", "lhipjoint", "lfemur"]
    assert clip.parents.dtype == np.int32 and clip.parents[0] == -1
    assert clip.offsets.shape == (31, 3)
    assert clip.positions().shape == (316, 31, 3)
    assert clip.rotations().shape == (316, 31, 4)
    assert clip.root_translation().shape == (316, 3)


def test_positions_are_mtks_forward_kinematics_and_the_arrays_rebuild_them(sample, tmp_path, cli):
    clip = mtk.read(sample("07_01.amc"))
    positions = clip.positions()
    # The CLI's CSV export is mtk's FK written to 9 digits.
    cli("convert", sample("07_01.amc"), tmp_path / "walk.csv", "--opt", "precision=9", "--opt", "hierarchy=false")
    table = np.loadtxt(tmp_path / "walk.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(table[:, 1:].reshape(316, 31, 3), positions, atol=1e-8)
    # And FK written here, from offsets, parents, local rotations and root translation.
    fk_positions, fk_rotations = numpy_fk(clip)
    np.testing.assert_allclose(fk_positions, positions, atol=1e-9)
    world = clip.rotations("world")
    same_sign = np.sign(np.sum(world * fk_rotations, axis=-1, keepdims=True))
    np.testing.assert_allclose(world, fk_rotations * same_sign, atol=1e-12)


def test_quaternion_orders_hold_the_same_rotations(sample):
    clip = mtk.read(sample("09_06.bvh"))
    xyzw, wxyz = clip.rotations("local", "xyzw"), clip.rotations("local", "wxyz")
    np.testing.assert_array_equal(wxyz[..., 0], xyzw[..., 3])
    np.testing.assert_array_equal(wxyz[..., 1:], xyzw[..., :3])
    np.testing.assert_allclose(np.linalg.norm(xyzw, axis=-1), 1.0, atol=1e-12)
    with pytest.raises(mtk.UsageError, match="order must be"):
        clip.rotations("local", "xyz")
    with pytest.raises(mtk.UsageError, match="space must be"):
        clip.rotations("global")


@pytest.mark.parametrize("name,out", [("07_01.amc", "walk.bvh"), ("09_06.bvh", "run.glb"), ("07_01.amc", "walk.csv")])
def test_write_and_convert_give_the_bytes_of_the_cli(sample, tmp_path, cli, name, out):
    cli("convert", sample(name), tmp_path / ("cli_" + out))
    mtk.write(mtk.read(sample(name)), tmp_path / ("write_" + out))
    mtk.convert(sample(name), tmp_path / ("convert_" + out))
    expected = (tmp_path / ("cli_" + out)).read_bytes()
    assert (tmp_path / ("write_" + out)).read_bytes() == expected
    assert (tmp_path / ("convert_" + out)).read_bytes() == expected


def test_filters_and_options_match_the_cli(sample, tmp_path, cli):
    cli("convert", sample("07_01.amc"), tmp_path / "cli.bvh", "--filter", "resample:fps=30", "--filter", "lowpass:cutoff=6",
        "--opt", "precision=4")
    mtk.convert(sample("07_01.amc"), tmp_path / "py.bvh", filters=["resample:fps=30", "lowpass:cutoff=6"], precision=4)
    assert (tmp_path / "py.bvh").read_bytes() == (tmp_path / "cli.bvh").read_bytes()
    clip = mtk.read(sample("07_01.amc"))
    by_chain = clip.apply(["resample:fps=30", "lowpass:cutoff=6"])
    by_steps = clip.apply("resample", fps=30).apply("lowpass", cutoff=6)
    assert by_chain.fps == 30 and by_chain.frames == 79
    np.testing.assert_array_equal(by_chain.positions(), by_steps.positions())
    assert clip.fps == 120, "apply returns a new clip and leaves its source alone"


def test_slicing_by_frame(sample):
    clip = mtk.read(sample("09_06.bvh"))
    part = clip[10:40]
    assert part.frames == 30
    np.testing.assert_array_equal(part.positions(), clip.positions()[10:40])
    assert clip[-5:].frames == 5
    with pytest.raises(mtk.UsageError, match="resample"):
        clip[::2]


def test_npz_export_loads_in_numpy_with_the_clips_arrays(sample, tmp_path):
    clip = mtk.read(sample("07_01.amc"))
    mtk.write(clip, tmp_path / "walk.npz")
    mtk.write(clip, tmp_path / "small.npz", compress=True)
    assert (tmp_path / "small.npz").stat().st_size < (tmp_path / "walk.npz").stat().st_size
    for name in ("walk.npz", "small.npz"):
        with np.load(tmp_path / name, allow_pickle=False) as data:
            np.testing.assert_array_equal(data["positions"], clip.positions())
            np.testing.assert_array_equal(data["rotations_local"], clip.rotations("local"))
            np.testing.assert_array_equal(data["rotations_world"], clip.rotations("world"))
            np.testing.assert_array_equal(data["root_translation"], clip.root_translation())
            np.testing.assert_array_equal(data["offsets"], clip.offsets)
            np.testing.assert_array_equal(data["parents"], clip.parents)
            assert list(data["joint_names"]) == clip.joint_names
            assert float(data["fps"]) == 120.0 and str(data["quaternion_order"]) == "xyzw"
    mtk.write(clip, tmp_path / "metres.npz", unit="m")
    with np.load(tmp_path / "metres.npz") as data:
        np.testing.assert_allclose(data["positions"], clip.positions() * clip.metres_per_unit, rtol=1e-12)
        assert float(data["metres_per_unit"]) == 1.0


def test_foot_contacts_reach_numpy_the_npz_and_pickles(sample, tmp_path):
    import pickle
    walk = mtk.read(sample("07_01.amc"))
    assert walk.contacts.shape == (316, 0) and "contacts" not in np.load(_written(walk, tmp_path / "plain.npz"))
    feet = walk.apply("contacts", speed=0.75)
    assert feet.contact_joints == ["lfoot", "ltoes", "rfoot", "rtoes"]
    assert feet.contacts.shape == (316, 4) and feet.contacts.dtype == np.bool_
    # Walking, each foot is down more than a third of the time and up more than a quarter.
    share = feet.contacts.mean(axis=0)
    assert np.all(share > 0.33) and np.all(share < 0.75), share
    with np.load(_written(feet, tmp_path / "feet.npz"), allow_pickle=False) as data:
        np.testing.assert_array_equal(data["contacts"], feet.contacts.astype(np.uint8))
        assert list(data["contact_joints"]) == feet.contact_joints
    np.testing.assert_array_equal(feet[100:200].contacts, feet.contacts[100:200])
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(feet)).contacts, feet.contacts)


def _written(clip, path):
    mtk.write(clip, path)
    return path


def test_a_clip_from_arrays_is_written_and_read_back(tmp_path):
    rng = np.random.default_rng(3)
    names = ["Hips", "Spine", "Head", "LeftLeg", "LeftFoot"]
    parents = [-1, 0, 1, 0, 3]
    offsets = np.array([[0, 1, 0], [0, 0.2, 0], [0, 0.3, 0], [0.1, -0.05, 0], [0, -0.45, 0]])
    rotations = rng.normal(size=(20, 5, 4))  # as a network gives them: not unit length
    root = np.cumsum(np.full((20, 3), 0.01), axis=0)
    clip = mtk.Clip.from_arrays(names, parents, offsets, rotations, root, fps=60)
    unit = rotations / np.linalg.norm(rotations, axis=-1, keepdims=True)
    np.testing.assert_allclose(clip.rotations(), unit, atol=1e-15)
    for name in ("mine.bvh", "mine.glb"):
        mtk.write(clip, tmp_path / name)
        back = mtk.read(tmp_path / name)
        assert back.frames == 20 and back.fps == pytest.approx(60)
        assert back.joint_names[: len(names)] == names
        np.testing.assert_allclose(back.positions()[:, :5], clip.positions(), atol=1e-4)
    with pytest.raises(mtk.UsageError, match=r"rotations must have shape \(frames, joints, 4\)"):
        mtk.Clip.from_arrays(names, parents, offsets, rotations[:, :4])
    with pytest.raises(mtk.BadInputError, match="arrays given to Clip.from_arrays"):
        mtk.Clip.from_arrays(names, [-1, 0, 5, 0, 3], offsets, rotations)


def test_features_are_the_ones_the_cli_writes(sample, tmp_path, cli):
    clip = mtk.read(sample("07_01.amc"))
    cli("features", sample("07_01.amc"), "-o", tmp_path / "walk.npy")
    features = mtk.features(clip)
    assert features.shape == (79, 58)
    np.testing.assert_array_equal(features, np.load(tmp_path / "walk.npy"))
    names = mtk.feature_names()
    assert len(names) == 58 and names[0] == "root_y" and names[-1] == "root_wy"


def test_synthesis_is_seeded_and_gives_distinct_clips():
    first = mtk.synth("vrnn", frames=64, count=3, seed=7)
    again = mtk.synth("vrnn", frames=64, count=3, seed=7)
    assert [c.frames for c in first] == [64, 64, 64]
    np.testing.assert_array_equal(first[1].positions(), again[1].positions())
    assert not np.allclose(first[0].positions(), first[1].positions())
    with pytest.raises(mtk.UsageError, match="smooth"):
        mtk.synth("vrnn", frames=8, smoth=3)


def test_bad_input_raises_naming_the_file_and_line(tmp_path):
    bad = tmp_path / "broken.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 zero 0\n")
    with pytest.raises(mtk.BadInputError) as caught:
        mtk.read(bad)
    assert str(caught.value).startswith(f"{bad}:4:12: ")
    assert (caught.value.file, caught.value.line, caught.value.column) == (str(bad), 4, 12)
    assert isinstance(caught.value, mtk.Error)
    with pytest.raises(mtk.FileError, match="missing.bvh") as caught:
        mtk.read(tmp_path / "missing.bvh")
    # A FileError is an OSError too (what Python code catches for files); mtk.IOError is its
    # deprecated name, and `from mtk import *` no longer shadows the builtin IOError.
    assert isinstance(caught.value, OSError) and isinstance(caught.value, mtk.Error) and mtk.IOError is mtk.FileError
    assert "IOError" not in mtk.__all__
    # Advice names Python's keywords, not the CLI's flags.
    unknown = tmp_path / "motion.xyz"
    unknown.write_text("nothing a reader knows")
    with pytest.raises(mtk.BadInputError) as caught:
        mtk.read(unknown)
    assert "format=" in str(caught.value) and "--from" not in str(caught.value), caught.value
    out = tmp_path / "out.bvh"
    with pytest.raises(mtk.Error):
        mtk.convert(bad, out)
    assert not out.exists(), "a failed conversion leaves nothing behind"


def test_usage_errors_suggest_the_right_name(sample):
    clip = mtk.read(sample("09_06.bvh"))
    with pytest.raises(mtk.UsageError, match="did you mean 'lowpass'"):
        clip.apply("lowpas", cutoff=6)
    with pytest.raises(mtk.UsageError, match="cutoff"):
        clip.apply("lowpass", cutof=6)
    with pytest.raises(mtk.UsageError, match="skeleton applies to formats with a separate skeleton"):
        mtk.read(sample("09_06.bvh"), skeleton=sample("07.asf"))


def test_views_keep_their_clip_alive(sample):
    clip = mtk.read(sample("07_01.amc"))
    expected = clip.rotations().copy()
    refs = sys.getrefcount(clip)
    view, root = clip.rotations(), clip.root_translation()
    assert sys.getrefcount(clip) == refs + 2, "each view holds its clip"
    assert not view.flags.writeable and not view.flags.owndata
    del clip
    gc.collect()
    _ = [mtk.read(sample("09_06.bvh")) for _ in range(5)]  # reuse freed memory, if any were freed
    np.testing.assert_array_equal(view, expected)
    assert root.shape == (316, 3)


def test_clips_pickle_exactly(sample, tmp_path):
    import pickle
    for name in ("07_01.amc", "09_06.bvh"):
        clip = mtk.read(sample(name))
        back = pickle.loads(pickle.dumps(clip))
        np.testing.assert_array_equal(back.positions(), clip.positions())
        np.testing.assert_array_equal(back.rotations(), clip.rotations())
        assert (back.joint_names, back.channels, back.fps, back.unit, back.up) == (clip.joint_names, clip.channels, clip.fps, clip.unit, clip.up)
        mtk.write(clip, tmp_path / "a.bvh")
        mtk.write(back, tmp_path / "b.bvh")
        assert (tmp_path / "a.bvh").read_bytes() == (tmp_path / "b.bvh").read_bytes()
    with pytest.raises(mtk.UsageError):
        mtk.Clip.__new__(mtk.Clip).__setstate__((2,))


def test_every_pickle_protocol_and_copy_work(sample):
    # Protocols 0 and 1 and a plain __reduce__ aborted the interpreter (copyreg built the
    # object without pybind11).
    import copy
    import pickle
    clip = mtk.read(sample("09_06.bvh"))
    for protocol in range(pickle.HIGHEST_PROTOCOL + 1):
        back = pickle.loads(pickle.dumps(clip, protocol=protocol))
        np.testing.assert_array_equal(back.positions(), clip.positions())
    function, arguments = clip.__reduce__()
    np.testing.assert_array_equal(function(*arguments).rotations(), clip.rotations())
    for duplicate in (copy.copy(clip), copy.deepcopy(clip)):
        np.testing.assert_array_equal(duplicate.positions(), clip.positions())


def test_a_crafted_pickle_state_is_refused_before_it_allocates(sample):
    import resource
    state = list(mtk.read(sample("09_06.bvh")).__reduce__()[1][0])
    state[3] = 2_000_000  # frames, without the bytes to back them (2.8 GB of motion)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with pytest.raises(mtk.UsageError, match="arrays do not match its shape"):
        mtk._restore_clip(tuple(state))
    grown_mb = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024
    assert grown_mb < 100, grown_mb
    state[3], state[4] = 142, [0, 0]  # a translated joint twice
    with pytest.raises(mtk.UsageError):
        mtk._restore_clip(tuple(state))


def test_arrays_no_format_can_hold_are_refused_not_a_crash(tmp_path):
    one = np.tile([0.0, 0.0, 0.0, 1.0], (2, 1, 1))
    with pytest.raises(mtk.BadInputError, match=r"frame rate 1e-300 fps is outside"):
        mtk.Clip.from_arrays(["a"], [-1], np.zeros((1, 3)), one, fps=1e-300)
    # 100,000 joints each the child of the last: writing it to BVH crashed Python
    # (the writer's recursion); no format's reader would take it back either.
    n = 100_000
    with pytest.raises(mtk.BadInputError, match="nest deeper than 256 levels"):
        mtk.Clip.from_arrays([f"j{k}" for k in range(n)], np.arange(-1, n - 1), np.tile([0.0, 1.0, 0.0], (n, 1)),
                             np.tile([0.0, 0.0, 0.0, 1.0], (1, n, 1)))


def test_names_from_anywhere_reach_numpy_and_csv_readers_exactly(tmp_path):
    # Joint names from a stranger's file hold what they like: npz and CSV keep them exactly,
    # and NumPy's and Python's own readers get them back.
    import csv
    names = ["Hips", "a\nMOTION\nFrames: 1", "quote\"name", "comma,name", "esc\x1b[31m", "tab\tname", "\u00fcn\u00ef"]
    parents = [-1] + [0] * (len(names) - 1)
    offsets = np.tile([0.0, 0.1, 0.0], (len(names), 1))
    clip = mtk.Clip.from_arrays(names, parents, offsets, np.tile([0.0, 0.0, 0.0, 1.0], (3, len(names), 1)), np.zeros((3, 3)), fps=30)
    mtk.write(clip, tmp_path / "n.npz")
    assert list(np.load(tmp_path / "n.npz")["joint_names"]) == names
    mtk.write(clip, tmp_path / "n.csv")
    with open(tmp_path / "n.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    assert rows[0][1::3] == [n + ".x" for n in names]
    assert all(len(r) == 1 + 3 * len(names) for r in rows) and len(rows) == 4
    with open(tmp_path / "n_hierarchy.csv", newline="", encoding="utf-8") as f:
        assert [r[0] for r in csv.reader(f)][1:] == names


def test_warnings_become_python_warnings(sample, tmp_path):
    clip = mtk.read(sample("07_01.amc"))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mtk.write(clip, tmp_path / "angles.csv", rotations="euler")
    assert all(issubclass(w.category, mtk.Warning) for w in caught)


def test_work_runs_without_the_gil(sample, tmp_path):
    clip = mtk.read(sample("07_01.amc"))
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(time.perf_counter())

    worker = threading.Thread(target=count)
    worker.start()
    try:
        start = time.perf_counter()
        for _ in range(20):
            clip.apply("resample", fps=2400)  # about 6000 frames each, all in C++
        end = time.perf_counter()
    finally:
        done.set()
        worker.join()
    during = [t for t in ticks if start < t < end]
    # Holding the GIL, the counting thread would get in only at the switch interval between calls.
    assert len(during) > 1000, f"{len(during)} ticks in {end - start:.2f} s"


def test_plugins_list_their_typed_options():
    by_name = {(p["kind"], p["name"]): p for p in mtk.plugins()}
    lowpass = by_name[("filter", "lowpass")]
    cutoff = next(o for o in lowpass["options"] if o["name"] == "cutoff")
    assert cutoff["type"] == "number" and cutoff["help"]
    assert ("exporter", "npz") in by_name and ("synthesizer", "vrnn") in by_name
    assert by_name[("importer", "bvh")]["extensions"] == ["bvh"]


def test_training_and_evaluation_run_as_the_cli_does(sample, tmp_path):
    # Enough sources for whole clips to be held out: the samples, each under several names.
    data = tmp_path / "data"
    data.mkdir()
    for subject in ("01", "07"):
        (data / f"{subject}.asf").write_bytes(sample(f"{subject}.asf").read_bytes())
        for trial in range(1, 5):
            (data / f"{subject}_{trial:02d}.amc").write_bytes(sample(f"{subject}_01.amc").read_bytes())
    lines = []
    report = mtk.train(data, tmp_path / "tiny.vrnn", progress=lines.append,
                       epochs=2, hidden=8, latent=2, feature1=8, feature2=8, decoder=8, window=16, hop=8, starts=2, threads=1)
    assert (tmp_path / "tiny.vrnn").exists()
    assert any(line.startswith("epoch") for line in lines), lines
    assert any("wrote" in line for line in lines)
    assert report["model"] == str(tmp_path / "tiny.vrnn") and report["kept"] == "last epoch", report
    assert report["losses_per_sequence"]["train"]["loss"] > 0
    # The structured progress: every epoch, counted, without reading the printed lines.
    steps = []
    printed, result = mtk._mtk.run_task("vrnn", "train", data, tmp_path / "again.vrnn", None,
                                        lambda *step: steps.append(step), epochs=3, hidden=8, latent=2, feature1=8,
                                        feature2=8, decoder=8, window=16, hop=8, starts=2, threads=1)
    assert [(s[0], s[1], s[2]) for s in steps] == [("epoch", 1, 3), ("epoch", 2, 3), ("epoch", 3, 3)]
    assert all(s[3].startswith("epoch ") for s in steps)
    assert json.loads(result)["model"] == str(tmp_path / "again.vrnn")
    figures = mtk.evaluate(data, model=tmp_path / "tiny.vrnn", samples=4, long_frames=0, window=16)
    assert figures["test_windows"] > 0 and math.isfinite(figures["frechet_ratio"]), figures
    clips = mtk.synth("vrnn", frames=16, count=2, model=tmp_path / "tiny.vrnn")
    assert len(clips) == 2


def test_corpus_files_read_as_the_cli_reads_them(shared):
    from conftest import run_mtk
    files = [shared("cmu-bvh/cgspeed-daz/02/02_01.bvh")] + sorted(shared("bvh-misc").rglob("*.bvh"))[:6]
    for f in files:
        status, out, err = run_mtk("info", f, "--json")
        if status == 0:
            clip = mtk.read(f)
            assert f'"frames":{clip.frames},' in out, f
            assert np.isfinite(clip.positions()).all()
        else:
            with pytest.raises(mtk.Error) as caught:
                mtk.read(f)
            assert str(caught.value) in err, (f, err)


def test_outside_plugins_load_into_the_module(sample, tmp_path):
    import os
    import subprocess
    plugins = os.environ.get("MTK_TEST_PLUGIN_DIR")
    if not plugins:
        pytest.skip("MTK_TEST_PLUGIN_DIR is not set (ctest sets it)")
    # A fresh interpreter, the plugins on MTK_PLUGIN_PATH as the CLI reads it.
    code = ("import mtk, sys\n"
            "names = [p['name'] for p in mtk.plugins()]\n"
            "assert 'joint-list' in names, names\n"
            "mtk.write(mtk.read(sys.argv[1]), sys.argv[2])\n")
    env = dict(os.environ, MTK_PLUGIN_PATH=os.path.join(plugins, "good_plugin.so"))
    done = subprocess.run([sys.executable, "-c", code, str(sample("09_06.bvh")), str(tmp_path / "run.joints")], env=env,
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "run.joints").read_text().splitlines() == mtk.read(sample("09_06.bvh")).joint_names
    # And at run time: a plugin of another ABI is refused with its reason, and mtk goes on.
    refused = mtk.load_plugins(os.path.join(plugins, "wrong_abi_plugin.so"))
    assert len(refused) == 1 and "plugin ABI version" in refused[0]
    assert mtk.read(sample("09_06.bvh")).frames == 142


def test_version_and_type_stubs_name_what_the_module_has():
    import ast
    import inspect
    import subprocess
    from conftest import MTK

    assert subprocess.run([MTK, "--version"], capture_output=True, text=True).stdout.split() == ["mtk", mtk.__version__]
    stub = pathlib.Path(mtk.__file__).with_name("__init__.pyi")
    assert stub.exists() and stub.with_name("py.typed").exists()
    tree = ast.parse(stub.read_text())
    names = {node.name for node in tree.body if isinstance(node, (ast.FunctionDef, ast.ClassDef))}
    assert set(mtk.__all__) <= names, set(mtk.__all__) - names
    for name in names:
        assert hasattr(mtk, name), name
    clip = next(node for node in tree.body if isinstance(node, ast.ClassDef) and node.name == "Clip")
    members = {n.name for n in clip.body if isinstance(n, ast.FunctionDef)} | {
        n.target.id for n in clip.body if isinstance(n, ast.AnnAssign)}
    for member in members:
        assert hasattr(mtk.Clip, member), member
    public = {m for m in dir(mtk.Clip) if not m.startswith("_")}
    assert public <= members, public - members
    # The Python functions' parameters are the stub's.
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and inspect.isfunction(getattr(mtk, node.name)):
            stubbed = [a.arg for a in node.args.args + node.args.kwonlyargs]
            actual = [p.name for p in inspect.signature(getattr(mtk, node.name)).parameters.values() if p.kind != p.VAR_KEYWORD]
            assert stubbed == actual, (node.name, stubbed, actual)
