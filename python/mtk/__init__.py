"""mtk from Python: read, convert, filter and generate motion capture, as NumPy arrays.

    import mtk
    clip = mtk.read("walk.amc")                 # the ASF beside it is found as the CLI finds it
    clip.positions()                            # (frames, joints, 3) world positions
    mtk.write(clip.apply("lowpass", cutoff=6), "walk.glb")
    mtk.convert("walk.amc", "walk.bvh", filters=["resample:fps=30"])

Every format, filter and synthesizer of the mtk command is here (outside plugins on
MTK_PLUGIN_PATH too); keyword options are the plugins' own, listed by mtk.plugins().
Errors raise mtk.Error (mtk.BadInputError, mtk.UsageError, mtk.FileError (an OSError
too), mtk.UnsupportedError) with the CLI's message, "walk.bvh:57:12: ...".
"""

import json as _json
import warnings as _warnings


class Warning(UserWarning):  # noqa: A001 - mtk.Warning, as mtk.Error
    """A problem mtk worked around (a guessed unit, an approximation); the CLI prints these."""


from ._mtk import (  # noqa: E402
    BadInputError,
    Clip,
    Error,
    FileError,
    IOError,  # noqa: A004 - the deprecated name of FileError; not in __all__, so * imports keep the builtin
    UnsupportedError,
    UsageError,
    convert,
    feature_names,
    features,
    load_plugins,
    motion_files,
    plugins,
    read,
    write,
)
from . import _mtk  # noqa: E402

__version__ = _mtk.__version__

__all__ = [
    "BadInputError", "Clip", "Error", "FileError", "UnsupportedError", "UsageError", "Warning",
    "convert", "evaluate", "feature_names", "features", "load_plugins", "motion_files", "plugins", "read", "read_samples",
    "synth", "train", "write",
]


def _restore_clip(state):
    """A clip from the state Clip.__reduce__ gives: what pickle (every protocol) and copy call."""
    return _mtk._clip_from_state(state)


def _from_positions(positions, parents=None, joint_names=None, fps=0, layout="auto", **options):
    """A clip from joint positions, (frames, joints, 3) or a (joints, 3) pose, solved onto a skeleton.

    parents and joint_names give the hierarchy (-1 for the root, any order); without them
    `layout` names one (smpl22, smpl24, smplh52, h36m17, coco17, blazepose33, body25,
    kinect25), or the joint count picks it. fps 0 takes the layout's own. Other keyword
    options are the positions importer's: unit, up, smooth ("auto", "off" or a noise
    level), min_confidence (with a fourth, confidence, channel). NaN marks missing points."""
    import io
    import numpy as np
    if (parents is None) != (joint_names is None):
        raise UsageError("Clip.from_positions: give parents and joint_names together, or neither (then layout=)")
    arrays = {"positions": np.ascontiguousarray(positions, dtype=np.float64)}
    if parents is not None:
        arrays["parents"] = np.asarray(parents, dtype=np.int32)
        arrays["joint_names"] = np.asarray([str(n) for n in joint_names])
    if fps:
        arrays["fps"] = np.float64(fps)
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    if layout != "auto":
        options["layout"] = layout
    return _mtk._read_bytes(buffer.getvalue(), "positions", "positions", **options)


Clip.from_positions = staticmethod(_from_positions)


def read_samples(path, **options):
    """Every clip of a file that holds several, as a list: MDM's results.npy (one per sample,
    each at its own length, its prompt in clip.properties). A file of one clip gives [clip]."""
    first = read(path, **options)
    count = int(dict(first.properties).get("samples", 1))
    return [first] + [read(path, sample=k, **options) for k in range(1, count)]


def synth(synthesizer="vrnn", frames=128, count=1, seed=0, model=None, prime=None, target=None, **options):
    """New clips from a synthesizer: mtk.synth("vrnn", frames=128, count=36, seed=7).

    model: a model file (None: the bundled one); prime: a clip to continue; target: a clip
    to arrive at after `frames` frames (in-betweening, with prime). Other keyword options
    are the synthesizer's (smooth, temperature, ground, path, facing, action, ...)."""
    if model is not None:
        options["model"] = model
    return _mtk.synth(synthesizer, frames, count, seed, prime, target, **options)


def _progress_printer(progress):
    """Callbacks for a task: (line callback, step callback, bar): the caller's own callable
    gets the printed lines; True gives a tqdm bar driven by the task's steps when tqdm is
    there, else the lines on stderr; False neither."""
    if callable(progress):
        return progress, None, None
    if not progress:
        return None, None, None
    try:
        from tqdm import tqdm
    except ImportError:
        import sys
        return (lambda line: print(line, file=sys.stderr)), None, None
    bar = tqdm()

    def step(stage, done, total, summary):
        bar.unit = stage
        bar.total = total
        bar.update(done - bar.n)
        bar.set_postfix_str(summary[:60])

    return (lambda line: bar.set_description_str(line[:60])), step, bar


def _run(synthesizer, task, data, output, progress, options):
    """The task's result (a dict) when it gives one, else the text it printed."""
    lines, step, bar = _progress_printer(progress)
    try:
        printed, result = _mtk.run_task(synthesizer, task, data, output, lines, step, **options)
    finally:
        if bar is not None:
            bar.close()
    return _json.loads(result) if result is not None else printed


def train(data, output, synthesizer="vrnn", progress=True, **options):
    """Train a model as `mtk train` does: data is a file or folder or a list of them.

    progress: True (a tqdm bar when tqdm is installed, else lines on stderr), False, or a
    callable given each progress line. Other keyword options are the task's (epochs,
    preset, threads, ...); returns what the task found (the model's path, the epoch kept,
    its losses) as a dict."""
    return _run(synthesizer, "train", data, output, progress, options)


def evaluate(data, synthesizer="vrnn", progress=False, **options):
    """Evaluate a model as `mtk eval` does; returns its figures as a dict."""
    return _run(synthesizer, "eval", data, None, progress, options)
