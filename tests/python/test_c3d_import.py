"""mtk's C3D importer, checked from outside: a NumPy decoding of the same files (written here
from C3D.org's layout), ezc3d's published values for the public test trials, every number
format (Intel, DEC, SGI/MIPS; integers and floats: real files, and the same files rewritten
here into the other formats), markers kept in step by the filters and written by CSV and
npz, and bad files."""
import csv
import json
import os
import pathlib
import struct
import subprocess

import numpy as np
import pytest

import mtk
from conftest import SOURCE, run_mtk

DATA = SOURCE / "tests" / "data" / "c3d"
EZC3D = pathlib.Path(os.environ.get("MTK_EZC3D_TEST_FILES", "/work/.mirror/pyomeca+ezc3d-testFiles/repo"))
INTEL, DEC, MIPS = 84, 85, 86


# ---------------------------------------------------------------------------------------
# C3D in NumPy: the parameter records, numbers in the three formats, the point frames.

def _dec_to_float(raw):
    """VAX F_floating (4 bytes each) to float64: words swapped, exponent bias 128 on 0.1f."""
    words = np.frombuffer(raw, "<u2").reshape(-1, 2).astype(np.uint32)
    bits = (words[:, 0] << 16) | words[:, 1]
    values = bits.view(np.float32).astype(np.float64) / 4
    return np.where(((bits >> 23) & 0xFF) == 0, 0.0, values)


def _float_to_dec(values):
    bits = (np.asarray(values, np.float32) * np.float32(4)).view(np.uint32)
    bits = np.where(np.asarray(values) == 0, 0, bits).astype(np.uint32)
    return np.stack([(bits >> 16) & 0xFFFF, bits & 0xFFFF], axis=1).astype("<u2").tobytes()


def _floats(raw, processor):
    if processor == DEC:
        return _dec_to_float(raw)
    return np.frombuffer(raw, ">f4" if processor == MIPS else "<f4").astype(np.float64)


def _ints(raw, processor):
    return np.frombuffer(raw, ">i2" if processor == MIPS else "<i2").astype(np.int64)


def parameter_records(b):
    """Yields (record offset, group id, name, type, dims, data offset, data length)."""
    at = (b[0] - 1) * 512 + 4
    processor = b[(b[0] - 1) * 512 + 3]
    while True:
        n = struct.unpack("b", b[at:at + 1])[0]
        if n == 0:
            return
        gid = struct.unpack("b", b[at + 1:at + 2])[0]
        name = b[at + 2:at + 2 + abs(n)].decode("latin-1").strip().upper()
        offset_at = at + 2 + abs(n)
        offset = int(_ints(b[offset_at:offset_at + 2], processor)[0]) & 0xFFFF
        p = offset_at + 2
        if gid > 0:
            kind = struct.unpack("b", b[p:p + 1])[0]
            dims = list(b[p + 2:p + 2 + b[p + 1]])
            data_at = p + 2 + len(dims)
            yield at, gid, name, kind, dims, data_at, int(np.prod(dims)) * abs(kind)
        else:
            yield at, gid, name, None, None, None, None
        if offset == 0:
            return
        at = offset_at + offset


def read_parameters(b):
    processor = b[(b[0] - 1) * 512 + 3]
    groups, params = {}, {}
    for _, gid, name, kind, dims, data_at, size in parameter_records(b):
        if kind is None:
            groups[-gid] = name
            continue
        raw = b[data_at:data_at + size]
        if kind == -1:
            width = dims[0] if dims else len(raw)
            value = [raw[i:i + width].decode("latin-1").rstrip(" \0").strip() for i in range(0, len(raw), width)] if width else []
        elif kind == 1:
            value = list(raw)
        elif kind == 2:
            value = list(_ints(raw, processor))
        else:
            value = list(_floats(raw, processor))
        params[(gid, name)] = value
    return {(groups.get(g, f"GROUP{g}"), n): v for (g, n), v in params.items()}


def numpy_points(path):
    """(frames, points, 3) float64 with NaN gaps, the rate, the labels: as the layout says."""
    b = pathlib.Path(path).read_bytes()
    processor = b[(b[0] - 1) * 512 + 3]
    words = _ints(b[:24], processor) & 0xFFFF
    params = read_parameters(b)
    points, analog = int(words[1]), int(words[2])
    scale = params[("POINT", "SCALE")][0]
    data_block = int(params.get(("POINT", "DATA_START"), [0])[0]) & 0xFFFF or int(words[8])
    start = (data_block - 1) * 512
    width = 4 if scale < 0 else 2
    frame_bytes = (points * 4 + analog) * width
    frames = min(int(words[4]) - int(words[3]) + 1, (len(b) - start) // frame_bytes)
    raw = b[start:start + frames * frame_bytes]
    values = _floats(raw, processor) if scale < 0 else _ints(raw, processor).astype(np.float64)
    values = values.reshape(frames, points * 4 + analog)[:, :points * 4].reshape(frames, points, 4)
    xyz = values[..., :3] * (1.0 if scale < 0 else abs(scale))
    xyz[values[..., 3] < 0] = np.nan
    return xyz, params[("POINT", "RATE")][0], params[("POINT", "LABELS")][:points]


def rewrite(path, processor):
    """The file in another number format: header words and floats, every integer and float
    parameter, the frames. What mtk reads from it must not change."""
    b = bytearray(pathlib.Path(path).read_bytes())
    source = b[(b[0] - 1) * 512 + 3]
    ints_out = ">i2" if processor == MIPS else "<i2"

    def floats_out(values):
        if processor == DEC:
            return _float_to_dec(values)
        return np.asarray(values, ">f4" if processor == MIPS else "<f4").tobytes()

    def convert(at, count, kind):
        raw = bytes(b[at:at + count * (4 if kind == 4 else 2)])
        out = floats_out(_floats(raw, source)) if kind == 4 else _ints(raw, source).astype(ints_out).tobytes()
        b[at:at + len(out)] = out

    records = list(parameter_records(bytes(b)))
    words = _ints(bytes(b[:24]), source) & 0xFFFF
    params = read_parameters(bytes(b))
    scale = params[("POINT", "SCALE")][0]
    data_block = int(params.get(("POINT", "DATA_START"), [0])[0]) & 0xFFFF or int(words[8])
    start = (data_block - 1) * 512
    points, analog = int(words[1]), int(words[2])
    frame_values = points * 4 + analog
    frames = min(int(words[4]) - int(words[3]) + 1, (len(b) - start) // (frame_values * (4 if scale < 0 else 2)))
    # Header: words 2-6, 9-10 and 148-152 are integers, words 7-8 and 11-12 floats; no events.
    for w in [2, 3, 4, 5, 6, 9, 10, 148, 149, 150, 151, 152]:
        convert(2 * (w - 1), 1, 2)
    convert(12, 1, 4)
    convert(20, 1, 4)
    b[2 * 152:2 * 234] = bytes(2 * 82)
    for at, gid, name, kind, dims, data_at, size in records:
        n = abs(struct.unpack("b", b[at:at + 1])[0])
        convert(at + 2 + n, 1, 2)  # the offset to the next record
        if kind in (2, 4):
            convert(data_at, size // abs(kind), kind)
    convert(start, frames * frame_values, 4 if scale < 0 else 2)
    b[(b[0] - 1) * 512 + 3] = processor
    return bytes(b)


_EXTRACTED = {}


def ezc3d_file(name):
    """A file of the fetched repository (a bare git directory), written out once."""
    if name not in _EXTRACTED:
        if not EZC3D.exists():
            pytest.skip(f"{EZC3D} is not there (fetch pyomeca/ezc3d-testFiles)")
        done = subprocess.run(["git", "--git-dir", str(EZC3D), "show", f"HEAD:{name}"], capture_output=True)
        if done.returncode != 0 or not done.stdout:
            pytest.skip(f"{name} is not in {EZC3D}")
        out = pathlib.Path(os.environ.get("TMPDIR", "/tmp")) / f"mtk-ezc3d-{os.getpid()}" / name
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_bytes(done.stdout)
        _EXTRACTED[name] = out
    return _EXTRACTED[name]


def assert_same_markers(clip, expected):
    assert clip.markers.shape == expected.shape
    assert np.array_equal(np.isnan(clip.markers), np.isnan(expected))
    np.testing.assert_allclose(clip.markers, expected, rtol=0, atol=1e-9, equal_nan=True)


# ---------------------------------------------------------------------------------------
# Real files against NumPy and against ezc3d's values.

@pytest.mark.parametrize("name", ["optotrak.c3d", "dec_integer.c3d"])
def test_repo_files_match_a_numpy_reading(name):
    expected, rate, labels = numpy_points(DATA / name)
    with pytest.warns(mtk.Warning) if name == "optotrak.c3d" else _no_warning():
        clip = mtk.read(DATA / name)
    assert clip.fps == pytest.approx(rate)
    assert clip.marker_names == labels
    assert clip.joint_names == []
    assert_same_markers(clip, expected)


class _no_warning:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def test_optotrak_reads_the_frames_the_file_holds(cli):
    # Its header plans 1149 frames; the file (and ezc3d) has 29.
    status, out, err = run_mtk("info", DATA / "optotrak.c3d")
    assert status == 0, err
    assert "the header says 1149 frames, the file holds 29 whole frames" in err
    assert "frames:      29" in out and "markers:     54 (Marker_1" in out


def test_vicon_trial_matches_ezc3d():
    clip = mtk.read(ezc3d_file("Vicon.c3d"))
    assert clip.markers.shape == (580, 51, 3) and clip.fps == 100
    # ezc3d's test_ezc3d.cpp, readViconC3D: two samples and the sum of every valid coordinate.
    assert clip.markers[0, 0, 0] == pytest.approx(44.16278839111328, abs=1e-12)
    assert clip.markers[-1, 50, 2] == pytest.approx(99.682586669921875, abs=1e-12)
    assert np.nansum(clip.markers) == pytest.approx(42506014.918278672, rel=1e-12)
    assert_same_markers(clip, numpy_points(ezc3d_file("Vicon.c3d"))[0])
    assert clip.unit == "mm" and clip.metres_per_unit == 0.001
    properties = dict(clip.properties)
    assert properties["analog channels"].startswith("38 at 2000 Hz")
    assert properties["manufacturer SOFTWARE"] == "Vicon Nexus"


@pytest.mark.parametrize("name,points,frames,rate,analog", [
    ("Qualisys.c3d", 55, 340, 200, "69 at 2000 Hz"),
    ("BTS.c3d", 22, 675, 100, "44 at 1000 Hz"),
    ("FP_Type1.c3d", 22, None, None, None),
])
def test_other_systems_match_ezc3d_and_numpy(name, points, frames, rate, analog):
    path = ezc3d_file(name)
    clip = mtk.read(path)
    expected, stated_rate, labels = numpy_points(path)
    assert clip.markers.shape[1] == points
    if frames is not None:
        assert clip.markers.shape[0] == frames and clip.fps == rate
        assert dict(clip.properties)["analog channels"].startswith(analog)
    assert clip.marker_names == labels
    assert_same_markers(clip, expected)


def test_analog_only_file_is_refused_by_name():
    status, _, err = run_mtk("info", ezc3d_file("Kistler.c3d"))
    assert status != 0 and "Kistler.c3d" in err and "holds no 3D points (only analog channels" in err


# ---------------------------------------------------------------------------------------
# Every number format: the repo's files rewritten into the others read the same.

@pytest.mark.parametrize("name,target", [("optotrak.c3d", DEC), ("optotrak.c3d", MIPS), ("dec_integer.c3d", INTEL),
                                         ("dec_integer.c3d", MIPS)])
def test_every_number_format_reads_the_same(tmp_path, name, target):
    original = mtk.read(DATA / name) if name != "optotrak.c3d" else _quiet_read(DATA / name)
    converted = tmp_path / f"{target}.c3d"
    converted.write_bytes(rewrite(DATA / name, target))
    clip = _quiet_read(converted)
    expected = numpy_points(converted)[0]
    assert_same_markers(clip, expected)
    # DEC floats hold the same 24 bits of mantissa as IEEE floats: no value changes.
    assert_same_markers(clip, original.markers)
    fmt = dict(clip.properties)["c3d number format"]
    assert fmt.startswith({INTEL: "Intel", DEC: "DEC", MIPS: "SGI/MIPS"}[target])


def _quiet_read(path):
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return mtk.read(path)


# ---------------------------------------------------------------------------------------
# Markers through the filters and exporters, checked in NumPy.

def _npz(cli, tmp_path, source, *filters, name="out.npz"):
    out = tmp_path / name
    args = ["convert", source, out]
    for f in filters:
        args += ["--filter", f]
    cli("-q", *args)
    return np.load(out)


def test_filters_keep_markers_in_step(cli, tmp_path):
    source = DATA / "dec_integer.c3d"
    base = numpy_points(source)[0]
    plain = _npz(cli, tmp_path, source)
    np.testing.assert_array_equal(plain["markers"], base)
    assert list(plain["marker_names"]) == numpy_points(source)[2]

    trimmed = _npz(cli, tmp_path, source, "trim:start=10,end=50", name="trim.npz")
    np.testing.assert_array_equal(trimmed["markers"], base[10:50])

    metres = _npz(cli, tmp_path, source, "units:to=m", name="m.npz")
    np.testing.assert_allclose(metres["markers"], base * 0.001, rtol=1e-15)

    y_up = _npz(cli, tmp_path, source, "axis:up=y", name="y.npz")
    np.testing.assert_allclose(y_up["markers"], np.stack([base[..., 0], base[..., 2], -base[..., 1]], -1), atol=1e-9)

    # Mirror: LFHD takes RFHD's track, reflected across x = 0.
    mirrored = _npz(cli, tmp_path, source, "mirror:axis=x", name="mirror.npz")
    names = list(plain["marker_names"])
    partner = [names.index("R" + n[1:]) if n[0] == "L" and "R" + n[1:] in names else
               names.index("L" + n[1:]) if n[0] == "R" and "L" + n[1:] in names else k for k, n in enumerate(names)]
    assert partner != list(range(len(names)))
    np.testing.assert_allclose(mirrored["markers"], base[:, partner] * np.array([-1, 1, 1]), atol=1e-9)

    # Resample 25 -> 60 fps: linear between neighbouring frames, a gap where either is one.
    resampled = _npz(cli, tmp_path, source, "resample:fps=60", name="r.npz")
    frames = int(np.floor((len(base) - 1) * 60 / 25 + 1e-9)) + 1
    u = np.arange(frames) * 25 / 60
    i = np.minimum(np.floor(u).astype(int), len(base) - 1)
    a = u - i
    a[i == len(base) - 1] = 0
    nxt = np.minimum(i + 1, len(base) - 1)
    expected = np.where(a[:, None, None] == 0, base[i], (1 - a)[:, None, None] * base[i] + a[:, None, None] * base[nxt])
    np.testing.assert_allclose(resampled["markers"], expected, atol=1e-9, equal_nan=True)


def test_filters_without_markers_say_so(tmp_path):
    status, _, err = run_mtk("convert", DATA / "dec_integer.c3d", tmp_path / "x.npz", "--filter", "lowpass:cutoff=6")
    assert status != 0 and "filter lowpass works on joints" in err and "markers only (23 markers)" in err
    assert "trim" in err and "resample" in err
    assert not (tmp_path / "x.npz").exists()


def test_gaps_survive_csv_and_npz(cli, tmp_path):
    source = tmp_path / "gappy.c3d"
    source.write_bytes(rewrite(DATA / "optotrak.c3d", INTEL))
    expected = numpy_points(source)[0]
    assert np.isnan(expected).any()
    cli("-q", "convert", source, tmp_path / "m.csv", "--opt", "precision=9")
    with open(tmp_path / "m.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    names = numpy_points(source)[2]
    assert header == ["time"] + [f"marker.{n}.{a}" for n in names for a in "xyz"]
    values = np.array([[float(v) if v else np.nan for v in row[1:]] for row in body]).reshape(expected.shape)
    np.testing.assert_allclose(values, expected, atol=5e-10, equal_nan=True)
    np.testing.assert_allclose([float(r[0]) for r in body], np.arange(len(body)) / 30, atol=1e-9)
    assert not (tmp_path / "m_hierarchy.csv").exists()


def test_joint_exporters_refuse_markers_only(tmp_path):
    status, _, err = run_mtk("convert", DATA / "dec_integer.c3d", tmp_path / "x.bvh")
    assert status != 0
    assert "holds markers only (23 markers, no skeleton); the bvh exporter writes joints: write csv" in err
    assert not (tmp_path / "x.bvh").exists()


def test_info_lists_markers_rates_and_analog(cli):
    out = cli("info", DATA / "dec_integer.c3d")
    assert "markers:     23 (LFHD, RFHD," in out and "frame rate:  25 fps" in out and "up axis:     Z" in out
    described = json.loads(cli("info", "--json", DATA / "dec_integer.c3d"))
    assert described["markers"][:2] == ["LFHD", "RFHD"] and described["frames"] == 670 and described["marker_gaps"] == 0
    vicon = json.loads(cli("info", "--json", ezc3d_file("Vicon.c3d")))
    assert vicon["analog_channels"].startswith("38 at 2000 Hz (not kept): Voltage.1 (V)")
    assert vicon["marker_gaps"] == int(np.isnan(numpy_points(ezc3d_file("Vicon.c3d"))[0][..., 0]).sum())


def test_pickle_and_slices_keep_markers():
    import pickle
    clip = mtk.read(DATA / "dec_integer.c3d")
    again = pickle.loads(pickle.dumps(clip))
    np.testing.assert_array_equal(again.markers, clip.markers)
    assert again.marker_names == clip.marker_names
    np.testing.assert_array_equal(clip[5:9].markers, clip.markers[5:9])


# ---------------------------------------------------------------------------------------
# Bad files: a message naming the file, a non-zero exit, no output.

def _bad(tmp_path, data, expected):
    path = tmp_path / "bad.c3d"
    path.write_bytes(data)
    status, _, err = run_mtk("convert", path, tmp_path / "out.npz")
    assert status != 0, err
    assert "bad.c3d" in err and expected in err, err
    assert "Traceback" not in err and "terminate" not in err
    assert not (tmp_path / "out.npz").exists()


def test_bad_files_get_clear_errors(tmp_path):
    good = (DATA / "optotrak.c3d").read_bytes()
    _bad(tmp_path, good[:300], "a C3D file starts with a 512-byte header")
    _bad(tmp_path, good[:512 + 10], "the parameter section ends inside a record")
    wrong = bytearray(good)
    wrong[512 + 3] = 99
    _bad(tmp_path, bytes(wrong), "unknown processor type 99")
    nodata = good[:(good[16] - 1) * 512 + 100]  # header word 9: the data block
    _bad(tmp_path, nodata, "the file holds none of them")
    nan = bytearray(good)
    start = (struct.unpack("<H", good[16:18])[0] - 1) * 512
    nan[start:start + 4] = struct.pack("<f", float("nan"))
    nan[start + 12:start + 16] = struct.pack("<f", 0.0)
    _bad(tmp_path, bytes(nan), "frame 0, point 'Marker_1': a coordinate is not a number")
    deep = bytearray(good)
    deep[512 + 4 + 1] = 0  # the first record's group id
    _bad(tmp_path, bytes(deep), "belongs to group 0")


def test_memory_budget_is_kept():
    # The markers are sized before anything is allocated, against the importers' budget.
    status, _, err = run_mtk("info", DATA / "dec_integer.c3d", "--opt", "max_memory=0.1")
    assert status != 0 and "needs 670 frames x 23 markers (1 MB), over the memory budget of 0 MB" in err
    assert "--opt max_memory=MB" in err


# ---------------------------------------------------------------------------------------
# A marker set becomes a skeleton: the documented joint centres, computed here in NumPy,
# against the joints mtk solves; and against CMU's own solve of the same trial.

def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _normal_part(v, axis):
    return _unit(v - np.sum(v * axis, -1, keepdims=True) * axis)


def numpy_joint_centres(markers, names, mm, radius_mm=7.0):
    """The recipe of ops/include/mtk/ops/marker_sets.hpp, written again from its words."""
    bare = {n.split(":")[-1].upper(): k for k, n in enumerate(names)}

    def m(*spellings):
        return markers[:, next(bare[s] for s in spellings if s in bare)]

    lasi, rasi = m("LASI", "LFWT"), m("RASI", "RFWT")
    lpsi, rpsi = m("LPSI", "LBWT", "SACR"), m("RPSI", "RBWT", "SACR")
    front, back = (lasi + rasi) / 2, (lpsi + rpsi) / 2
    pw, pd = np.nanmedian(np.linalg.norm(lasi - rasi, axis=1)), np.nanmedian(np.linalg.norm(front - back, axis=1))
    y = _unit(lasi - rasi)
    x = _normal_part(front - back, y)
    z = np.cross(x, y)
    base = front + (-0.24 * pd - 9.9 * mm) * x + (-0.30 * pw - 10.9 * mm) * z
    hip = {"L": base + (0.33 * pw + 7.3 * mm) * y, "R": base - (0.33 * pw + 7.3 * mm) * y}
    leg = np.nanmedian(np.concatenate([np.linalg.norm(hip[s] - m(s + "KNE"), axis=1) + np.linalg.norm(m(s + "KNE") - m(s + "ANK"), axis=1)
                                       for s in "LR"]))
    arm = np.nanmedian(np.concatenate([np.linalg.norm(m(s + "SHO") - m(s + "ELB"), axis=1) for s in "LR"]))
    sw = np.nanmedian(np.linalg.norm(m("LSHO") - m("RSHO"), axis=1))
    r = radius_mm * mm
    spine, neck = (m("T10") + m("STRN")) / 2, (m("C7") + m("CLAV")) / 2
    out = {}
    for s, side in (("L", "left"), ("R", "right")):
        inward = -y if s == "L" else y
        knee = m(s + "KNE") + (r + 0.055 * leg) * _normal_part(inward, _unit(hip[s] - m(s + "KNE")))
        ankle = m(s + "ANK") + (r + 0.0375 * leg) * _normal_part(inward, _unit(knee - m(s + "ANK")))
        shoulder = m(s + "SHO") - 0.12 * sw * _unit(neck - spine)
        elbow = m(s + "ELB") + (r + 0.1 * arm) * _normal_part(_unit(neck - m(s + "ELB")), _unit(shoulder - m(s + "ELB")))
        out.update({f"{side}_hip": hip[s], f"{side}_knee": knee, f"{side}_ankle": ankle, f"{side}_foot": m(s + "TOE"),
                    f"{side}_shoulder": shoulder, f"{side}_elbow": elbow, f"{side}_wrist": (m(s + "WRA") + m(s + "WRB")) / 2,
                    f"{side}_hand": m(s + "FIN")})
    out.update({"pelvis": (out["left_hip"] + out["right_hip"]) / 2, "spine": spine, "neck": neck,
                "head": (m("LFHD") + m("RFHD") + m("LBHD") + m("RBHD")) / 4})
    return out


def test_cmu_markers_become_the_documented_skeleton(tmp_path):
    source = DATA / "cmu_01_01_2s.c3d"
    markers, rate, names = numpy_points(source)
    centres = numpy_joint_centres(markers, names, mm=1.0)
    # What a user gets: the BVH mtk writes, read back.
    status, _, err = run_mtk("convert", source, tmp_path / "walk.bvh")
    assert status == 0, err
    assert "skeleton solved from the plug-in-gait markers" in err and "42 markers are left out" in err
    clip = mtk.read(tmp_path / "walk.bvh")
    assert len(clip) == 240 and clip.fps == pytest.approx(120)
    positions = clip.positions()
    errors = []
    for name, expected in centres.items():
        seen = np.all(np.isfinite(expected), axis=1)
        errors.append(np.linalg.norm(positions[seen, clip.joint_index(name)] - expected[seen], axis=1))
    errors = np.concatenate(errors)
    # The solve keeps bone lengths at their medians, so centres from skin markers are met
    # within millimetres, not exactly (4.4 mm mean measured).
    assert errors.mean() < 8 and np.percentile(errors, 95) < 20, (errors.mean(), np.percentile(errors, 95))
    # The skeleton stands upright in the file's Z-up lab: the head above the ankles.
    assert clip.joint_names[0] == "pelvis" and (positions[:, clip.joint_index("head"), 2] > positions[:, clip.joint_index("left_ankle"), 2] + 1200).all()


def test_markers_only_when_asked_or_when_the_set_is_partial(cli):
    clip = mtk.read(DATA / "cmu_01_01_2s.c3d", markerset="none")
    assert clip.joint_names == [] and clip.markers.shape == (240, 42, 3)
    assert mtk.read(DATA / "dec_integer.c3d").joint_names == []  # upper body only
    status, _, err = run_mtk("info", DATA / "dec_integer.c3d", "--opt", "markerset=plug-in-gait")
    assert status != 0 and "not a full Plug-in Gait or CMU set: LPSI, RPSI, LKNE" in err


def test_solve_agrees_with_cmus_own_skeleton(shared):
    """CMU solved this trial with Vicon's tools into 01_01.amc. After one rigid alignment
    over the whole trial, mtk's joint centres (no subject measurements) sit this close."""
    amc = shared("cmu-asf-amc/01/01_01.amc")
    whole = ezc3d_like_cmu_trial()
    ours = mtk.read(whole)
    theirs = mtk.read(amc, skeleton=amc.parent / "01.asf")
    assert len(ours) == len(theirs) == 2751
    pairs = {"left_hip": "lfemur", "left_knee": "ltibia", "left_ankle": "lfoot", "right_hip": "rfemur", "right_knee": "rtibia",
             "right_ankle": "rfoot", "left_shoulder": "lhumerus", "left_elbow": "lradius", "left_wrist": "lhand",
             "right_shoulder": "rhumerus", "right_elbow": "rradius", "right_wrist": "rhand"}
    p = ours.positions()[:, [ours.joint_index(k) for k in pairs]] * ours.metres_per_unit
    q = theirs.positions()[:, [theirs.joint_index(v) for v in pairs.values()]] * theirs.metres_per_unit
    x, y = p.reshape(-1, 3), q.reshape(-1, 3)
    u, _, vt = np.linalg.svd((x - x.mean(0)).T @ (y - y.mean(0)))
    d = np.diag([1, 1, np.sign(np.linalg.det(u @ vt))])
    rotation = (u @ d @ vt).T
    aligned = (x - x.mean(0)) @ rotation.T + y.mean(0)
    distance = np.linalg.norm(aligned - y, axis=1).reshape(len(p), len(pairs))
    # 3.5 cm mean measured (wrists 6 cm, ankles 2 cm): CMU's model places centres with
    # measured widths and its own offsets.
    assert distance.mean() < 0.045, distance.mean(0)
    assert distance.mean(0).max() < 0.08, dict(zip(pairs, distance.mean(0)))


def ezc3d_like_cmu_trial():
    repo = pathlib.Path(os.environ.get("MTK_CMU_C3D_REPO", "/work/.mirror/surenkum+c3d_to_xyz/repo"))
    if not repo.exists():
        pytest.skip(f"{repo} is not there (fetch surenkum/c3d_to_xyz for CMU's whole 01_01.c3d)")
    out = pathlib.Path(os.environ.get("TMPDIR", "/tmp")) / f"mtk-cmu-{os.getpid()}" / "01_01.c3d"
    if not out.exists():
        done = subprocess.run(["git", "--git-dir", str(repo), "show", "HEAD:01_01.c3d"], capture_output=True, check=True)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_bytes(done.stdout)
    return out
