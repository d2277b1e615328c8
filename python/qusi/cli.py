"""python -m qusi plot RUN.h5 --out DIR [--times T1,T2,...] [--color FIELD] [--animate gif|mp4|none]
python -m qusi arch RUN.h5 --out DIR [--times T1,T2,...] [--shoreline RES]
python -m qusi ensemble-plots DIR [--out PLOTS]   (qusi.ensemble, docs/ensembles.md)

Writes DIR/snapshot-<t>s.png for each time (default: the first and the last frame; all with the
same colour limits and axes) and DIR/animation.gif or .mp4. Exit codes as qusi's
(app/exit_codes.hpp): 0 ok, 1 internal error, 2 bad input (nothing written).
"""

import argparse
import os
import shutil
import sys

EXIT_OK, EXIT_INTERNAL, EXIT_BAD_INPUT = 0, 1, 2


class BadInput(Exception):
    pass


def _parser():
    from . import plot

    p = argparse.ArgumentParser(prog="qusi", description="QuSI-DEM run files: pictures.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    pp = sub.add_parser("plot", help="snapshots and an animation of a run file",
                        description="Draw a run's elements: DIR/snapshot-<t>s.png per time and "
                        "DIR/animation.gif (or .mp4). Exit codes: 0 ok, 1 internal error, "
                        "2 bad input (nothing written).")
    pp.add_argument("run", metavar="RUN.h5", help="run file written by qusi run")
    pp.add_argument("--out", required=True, metavar="DIR", help="output directory (created)")
    pp.add_argument("--times", metavar="T1,T2,...",
                    help="snapshot times in s, comma-separated (the nearest frame each; default: "
                    "the first and the last frame)")
    pp.add_argument("--color", default="speed", choices=plot.field_names(),
                    help="colour field (default speed)")
    pp.add_argument("--animate", default="gif", choices=("gif", "mp4", "none"),
                    help="animation format (default gif)")
    pp.add_argument("--fps", type=float, default=8.0, help="animation frames per second (> 0)")
    pp.add_argument("--max-frames", type=int, default=None, metavar="N",
                    help="at most N evenly spaced frames in the animation (>= 1; default all)")
    pp.add_argument("--dpi", type=int, default=150, help="snapshot resolution (>= 50; default 150)")
    pp.add_argument("--shoreline", default=None, choices=("c", "l", "i", "h", "f"),
                    help="draw the GSHHG shorelines of this resolution over the elements "
                         "(needs the compiled bindings; default none)")
    pp.add_argument("--watch", action="store_true",
                    help="follow a run that is being written: redraw its last frame to "
                         "DIR/latest.png whenever a new frame is complete, until the run ends "
                         "(or no frame came for --stale seconds); the file may appear later")
    pp.add_argument("--interval", type=float, default=2.0, metavar="S",
                    help="--watch: seconds between looks at the file (> 0; default 2)")
    pp.add_argument("--stale", type=float, default=120.0, metavar="S",
                    help="--watch: stop after S seconds without a new frame (> 0; default 120)")
    pa = sub.add_parser("arch", help="the ice-arch pictures and summary of a run file",
                        description="From RUN.h5:/diagnostics/arch (docs/arch-diagnostics.md): "
                        "DIR/arch-flux.png, arch-position.png, arch-speed-<t>s.png and "
                        "arch-damage-<t>s.png at each time, arch-speed.gif and arch.md. Exit "
                        "codes: 0 ok, 1 internal error, 2 bad input (nothing written).")
    pa.add_argument("run", metavar="RUN.h5", help="run file of a case with [diagnostics.arch]")
    pa.add_argument("--out", required=True, metavar="DIR", help="output directory (created)")
    pa.add_argument("--times", metavar="T1,T2,...",
                    help="snapshot and edge-profile times in s (default: the start, a third, two "
                    "thirds and the end of the run)")
    pa.add_argument("--shoreline", default="i", choices=("none", "c", "l", "i", "h", "f"),
                    help="GSHHG shoreline resolution drawn over the floes (default i)")
    pa.add_argument("--no-animation", action="store_true", help="no GIF")
    ep = sub.add_parser("ensemble-plots", help="pictures of an ensemble run by qusi ensemble",
                        description="Draw an ensemble's area-flux curves, its arch against the "
                        "varied keys and the spread over the seeds (docs/ensembles.md) into "
                        "DIR/plots. Exit codes: 0 ok, 1 internal error, 2 bad input.")
    ep.add_argument("dir", metavar="DIR", help="the --out folder of qusi ensemble")
    ep.add_argument("--out", default=None, metavar="PLOTS",
                    help="output directory (default DIR/plots; created)")
    ep.add_argument("--quiet", action="store_true", help="do not print the files written")
    return p


def ensemble_plots_command(args):
    from . import ensemble

    try:
        paths = ensemble.make_plots(args.dir, args.out)
    except ensemble.BadEnsemble as e:
        raise BadInput(str(e)) from None
    if not args.quiet:
        for p in paths:
            print(p)
    return EXIT_OK


def _open_run(path):
    """The run file at path, or BadInput saying why it is not one."""
    from . import run as qrun

    try:
        return qrun.open(path)
    except (qrun.NotARunFile, OSError) as e:
        raise BadInput(f"{e}; allowed: a run file written by qusi run (HDF5, format "
                       f"'qusi-run')") from None


def _check_picture_options(args):
    """The options of the pictures themselves, shared by snapshots and --watch."""
    if args.dpi < 50:
        raise BadInput(f"--dpi {args.dpi}: allowed an integer >= 50")
    if args.shoreline is not None:
        from . import _core

        if _core is None:
            raise BadInput("--shoreline needs the compiled bindings qusi._core, which were not "
                           "found (docs/python-bindings.md); allowed: no --shoreline, or build "
                           "them")
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise BadInput(f"--out {args.out}: exists and is not a directory; allowed: a directory "
                       "(created if missing)")


def _plan(args):
    """Everything checked before anything is written: (run, frames, out paths)."""
    path = args.run
    if not os.path.isfile(path):
        raise BadInput(f"{path}: no such file; allowed: a run file written by qusi run (HDF5)")
    run = _open_run(path)
    if run.n_frames == 0:
        raise BadInput(f"{path}: the run has no complete frame yet; allowed: a run file with at "
                       "least one frame")
    t0, t1 = float(run.times[0]), float(run.times[-1])
    if args.times is None:
        frames = sorted({0, run.n_frames - 1})
    else:
        frames = []
        for text in args.times.split(","):
            try:
                t = float(text)
            except ValueError:
                raise BadInput(f"--times: {text.strip()!r} is not a number; allowed: "
                               f"comma-separated times in s from {t0:g} to {t1:g} "
                               f"(the frames of {path})") from None
            try:
                frames.append(run.frame_index(t))
            except ValueError:
                raise BadInput(f"--times: {t:g} s is outside the run {path}; allowed: times from "
                               f"{t0:g} to {t1:g} s") from None
        frames = sorted(set(frames))
    if not args.fps > 0:
        raise BadInput(f"--fps {args.fps:g}: allowed a number > 0")
    if args.max_frames is not None and args.max_frames < 1:
        raise BadInput(f"--max-frames {args.max_frames}: allowed an integer >= 1")
    if args.animate == "mp4":
        import matplotlib

        ffmpeg = matplotlib.rcParams["animation.ffmpeg_path"]
        if shutil.which(ffmpeg) is None:
            raise BadInput(f"--animate mp4 needs ffmpeg ({ffmpeg!r} is not on PATH); allowed: "
                           "gif, none, or mp4 with ffmpeg installed")
    _check_picture_options(args)
    return run, frames


def watch_command(args):
    from . import plot

    if not args.interval > 0 or not args.stale > 0:
        raise BadInput(f"--interval {args.interval:g}, --stale {args.stale:g}: allowed numbers > 0")
    _check_picture_options(args)
    if os.path.exists(args.run):  # a file that is there already must be a run file
        _open_run(args.run).close()
    os.makedirs(args.out, exist_ok=True)
    out = os.path.join(args.out, "latest.png")

    def said(run, k):
        print(f"{out}: frame {k}, t = {float(run.times[k]):g} s", flush=True)

    n = plot.watch(args.run, out=out, color=args.color, interval_s=args.interval,
                   stale_s=args.stale, dpi=args.dpi, on_update=said,
                   shoreline=args.shoreline)
    if n == 0:
        raise BadInput(f"{args.run}: no frame appeared within --stale {args.stale:g} s")
    return EXIT_OK


def plot_command(args):
    from . import plot

    if args.watch:
        return watch_command(args)
    run, frames = _plan(args)
    with run:
        os.makedirs(args.out, exist_ok=True)
        vlim = plot.limits(run, args.color, frames)
        for k in frames:
            out = os.path.join(args.out, f"snapshot-{float(run.times[k]):g}s.png")
            plot.snapshot(run, time=float(run.times[k]), color=args.color, out=out, vlim=vlim,
                          frames_for_limits=frames, dpi=args.dpi, shoreline=args.shoreline)
            print(out)
        if args.animate != "none":
            out = os.path.join(args.out, f"animation.{args.animate}")
            plot.animate(run, out=out, color=args.color, fps=args.fps,
                         max_frames=args.max_frames, shoreline=args.shoreline)
            print(out)
    return EXIT_OK


def arch_command(args):
    from . import arch

    run = _open_run(args.run)
    with run:
        try:
            arch.read(run)
        except arch.NoArchDiagnostics as e:
            raise BadInput(str(e)) from None
    times = None
    if args.times:
        try:
            times = [float(x) for x in args.times.split(",")]
        except ValueError:
            raise BadInput(f"--times {args.times!r}: allowed: comma-separated times in s") from None
    shoreline = None if args.shoreline == "none" else args.shoreline
    for p in arch.report(args.run, args.out, times=times, shoreline=shoreline,
                         animate=not args.no_animation):
        print(p)
    return EXIT_OK


def main(argv=None):
    parser = _parser()
    args = parser.parse_args(argv)  # bad options: argparse prints usage and exits with 2
    try:
        if args.command == "plot":
            return plot_command(args)
        if args.command == "arch":
            return arch_command(args)
        if args.command == "ensemble-plots":
            return ensemble_plots_command(args)
    except BadInput as e:
        sys.stderr.write(f"qusi {args.command}: error: {e}\n")
        return EXIT_BAD_INPUT
    except Exception as e:  # noqa: BLE001 - an unexpected failure is an internal error
        sys.stderr.write(f"qusi {args.command}: internal error: {type(e).__name__}: {e}\n")
        return EXIT_INTERNAL
    return EXIT_INTERNAL
