#!/usr/bin/env python3
"""Convert every motion file of a corpus, or extract its VRNN features, on a Dask cluster.

One output per input, at the same relative path as `mtk convert DIR OUT --to FORMAT`
writes it (and with the same bytes), a progress bar, and a summary of the files that
failed; a failing file never stops the job.

    # on this machine: a LocalCluster of 2 worker processes
    python3 corpus_job.py ../shared/data/cmu-bvh out/ --to bvh --workers 2
    # on a cluster: the scheduler's address (dask-scheduler, dask-worker on each machine;
    # every worker needs mtk installed and the corpus at the same path)
    python3 corpus_job.py /data/mocap out/ --to npz --scheduler tcp://10.0.0.5:8786
    # the 58 VRNN features per frame of each file, as .npy
    python3 corpus_job.py ../shared/data/cmu-asf-amc feats/ --features

Only paths and strings cross between machines: each worker reads its files itself.
"""
import argparse
import json
import os
import pathlib
import sys
import time


def convert_file(source, output, to_format, filters, options):
    """Runs on a worker: one conversion; returns (source, error message or None)."""
    import mtk
    try:
        mtk.convert(source, output, filters=filters, to_format=to_format, **options)
        return source, None
    except mtk.Error as error:
        message = str(error)
        # The CLI's form: the file first, unless the message already names it.
        return source, message if error.file else f"{source}: {message}"


def features_file(source, output, filters, options):
    """Runs on a worker: the VRNN features of one file as a (frames, 58) .npy."""
    import numpy
    import mtk
    try:
        clip = mtk.read(source, **options)
        if filters:
            clip = clip.apply(filters)
        features = mtk.features(clip)
        os.makedirs(os.path.dirname(output) or ".", exist_ok=True)
        partial = output + ".partial"  # renamed into place whole, as mtk writes its outputs
        with open(partial, "wb") as out:
            numpy.save(out, features)
        os.replace(partial, output)
        return source, None
    except mtk.Error as error:
        message = str(error)
        return source, message if error.file else f"{source}: {message}"


def plan(root, out_root, extension, from_format):
    """(source, output) pairs as the CLI's folder conversion makes them; inputs that would
    write the same output are failures, not overwrites."""
    import mtk
    files = mtk.motion_files(root, from_format)
    by_output, jobs, failures = {}, [], []
    for source in files:
        relative = os.path.relpath(source, root)
        output = os.path.join(out_root, os.path.splitext(relative)[0] + extension)
        by_output.setdefault(output, []).append(source)
    for output, sources in by_output.items():
        if len(sources) == 1:
            jobs.append((sources[0], output))
        else:
            for s in sources:
                others = ", ".join(os.path.basename(o) for o in sources if o != s)
                failures.append(f"{s}: would write {output}, as {others} would; not converted (convert them one by one)")
    return files, jobs, failures


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("input", help="corpus folder")
    parser.add_argument("output", help="output folder")
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("--to", help="exporter: bvh, glb, csv, npz, exr, ...")
    what.add_argument("--features", action="store_true", help="write the VRNN's features as .npy")
    parser.add_argument("--filter", action="append", default=[], help="NAME[:KEY=VALUE,...], as mtk convert --filter")
    parser.add_argument("--opt", action="append", default=[], help="KEY=VALUE for the importer or exporter")
    parser.add_argument("--from", dest="from_format", default="", help="only files of this importer")
    parser.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster here)")
    parser.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    parser.add_argument("--summary", help="also write the summary as JSON to this file")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)

    import mtk
    from dask.distributed import Client, LocalCluster, as_completed

    options = dict(item.split("=", 1) for item in args.opt)
    if args.features:
        extension = ".npy"
    else:
        exporter = next((p for p in mtk.plugins() if p["kind"] == "exporter" and p["name"] == args.to), None)
        if exporter is None or not exporter["extensions"]:
            print(f"corpus_job: no exporter named {args.to} (mtk.plugins() lists them)", file=sys.stderr)
            return 1
        extension = "." + exporter["extensions"][0]
    try:
        files, jobs, failures = plan(args.input, args.output, extension, args.from_format)
    except mtk.Error as error:
        print(f"corpus_job: {error}", file=sys.stderr)
        return 1
    if not files:
        print(f"corpus_job: no motion files found under {args.input}", file=sys.stderr)
        return 1

    start = time.perf_counter()
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        # One thread per process: mtk releases the GIL, but a crash in one file then costs
        # only its own process (Dask restarts it and the job goes on).
        client = Client(LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None))
    try:
        if args.features:
            futures = [client.submit(features_file, s, o, args.filter, options, key=f"features-{s}") for s, o in jobs]
        else:
            futures = [client.submit(convert_file, s, o, args.to, args.filter, options, key=f"convert-{s}") for s, o in jobs]
        source_of = {f.key: s for f, (s, _) in zip(futures, jobs)}
        bar = None
        if not args.quiet:
            try:
                from tqdm import tqdm
                bar = tqdm(total=len(files), unit="file", initial=len(failures))
            except ImportError:
                pass
        for future in as_completed(futures):
            try:
                _, error = future.result()
            except Exception as lost:  # the worker died on this file (Dask gave up retrying it)
                error = f"{source_of[future.key]}: the worker running it failed: {lost!r}"
            if error:
                failures.append(error)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(failed=len(failures))
        if bar is not None:
            bar.close()
    finally:
        client.close()
    seconds = time.perf_counter() - start

    failures.sort()
    summary = {"files": len(files), "converted": len(files) - len(failures), "failed": len(failures), "seconds": round(seconds, 3),
               "files_per_second": round(len(files) / seconds, 2), "failures": failures}
    for line in failures:
        print(f"failed: {line}", file=sys.stderr)
    print(f"{summary['converted']} of {len(files)} files converted in {seconds:.1f} s ({summary['files_per_second']} files/s)"
          + (f"; {len(failures)} failed" if failures else ""), file=sys.stderr)
    if args.summary:
        pathlib.Path(args.summary).write_text(json.dumps(summary, indent=2) + "\n")
    return 2 if failures else 0  # as mtk convert: 2 when some file failed


if __name__ == "__main__":
    sys.exit(main())
