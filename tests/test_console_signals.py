"""A run's console may fail, the run may not; signals stop a run resumably with 128 + signum;
empty option values are refused; a one-step run prints its summary."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import ROOT, SCENES

from warpsph import cli
from warpsph.io.checkpoint import read_checkpoint
from warpsph.studies.study import _parser as study_parser

TINY = ["--set", "time.t_end=0.02", "--set", "time.output_interval=0.01"]


def run_shell(command: str, cwd, timeout=120):
    """``python -m ...`` through a shell, so that ``>&-`` really closes a descriptor."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run(
        ["bash", "-c", f"{command}"], cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env
    )


def snapshot_bytes(out: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted((out / "snapshots").glob("*.hdf5"))}


@pytest.fixture(scope="module")
def plain_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("console") / "plain"
    done = run_shell(f"{sys.executable} -m warpsph {SCENES / 'sod.yaml'} --out {out} {' '.join(TINY)}", ROOT)
    assert done.returncode == 0, done.stderr
    return out


@pytest.mark.parametrize(
    "redirect",
    ["1>&-", "1>&- 2>&-", ">/dev/full 2>/dev/full", "2>&- | true"],
    ids=["stdout-closed", "both-closed", "both-full", "stderr-closed-stdout-pipe-gone"],
)
def test_a_run_with_a_failing_console_completes_with_exit_0(redirect, plain_run, tmp_path):
    """Progress lines (no --quiet) and the summary go to a closed, full or abandoned console:
    the outputs are those of a run with a console, the exit code 0, no traceback."""
    out = tmp_path / "run"
    # pipefail: the exit code of a pipeline is warpsph's
    done = run_shell(
        f"set -o pipefail; {sys.executable} -m warpsph {SCENES / 'sod.yaml'} --out {out} {' '.join(TINY)} {redirect}",
        tmp_path,
    )
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr + done.stdout
    assert json.loads((out / "summary.json").read_text())["status"] == "completed"
    assert snapshot_bytes(out) == snapshot_bytes(plain_run)


def test_render_with_a_failing_console_completes(plain_run, tmp_path):
    """python -m render on a closed stdout and a full stderr: the figure is written, exit 0."""
    done = run_shell(f"{sys.executable} -m render {plain_run} --overwrite 1>&- 2>/dev/full", tmp_path)
    assert done.returncode == 0, done.stderr
    assert (plain_run / "profiles.png").stat().st_size > 0


# ------------------------------------------------------------------------------ signals

LONG = ["--set", "initial.particles=3200", "--set", "hydro.smoothing.length=0.00125"]


def start_until_stepping(out: Path, extra=()):
    """A sod run long enough to be still running; returns once it reports steps."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "warpsph", str(SCENES / "sod.yaml"), "--out", str(out), *LONG, *extra],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.time() + 120
    lines = []
    for line in proc.stderr:  # progress lines (a pipe: one per tenth of the run)
        lines.append(line)
        if "step " in line:
            return proc, lines
        assert time.time() < deadline
    pytest.fail(f"the run ended before stepping: {''.join(lines)}")


def test_sighup_checkpoints_and_exits_129(tmp_path):
    out = tmp_path / "run"
    proc, _ = start_until_stepping(out)
    proc.send_signal(signal.SIGHUP)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 129, err
    assert "interrupted by SIGHUP" in err and "--resume" in err and "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["reason"] == "SIGHUP"
    # the checkpoint is the one a SIGTERM writes (tests/test_checkpoint.py resumes those to the end)
    assert read_checkpoint(summary["checkpoint"]).step == summary["steps"]


def test_second_sigterm_exits_143_at_once_and_resume_says_how_to_go_on(tmp_path, capsys):
    """Two SIGTERMs before any checkpoint: exit 143 at once, no checkpoint; --resume then says in
    one line that there is none, when they are written, and to start again with --overwrite."""
    out = tmp_path / "run"
    big = ["--set", "initial.particles=25600", "--set", "hydro.smoothing.length=0.00015625"]  # ~0.1 s a step
    proc = subprocess.Popen(
        [sys.executable, "-m", "warpsph", str(SCENES / "sod.yaml"), "--out", str(out), *big],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.time() + 120
    while not (out / "frames" / "frame_00000.vtp").exists():  # the output at t = 0: stepping is next
        assert proc.poll() is None and time.time() < deadline
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    for line in proc.stderr:  # a second signal only once the first is handled (signals do not queue)
        if "SIGTERM received" in line:
            break
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert "second SIGTERM" in err and "Traceback" not in err
    assert not list(out.glob("checkpoints/*.hdf5"))
    code = cli.main(["--resume", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert "no checkpoint to resume from" in err and "checkpoints.wall_interval" in err and "--overwrite" in err


# ------------------------------------------------------------------------------ empty strings


def string_options(parser):
    """(flag or positional name, argv prefix) of every option of ``parser`` that takes a value."""
    for action in parser._actions:
        if action.nargs == 0 or action.dest == "help":
            continue
        yield (action.option_strings[-1] if action.option_strings else action.metavar or action.dest), action


def empty_argv(action, positional):
    if action.option_strings:
        return [positional, f"{action.option_strings[-1]}="] if positional else [f"{action.option_strings[-1]}="]
    return [""]


@pytest.mark.parametrize(
    "name, action", list(string_options(cli._parser())), ids=lambda v: v if isinstance(v, str) else ""
)
def test_empty_values_of_the_run_command_line_are_refused(name, action, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    positional = None if name in ("scene", "--resume") else str(SCENES / "sod.yaml")  # --resume takes no scene
    argv = empty_argv(action, positional)
    with pytest.raises(SystemExit) as info:
        cli.main(argv)
    err = capsys.readouterr().err
    assert info.value.code == 2 and err.count("\n") == 1 and name in err and "empty" in err, err
    assert not list(tmp_path.iterdir())  # nothing written (no out/)


@pytest.mark.parametrize(
    "name, action", list(string_options(study_parser())), ids=lambda v: v if isinstance(v, str) else ""
)
def test_empty_values_of_the_study_command_line_are_refused(name, action, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    positional = None if name == "study" else str(SCENES / "studies" / "quick.yaml")
    with pytest.raises(SystemExit) as info:
        cli.main(["study", *empty_argv(action, positional)])
    err = capsys.readouterr().err
    assert info.value.code == 2 and err.count("\n") == 1 and name in err, err
    assert not list(tmp_path.iterdir())


def test_empty_values_of_the_render_command_line_are_refused(plain_run, capsys):
    from render.cli import main, make_parser

    before = sorted(p.name for p in plain_run.iterdir())
    for name, action in string_options(make_parser()):
        if action.type not in (None, str):
            continue
        code = main(empty_argv(action, None if name == "OUT_DIR" else str(plain_run)))
        err = capsys.readouterr().err
        # an option of fixed choices refuses '' as one of them
        assert code == 2 and err.count("\n") == 1 and name in err and ("empty" in err or "invalid choice" in err), (
            name,
            err,
        )
    assert sorted(p.name for p in plain_run.iterdir()) == before


@pytest.mark.parametrize(
    "address", ["tls://127.0.0.1:8786", "wss://h:1", "ucx://127.0.0.1:8786", "foo://h:1", "tcp://", "host"]
)
def test_scheduler_schemes_that_cannot_work_are_refused(address, tmp_path, capsys):
    out = tmp_path / "study"
    code = cli.main(["study", str(SCENES / "studies" / "quick.yaml"), "--out", str(out), "--scheduler", address])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "--scheduler" in err and "tcp://HOST:PORT" in err, err
    assert not out.exists()


# ------------------------------------------------------------------------------ one step


@pytest.mark.parametrize("method", ["rk45", "leapfrog"])
def test_a_run_of_one_step_prints_its_summary(method, tmp_path, capsys):
    """t_end below the first step: one step, the outputs, a final checkpoint and the summary
    line (the rate, which leaves out the first step, is not measured: null in summary.json)."""
    out = tmp_path / "run"
    code = cli.main(
        [
            str(SCENES / "sod.yaml"),
            "--out",
            str(out),
            "--quiet",
            "--set",
            f"integrator.method={method}",
            "--set",
            "time.t_end=1e-5",
            "--set",
            "time.output_interval=1e-5",
        ]
    )
    captured = capsys.readouterr()
    assert code == 0, captured.err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] == 1 and summary["particle_updates_per_s"] is None
    assert "1 steps" in captured.out and "particle updates/s not measured" in captured.out
    assert (out / summary["checkpoint"]).exists()
