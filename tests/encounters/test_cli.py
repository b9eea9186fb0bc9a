"""``seahelm encounters``: the files and the index it writes load and run as scenarios; bad
arguments exit 2 with one line."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from seahelm.cli import main
from seahelm.runner import run_scenario
from seahelm.scenario import load_scenario


def test_the_command_writes_scenarios_that_load_and_run(tmp_path: Path) -> None:
    out = tmp_path / "enc"
    args = ["encounters", "--family", "crossing-give-way", "--count", "3", "--targets", "1-3"]
    done = subprocess.run(
        [sys.executable, "-m", "seahelm", *args, "--seed", "5", "--out", str(out)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    index = json.loads((out / "index.json").read_text())
    assert (index["family"], index["count"], index["seed"]) == ("crossing-give-way", 3, 5)
    assert index["targets"] == [1, 3]
    rows = index["encounters"]
    assert sorted(p.name for p in out.glob("*.yaml")) == sorted(r["file"] for r in rows)
    assert len(rows) == 3
    for row in rows:
        sc = load_scenario(out / row["file"])
        assert sc.name == row["name"] and len(sc.obstacles) == len(row["targets"])
        for o, t in zip(sc.obstacles, row["targets"], strict=True):
            assert (o.east_m, o.north_m, o.heading_deg) == (
                t["east_m"],
                t["north_m"],
                t["heading_deg"],
            )
            assert f"bearing {t['bearing_deg']:.1f} deg" in sc.description
            assert f"tcpa {t['tcpa_s']:.1f} s, dcpa {t['dcpa_m']:.1f} m" in sc.description
    # the first file, run for a few seconds: the boats sail their straight courses
    sc = load_scenario(out / rows[0]["file"])
    short = sc.model_copy(update={"duration_s": 4.0})
    result = run_scenario(short, None, "oracle")
    assert result.summary["fault"] is None
    for i, o in enumerate(sc.obstacles):
        track = result.tracks[i]
        t = track[:, 0]
        expected = np.stack(
            [o.east_m + o.velocity.east_mps * t, o.north_m + o.velocity.north_mps * t]
        )
        assert np.allclose(track[:, 1:3].T, expected, atol=1e-9)
        assert np.allclose(track[:, 4:6], [o.velocity.east_mps, o.velocity.north_mps])


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--family", "crossing", "--out", "x"], "--family: expected one of head-on"),
        (["--count", "0", "--out", "x"], "--count: expected 1 to"),
        (["--targets", "0-3", "--out", "x"], "--targets: expected a whole number"),
        (["--targets", "3-1", "--out", "x"], "--targets: expected a whole number"),
        (["--dcpa", "-5", "--out", "x"], "--dcpa: expected a value or a range"),
        (["--tcpa", "300-200", "--out", "x"], "--tcpa: expected a value or a range"),
        (["--seed", "-1", "--out", "x"], "--seed: expected an integer"),
        (["--count", "1"], "--out: expected a folder"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(
    args: list[str],
    expected: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["seahelm", "encounters", *args])
    with pytest.raises(SystemExit) as done:
        main()
    assert done.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith(f"seahelm: error: {expected}") and err.count("\n") == 1, err
    assert not (tmp_path / "x").exists()  # nothing written


def test_an_out_that_is_a_file_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "afile").write_text("")
    monkeypatch.setattr(sys, "argv", ["seahelm", "encounters", "--out", str(tmp_path / "afile")])
    with pytest.raises(SystemExit) as done:
        main()
    assert done.value.code == 2
    assert "--out: expected a folder, got the file" in capsys.readouterr().err
