"""Command line: parse arguments, call the library, map errors to exit codes.

    python -m warpsph SCENE.yaml [--out DIR] [--device cpu|cuda:0] [--set section.key=value ...]
    python -m warpsph --resume DIR [--set time.t_end=VALUE ...]   (resumable keys: docs/robustness.md)
    python -m warpsph keys
    python -m warpsph study STUDY.yaml [--out DIR] [--workers N] [--overwrite] [--list]

Exit codes: 0 success, 2 bad input (one line, nothing written), 3 numerical failure (last good
snapshot kept), 4 an output could not be written (including an output folder that cannot be
created), 130 / 143 / 129 stopped by SIGINT / SIGTERM / SIGHUP after writing a checkpoint (a second
signal stops at once, with the same code: 128 + its number). docs/robustness.md gives the rules.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

from .argparsing import OneLineParser
from .errors import Interrupted, NumericalError, OutputError, SceneError


def _parser() -> argparse.ArgumentParser:
    p = OneLineParser(
        prog="python -m warpsph",
        description="Smoothed particle hydrodynamics of compressible gas (Warp kernels).",
        epilog="Also: 'python -m warpsph keys' lists every scene key; 'python -m warpsph study STUDY.yaml' "
        "sweeps scene keys and measures the speed-accuracy trade. Exit codes: 0 done, 2 bad input, "
        "3 numerical failure, 4 output not writable, 130/143/129 stopped by SIGINT/SIGTERM/SIGHUP.",
    )
    p.add_argument("scene", nargs="?", help="scene file (YAML)")
    p.add_argument("--resume", metavar="DIR", help="continue the run in DIR from its newest valid checkpoint")
    p.add_argument("--out", help="output folder (default: out/<scene name>)")
    p.add_argument("--device", help="Warp device, e.g. cpu or cuda:0 (default: the scene's)")
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override a scene value (repeatable)",
    )
    p.add_argument("--overwrite", action="store_true", help="replace the outputs in an existing output folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def _format_summary(summary: dict, out_dir) -> str:
    wall = summary["wall_time_s"]
    rate = summary["particle_updates_per_s"]
    # the rate leaves out the first step (it loads the kernels): a run of one step has none to time
    rate_text = (
        f"{rate:.3g} particle updates/s"
        if rate is not None
        else "particle updates/s not measured (no step after the first)"
    )
    lines = [
        f"{summary['scene']}: {summary['particles']} particles, {summary['steps']} steps "
        f"({summary['integrator']}, {summary['precision']}, {summary['device']}) to t = {summary['t_end']:.6g}",
        f"  wall time {wall['total']:.2f} s (start-up {wall['startup']:.2f} s, stepping {wall['stepping']:.2f} s"
        f"{' since t = 0, the runs before the resume included' if summary.get('resumed_from') else ''}, "
        f"output {wall['output']:.2f} s); {rate_text}",
    ]
    if "l1_errors" in summary:
        e = summary["l1_errors"]
        lines.append("  L1 vs exact: " + ", ".join(f"{k} {v:.4g}" for k, v in e.items()))
    if "energy_error_over_grav" in summary:
        lines.append(
            f"  energy error, largest |E - E_0| / |E_grav,0| over the run: {summary['energy_error_over_grav']:.3e}"
        )
    elif "relative_energy_change" in summary:
        lines.append(
            f"  relative change of total energy, (E_end - E_0) / |E_0|: {summary['relative_energy_change']:.3e}"
        )
    if out_dir is not None:
        lines.append(f"  outputs in {out_dir}")
    return "\n".join(lines)


def _describe_keys() -> str:
    """Every scene key with its default and meaning (``python -m warpsph keys``)."""
    from warpsph.config.scene import PLANET_BODY, SCHEMA, Key, Union

    lines = []

    def walk(prefix, node):
        if isinstance(node, Key):
            default = (
                "(required)" if node.default is not None and node.default.__class__ is object else repr(node.default)
            )
            extra = f" [{' | '.join(node.choices)}]" if node.choices else ""
            lines.append(f"  {prefix} = {default}{extra}  # {node.doc}")
        elif isinstance(node, Union):
            for kind, variant in node.variants.items():
                lines.append(f"{prefix}  (kind: {kind}) {variant.doc}")
                walk(prefix, variant)
        else:
            if prefix:
                lines.append(f"{prefix}{'  (optional section: present = on)' if node.optional else ''}")
            for name, sub in node.keys.items():
                walk(f"{prefix}.{name}" if prefix else name, sub)

    walk("", SCHEMA)
    lines.append("initial.bodies[k]  (planets: one entry per body)")
    walk("initial.bodies[k]", PLANET_BODY)
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["keys"]:
        print(_describe_keys())
        return 0
    if argv[:1] == ["study"]:  # python -m warpsph study STUDY.yaml (warpsph/studies/study.py)
        from warpsph.studies.study import main as study_main

        return study_main(argv[1:])
    parser = _parser()
    args = parser.parse_args(argv)
    if (args.scene is None) == (args.resume is None):
        parser.error("give a scene file, or --resume DIR (not both)")
    if args.resume and (args.out or args.overwrite):
        parser.error("--resume continues a run in its own folder: --out and --overwrite do not apply")
    from warpsph.config.scene import load_scene, parse_override
    from warpsph.model.parallel import available_threads

    try:
        available_threads()  # WARPSPH_THREADS, checked before anything runs
    except ValueError as exc:
        print(f"warpsph: error: {exc}", file=sys.stderr)
        return 2
    stop = _SignalStop()
    try:
        from .run import UnstableTimeStepWarning, resume, run

        with warnings.catch_warnings(), stop:
            warnings.simplefilter("always", UnstableTimeStepWarning)
            warnings.showwarning = lambda message, category, *a, **k: print(
                f"warpsph: warning: {message}", file=sys.stderr
            )
            overrides = dict(parse_override(text) for text in args.overrides)
            if args.resume:
                result = resume(
                    args.resume,
                    device=args.device,
                    progress=not args.quiet,
                    should_stop=stop.reason,
                    overrides=overrides,
                )
                scene = None
            else:
                scene = load_scene(args.scene, overrides)
                out_dir = Path(args.out) if args.out else Path("out") / scene["scene"]["name"]
                result = run(
                    scene,
                    out_dir=out_dir,
                    device=args.device,
                    progress=not args.quiet,
                    overwrite=args.overwrite,
                    should_stop=stop.reason,
                )
    except SceneError as exc:
        print(f"warpsph: error: {exc}", file=sys.stderr)
        return 2
    except NumericalError as exc:
        print(f"warpsph: {exc}", file=sys.stderr)
        return 3
    except OutputError as exc:
        print(f"warpsph: error: {exc}", file=sys.stderr)
        return 4
    except Interrupted as exc:
        print(f"warpsph: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:  # SIGINT before the handler is in place
        print("warpsph: interrupted", file=sys.stderr)
        return 130
    print(_format_summary(result.summary, result.out_dir))
    render = (scene or _scene_of(result.out_dir))["render"] if result.out_dir is not None else None
    if render is not None:
        from .render_hook import render_outputs

        return render_outputs(result.out_dir)
    return 0


def _scene_of(out_dir):
    from warpsph.config.scene import Scene, resolve
    from warpsph.config.yaml_safe import load_file

    return Scene(resolve(load_file(Path(out_dir) / "scene.yaml", "resolved scene")))


class _SignalStop:
    """SIGINT/SIGTERM/SIGHUP (a closed terminal or ssh session): the first asks the run to stop
    after the current step (it writes a checkpoint); a second one stops at once."""

    def __init__(self):
        self.received = None
        self.previous = {}

    def reason(self):
        return self.received

    def _handle(self, signum, frame):
        import os
        import signal

        if self.received is not None:
            # Stop here, in the handler: an exception raised from a handler surfaces wherever the
            # main thread is, and inside a callback Python prints and ignores it ("Exception
            # ignored in ...") and the run goes on. Every file is written atomically, so none is
            # left half-written under its name; the folder's lock goes with the process.
            name = signal.Signals(signum).name
            print(f"\nwarpsph: interrupted by a second {name}: stopped at once, without a checkpoint", file=sys.stderr)
            sys.stderr.flush()
            os._exit(128 + signum)
        self.received = signal.Signals(signum).name
        print(
            f"\nwarpsph: {self.received} received: finishing the step and writing a checkpoint (again to stop at once)",
            file=sys.stderr,
        )

    def __enter__(self):
        import signal
        import threading

        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
                self.previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc):
        import signal

        for sig, handler in self.previous.items():
            signal.signal(sig, handler)
        return False
