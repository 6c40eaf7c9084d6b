"""The progress display where stderr is not a terminal: a line per tenth, 100 % once, at the end."""

import io

from warpsph.progress import LineProgress, progress_bar


def lines_of(total, steps, initial=0.0, close=True):
    out = io.StringIO()
    bar = LineProgress(total, initial, out)
    t = initial
    for dt in steps:
        bar.set_postfix_str(f"dt {dt:g}")
        bar.update(min(t + dt, total) - bar.n)
        t += dt
    if close:
        bar.close()
    return out.getvalue().splitlines()


def test_one_line_per_tenth_and_the_last_once():
    # ~1000 uneven steps over t = 0..8 (a collision takes ~900): 10 lines, not 1000
    steps = [0.004 + 0.008 * (k % 3) / 2 for k in range(1010)]
    lines = lines_of(8.0, steps)
    assert [ln.split("%")[0].strip() for ln in lines] == [str(p) for p in range(10, 101, 10)]
    assert sum("100%" in ln for ln in lines) == 1 and lines[-1].startswith("100%")


def test_a_big_step_over_several_tenths_gives_one_line_and_no_early_100():
    lines = lines_of(1.0, [0.05, 0.9, 0.05], close=False)
    assert [ln.split("%")[0].strip() for ln in lines] == ["95"]  # 0.95 crossed 10 %..90 %: one line
    assert not any(ln.startswith("100%") for ln in lines)


def test_a_run_stopped_early_never_says_100():
    assert not any(ln.startswith("100%") for ln in lines_of(1.0, [0.1] * 5))


def test_resumed_run_counts_from_where_it_was():
    lines = lines_of(1.0, [0.1] * 6, initial=0.4)
    assert [ln.split("%")[0].strip() for ln in lines] == ["50", "60", "70", "80", "90", "100"]


def test_a_terminal_gets_tqdm():
    class Tty(io.StringIO):
        def isatty(self):
            return True

    assert not isinstance(progress_bar(1.0, 0.0, Tty()), LineProgress)
    assert isinstance(progress_bar(1.0, 0.0, io.StringIO()), LineProgress)
