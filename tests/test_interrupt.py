"""Ctrl-C and SIGTERM stop a run with its record whole (seahelm.interrupt, `seahelm run`).

The signal times are random: the seed is fresh each session (SEAHELM_SIGNAL_SEED repeats one)
and is in every failure's message. `seahelm bench signals` runs the same at length.
"""

from __future__ import annotations

import json
import os
import random
import signal
from pathlib import Path

import pytest

from seahelm import interrupt
from seahelm.bench.signals import (
    interrupted_run,
    log_readable,
    report,
    report_matches,
    write_scenario,
)
from seahelm.logs.mcap_log import RunLog
from seahelm.logs.report import read_log, replay
from seahelm.runner import run_scenario
from seahelm.scenario import load_scenario

SEED = int(os.environ.get("SEAHELM_SIGNAL_SEED", random.SystemRandom().randrange(2**32)))
#: runs signalled at a random time per signal: `make acceptance` several (`seahelm bench
#: signals` 20), `make test` one, a fresh random time each session
RUNS_PER_SIGNAL = 4 if os.environ.get("SEAHELM_ACCEPTANCE") == "full" else 1
HANG_S = 120.0  # a run that has not stopped by then never will (the defect: it goes on)


@pytest.fixture(autouse=True)
def _no_request_left() -> None:
    interrupt.reset()


def test_the_first_signal_asks_the_second_interrupts_and_handlers_come_back() -> None:
    before = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)
    with interrupt.signals_stop_runs():
        os.kill(os.getpid(), signal.SIGTERM)  # this process lives on
        assert interrupt.requested() == "SIGTERM"
        with pytest.raises(KeyboardInterrupt):  # the second: as without the handlers
            os.kill(os.getpid(), signal.SIGINT)
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == before


def test_a_requested_stop_ends_the_run_at_that_tick_and_the_report_says_so(
    tmp_path: Path,
) -> None:
    sc = load_scenario("open-water").model_copy(update={"duration_s": 60.0})
    stop_at_s = float(random.Random(SEED).randrange(2, 40))
    asked: list[float] = []

    def progress(t_s: float, total_s: float) -> None:
        if t_s >= stop_at_s and not asked:
            asked.append(t_s)
            interrupt.request(signal.SIGINT)

    with RunLog(tmp_path / "run.mcap", sc, sc.seed, "oracle") as log:
        result = run_scenario(sc, perception="oracle", progress=progress, observe=log.attach)
        log.finish(result.summary)
    s = result.summary
    assert s["interrupted"] and s["interrupted_by"] == "SIGINT", f"seed {SEED}"
    assert asked and asked[0] - 1.0 <= s["sim_time_s"] <= asked[0], f"seed {SEED}: {s}"
    again = replay(read_log(tmp_path / "run.mcap")).summary
    assert again == s, f"seed {SEED}"


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=lambda s: s.name)
def test_a_signal_at_a_random_time_stops_the_run_with_its_record(
    sig: signal.Signals, tmp_path: Path
) -> None:
    rng = random.Random(f"{SEED}-{sig.name}")
    scenario = write_scenario(tmp_path)
    for i in range(RUNS_PER_SIGNAL):
        perception = rng.choice(("oracle", "camera"))
        delay_s = rng.uniform(0.0, 4.0)
        why = f"seed {SEED}, {sig.name} {delay_s:.2f} s into the run #{i} ({perception})"
        done = interrupted_run(
            scenario, tmp_path / f"run{i}", sig, delay_s, perception, timeout_s=HANG_S
        )
        assert done.exit_s is not None, f"{why}: the run went on"
        assert done.stop_s is not None, f"{why}: run.mcap was never finished"
        assert done.returncode == 128 + sig, f"{why}: {done.output}"
        assert f"stopped by {sig.name}" in " ".join(done.output.split()), why
        assert log_readable(done.out / "run.mcap"), why
        summary = json.loads((done.out / "summary.json").read_text())
        assert summary["interrupted"] and summary["interrupted_by"] == sig.name, why
        # the plots are left to the report, which makes them from the log
        assert not (done.out / "trajectory.png").exists(), why
        answer, _ = report(done.out / "run.mcap", tmp_path / f"report{i}")
        assert answer.returncode == 0, f"{why}: {answer.stderr}"
        assert f"stopped by {sig.name}" in " ".join(answer.stderr.split()), answer.stderr
        assert report_matches(done.out, tmp_path / f"report{i}"), why
