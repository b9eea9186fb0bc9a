"""Hostile or careless scenario files: each is refused at load with exit code 2 and one short
line naming the file, the field and what was expected, never a traceback, a hang or a run of
meaningless numbers."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from seahelm.errors import ScenarioError
from seahelm.scenario import load_scenario

ECHO_CHARS = 80  # what an error may echo of a value, at most

GOOD = """\
name: tiny
duration_s: 10
mission:
  waypoints:
    - {east_m: 10.0, north_m: 0.0}
"""

NON_FINITE = {
    "start-east-nan": ("vessel: {start: {east_m: .nan}}\n", "vessel.start.east_m"),
    "start-north-inf": ("vessel: {start: {north_m: .inf}}\n", "vessel.start.north_m"),
    "start-heading-nan": ("vessel: {start: {heading_deg: .nan}}\n", "vessel.start.heading_deg"),
    "current-inf": (
        "environment: {current: {east_mps: -.inf, north_mps: 0}}\n",
        "environment.current.east_mps",
    ),
    "obstacle-nan": (
        "obstacles: [{east_m: .nan, north_m: 0, length_m: 4, width_m: 2}]\n",
        "obstacles.0.east_m",
    ),
    "obstacle-size-inf": (
        "obstacles: [{east_m: 5, north_m: 0, length_m: .inf, width_m: 2}]\n",
        "obstacles.0.length_m",
    ),
    "obstacle-speed-nan": (
        "obstacles: [{east_m: 5, north_m: 0, length_m: 4, width_m: 2, "
        "velocity: {east_mps: .nan}}]\n",
        "obstacles.0.velocity.east_mps",
    ),
    "gnss-noise-inf": ("sensors: {gnss: {noise_std_m: .inf}}\n", "sensors.gnss.noise_std_m"),
}


def _write(tmp_path: Path, text: str | bytes, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return path


@pytest.mark.parametrize("case", list(NON_FINITE))
def test_nan_and_infinity_are_refused_naming_the_field(case: str, tmp_path: Path) -> None:
    extra, field = NON_FINITE[case]
    with pytest.raises(ScenarioError, match=rf"s.yaml: {field}: expected a finite number"):
        load_scenario(_write(tmp_path, GOOD + extra))


def test_nan_in_a_waypoint_cruise_speed_and_duration_is_refused(tmp_path: Path) -> None:
    for text, field in (
        (GOOD.replace("east_m: 10.0", "east_m: .nan"), "mission.waypoints.0.east_m"),
        (GOOD.replace("duration_s: 10", "duration_s: .inf"), "duration_s"),
        (GOOD + "  cruise_speed_mps: .nan\n", "mission.cruise_speed_mps"),
    ):
        with pytest.raises(ScenarioError, match=rf"{field}: expected a finite number"):
            load_scenario(_write(tmp_path, text))


@pytest.mark.parametrize(
    ("extra", "field"),
    [
        ("sensors: {gnss: {rate_hz: 1.0e-300}}\n", "sensors.gnss.rate_hz"),
        ("control: {path_following: {rate_hz: 1.0e+6}}\n", "control.path_following.rate_hz"),
        ("control: {inner_loop: {rate_hz: 1.0e+6}}\n", "control.inner_loop.rate_hz"),
        ("vessel: {length_m: 1.0e+308}\n", "vessel.length_m"),
        ("vessel: {mass_kg: 1.0e+300}\n", "vessel.mass_kg"),
    ],
    ids=["gnss-rate", "control-rate", "inner-loop-rate", "length", "mass"],
)
def test_values_that_make_a_run_meaningless_are_refused(
    extra: str, field: str, tmp_path: Path
) -> None:
    with pytest.raises(ScenarioError, match=rf"s.yaml: {field}: expected (less|greater)"):
        load_scenario(_write(tmp_path, GOOD + extra))


@pytest.mark.parametrize(
    "raw",
    [
        b"name: caf\xe9\nduration_s: 10\n",  # Latin-1
        bytes(range(256)) * 4,  # binary
        b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR",
    ],
    ids=["latin-1", "binary", "png"],
)
def test_a_file_that_is_not_utf8_is_one_line(raw: bytes, tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match=r"s.yaml: \(file\): expected UTF-8 text, got byte"):
        load_scenario(_write(tmp_path, raw))


def test_deep_nesting_is_refused_without_a_recursion_error(tmp_path: Path) -> None:
    deep = "description: " + "[" * 5000 + "]" * 5000 + "\n"
    with pytest.raises(ScenarioError, match=r"expected at most \d+ levels of nesting"):
        load_scenario(_write(tmp_path, GOOD + deep))


def _bomb(levels: int, width: int) -> str:
    """``levels`` anchors of ``width`` aliases each: ``width**levels`` strings if expanded."""
    lines = ['a0: &a0 "lol"']
    for i in range(1, levels + 1):
        lines.append(f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * width)}]")
    return "x-bomb:\n" + "".join(f"  {line}\n" for line in lines) + f"description: *a{levels}\n"


def test_an_alias_bomb_is_refused_by_its_aliases(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match=r"expected at most \d+ aliases"):
        load_scenario(_write(tmp_path, GOOD + _bomb(10, 10)))


def test_a_small_alias_bomb_in_a_text_field_is_refused_in_a_short_line(tmp_path: Path) -> None:
    """9**8 strings: printing the value, as the error did, never ends."""
    with pytest.raises(ScenarioError, match=r"description: expected a valid string") as info:
        load_scenario(_write(tmp_path, GOOD + _bomb(8, 9)))
    assert len(str(info.value)) < len(str(tmp_path)) + 2 * ECHO_CHARS


def test_a_huge_file_is_refused_by_its_size(tmp_path: Path) -> None:
    big = GOOD + "description: " + "x" * 2_000_000 + "\n"
    with pytest.raises(ScenarioError, match=r"expected at most \d+ bytes"):
        load_scenario(_write(tmp_path, big))


def test_a_key_twice_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match=r"expected each key once.*'duration_s' twice"):
        load_scenario(_write(tmp_path, GOOD + "duration_s: 20\n"))


def test_what_an_error_echoes_is_short(tmp_path: Path) -> None:
    obstacles = "".join(
        f"  - {{east_m: {i}, north_m: 0, length_m: 2, width_m: 1}}\n" for i in range(300)
    )
    with pytest.raises(ScenarioError) as info:
        load_scenario(_write(tmp_path, GOOD + "obstacels:\n" + obstacles))
    assert "obstacels" in str(info.value) and len(str(info.value)) < 2 * ECHO_CHARS + 200


@pytest.mark.parametrize(
    ("text", "unknown", "suggested"),
    [
        (GOOD.replace("duration_s:", "duraton_s:"), "duraton_s", "duration_s"),
        (GOOD.replace("north_m: 0.0", "nort_m: 0.0"), "nort_m", "north_m"),
    ],
    ids=["duration", "north"],
)
def test_a_typo_in_a_required_key_names_both_keys(
    text: str, unknown: str, suggested: str, tmp_path: Path
) -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario(_write(tmp_path, text))
    message = str(info.value)
    assert f"{suggested}: expected a value" in message
    assert f"unknown key {unknown!r}, did you mean {suggested}?" in message


def test_an_unknown_key_suggests_the_field_it_resembles(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match=r"unknown key 'cruise_sped_mps', did you mean "):
        load_scenario(_write(tmp_path, GOOD + "  cruise_sped_mps: 1.0\n"))


@pytest.mark.parametrize(
    "raw",
    [b"\xff\xfe\x00garbage", b"name: x\nduration_s: 1\nmission: {waypoints: [[[[" * 3],
    ids=["bytes", "broken"],
)
def test_the_cli_exits_2_with_one_line(raw: bytes, tmp_path: Path) -> None:
    path = _write(tmp_path, raw)
    done = subprocess.run(
        [sys.executable, "-m", "seahelm", "run", str(path), "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and "Traceback" not in done.stderr


TINY = "name: {name}\nduration_s: 1\nmission: {{waypoints: [{{east_m: 10, north_m: 0}}]}}\n"


def _seahelm(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "seahelm", *args], capture_output=True, text=True, timeout=120,
        cwd=cwd,
    )  # fmt: skip


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["run", "open-water", "--seed", "-1"], "--seed: expected an integer from 0"),
        (["run", "open-water", "--out", "afile"], "--out: expected a folder, got the file"),
        (["run", "open-water", "--out", "/proc/seahelm"], "--out: expected a writable folder"),
        (["run", "open-water", "--live", "--live-rate", "nan"], "--live-rate: expected a positive"),
        (["campaign", "open-water", "--seeds", "0-1000000000000"], "--seeds: expected at most"),
        (["campaign", "open-water", "--seeds", "0,0,0"], "--seeds: expected each seed once"),
        (["campaign", "open-water", "--seeds", "0", "--jobs", "0"], "--jobs: expected at least 1"),
    ],
    ids=["seed", "out-file", "out-proc", "live-rate", "seeds-huge", "seeds-repeated", "jobs"],
)
def test_bad_cli_arguments_exit_2_with_one_line(
    args: list[str], expected: str, tmp_path: Path
) -> None:
    (tmp_path / "afile").write_text("")
    done = _seahelm(*args, cwd=tmp_path)
    assert done.returncode == 2, done.stderr[-2000:]
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"seahelm: error: {expected}"), lines
    assert not (tmp_path / "runs").exists()  # nothing written


@pytest.mark.parametrize(
    ("name", "folder"),
    [("../../escaped", "escaped"), ("/tmp/abs", "tmp-abs"), ("x" * 5000, "x" * 80)],
    ids=["dotdot", "absolute", "long"],
)
def test_the_scenario_name_becomes_one_folder_under_runs(
    name: str, folder: str, tmp_path: Path
) -> None:
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    (work / "s.yaml").write_text(TINY.format(name=f"'{name}'"))
    done = _seahelm("run", "s.yaml", "--perception", "oracle", "--quiet", cwd=work)
    assert done.returncode == 0, done.stderr[-2000:]
    assert [p.name for p in (work / "runs").iterdir()] == [f"{folder}-seed0"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a"]  # nothing escaped


def test_a_new_run_leaves_no_earlier_summary_beside_it(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text('{"old": true}')
    (tmp_path / "bad.yaml").write_text(TINY.format(name="bad") + "vessel: {mass_kg: .nan}\n")
    assert _seahelm("run", "bad.yaml", "--out", str(out), cwd=tmp_path).returncode == 2
    assert (out / "summary.json").exists() and not (out / "run.mcap").exists()  # untouched
    (tmp_path / "s.yaml").write_text(TINY.format(name="s"))
    done = _seahelm("run", "s.yaml", "--out", str(out), "--perception", "oracle", cwd=tmp_path)
    assert done.returncode == 0 and "old" not in json.loads((out / "summary.json").read_text())
