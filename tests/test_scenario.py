"""Scenario files: bundled ones load; each kind of bad file exits 2 with a one-line message."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from seahelm.errors import ScenarioError, UnknownNameError
from seahelm.scenario import bundled_scenarios, load_scenario

GOOD = """\
name: tiny
duration_s: 10
mission:
  waypoints:
    - {east_m: 10.0, north_m: 0.0}
"""


def test_bundled_scenarios_load() -> None:
    names = set(bundled_scenarios())
    assert {"paper-single-obstacle", "paper-multi-obstacle", "open-water"} <= names
    for name in names:
        assert load_scenario(name).name == name


def test_unknown_name_suggests_close_match() -> None:
    with pytest.raises(UnknownNameError, match="did you mean paper-single-obstacle"):
        load_scenario("paper-single-obstacl")


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "seahelm", *args], capture_output=True, text=True, timeout=120
    )


BAD = {
    "missing": (GOOD.replace("duration_s: 10\n", ""), "duration_s: expected a value"),
    "wrong-type": (
        GOOD.replace("duration_s: 10", "duration_s: soon"),
        "duration_s: expected a valid number",
    ),
    "negative-size": (
        GOOD + "vessel: {length_m: -3}\n",
        "vessel.length_m: expected greater than 0, got -3",
    ),
    "unknown-key": (
        GOOD + "vesel: {}\n",
        "vesel: expected no such field (unknown key 'vesel', did you mean vessel",
    ),
    "frozen-backwards": (
        GOOD + "sensors: {dropouts: [{topic: /nav/pose, start_s: 2, end_s: 1, frozen: true}]}\n",
        "sensors.dropouts.0: expected end_s >= start_s, got 1.0 < 2.0",
    ),
    "search-every-zero": (
        GOOD + "perception: {search_every: 0}\n",
        "perception.search_every: expected greater than or equal to 1, got 0",
    ),
    "unreadable-yaml": ("name: [unclosed\n", "expected valid YAML"),
    # a stand-on course at no speed divided by zero at the manoeuvre (ZeroDivisionError, exit 1)
    "stand-on-at-rest": (
        GOOD + "colreg: {stand_on_speed_fractions: [0.5, 0.0]}\n",
        "colreg.stand_on_speed_fractions.1: expected greater than 0, got 0.0",
    ),
}


@pytest.mark.parametrize("kind", sorted(BAD))
def test_bad_file_exits_2_with_one_line(kind: str, tmp_path: Path) -> None:
    text, expected = BAD[kind]
    path = tmp_path / f"{kind}.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=expected.replace("(", r"\(").replace(")", r"\)")):
        load_scenario(path)
    proc = _cli("run", str(path), "--out", str(tmp_path / "out"), "--quiet")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(f"seahelm: error: {path}: ")
    assert expected in lines[0]
    assert lines[0].count(", got ") == 1, lines[0]  # what it got, said once
    assert "Traceback" not in proc.stderr


def test_missing_file_exits_2(tmp_path: Path) -> None:
    proc = _cli("run", str(tmp_path / "nope.yaml"), "--quiet")
    assert proc.returncode == 2
    assert "expected a readable file" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_nested_field_path_is_named(tmp_path: Path) -> None:
    path = tmp_path / "nested.yaml"
    path.write_text(GOOD + "obstacles:\n  - {east_m: 1, north_m: 2, length_m: 3}\n")
    with pytest.raises(ScenarioError, match=r"obstacles\.0\.width_m: expected a value"):
        load_scenario(path)


def test_scenarios_command_lists_bundled() -> None:
    proc = _cli("scenarios")
    assert proc.returncode == 0
    for name in bundled_scenarios():
        assert name in proc.stdout


def test_a_detector_file_is_relative_to_the_scenario_and_must_exist(tmp_path: Path) -> None:
    fixture = Path(__file__).parent / "data" / "ultralytics_one_class.onnx"
    (tmp_path / "models").mkdir()
    shutil.copy(fixture, tmp_path / "models" / "boats.onnx")
    good = tmp_path / "good.yaml"
    good.write_text(GOOD + "perception: {detector: models/boats.onnx}\n")
    detector = load_scenario(good).perception.detector
    assert Path(detector) == (tmp_path / "models" / "boats.onnx").resolve()
    bad = tmp_path / "bad.yaml"
    bad.write_text(GOOD + "perception: {detector: boats.onnx}\n")
    with pytest.raises(ScenarioError, match=r"bad\.yaml: perception\.detector: expected 'model'"):
        load_scenario(bad)
