"""Users' scenario files keep loading: every bundled file as it was in each commit that changed
it, and a file that sets every field a scenario could hold when the schema was split by part,
load today with every value they set kept under its name."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

from seahelm.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
BUNDLED = "src/seahelm/scenarios"
EVERY_FIELD = Path(__file__).parent / "data" / "every-field.yaml"


def _git(*args: str) -> str:
    return subprocess.run(
        ["git", "-C", str(ROOT), *args], check=True, capture_output=True, text=True
    ).stdout


def _historical_files() -> list[tuple[str, str]]:
    """(commit, path) of every bundled scenario file each commit that touched them left."""
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        return []
    versions = []
    for commit in _git("log", "--format=%H", "--", BUNDLED).split():
        changed = _git(
            "show", "--name-only", "--diff-filter=AM", "--format=", commit, "--", BUNDLED
        )
        versions += [(commit, p) for p in changed.split() if p.endswith(".yaml")]
    return versions


HISTORY = _historical_files()


def assert_keeps_values(loaded: object, raw: object, where: str) -> None:
    """Each value ``raw`` (the YAML as parsed) sets is the loaded object's value at that path."""
    if isinstance(raw, dict):
        for key, value in raw.items():
            assert hasattr(loaded, key), f"{where}.{key}: field gone"
            assert_keeps_values(getattr(loaded, key), value, f"{where}.{key}")
    elif isinstance(raw, list):
        assert isinstance(loaded, tuple) and len(loaded) == len(raw), where
        for i, (got, value) in enumerate(zip(loaded, raw, strict=True)):
            assert_keeps_values(got, value, f"{where}[{i}]")
    else:
        widened = isinstance(raw, int) and isinstance(loaded, float)  # 700 read as 700.0
        assert type(loaded) is type(raw) or widened, f"{where}: {loaded!r} for {raw!r}"
        assert loaded == raw, f"{where}: {loaded!r} for {raw!r}"


def _load_as_file(text: str, tmp_path: Path, name: str) -> tuple[object, object]:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return load_scenario(path), yaml.safe_load(text)


@pytest.mark.skipif(not HISTORY, reason="not a git checkout with history: no past versions")
@pytest.mark.parametrize(("commit", "path"), HISTORY, ids=[f"{c[:8]}:{p}" for c, p in HISTORY])
def test_bundled_file_of_history_loads_with_its_values(
    commit: str, path: str, tmp_path: Path
) -> None:
    loaded, raw = _load_as_file(_git("show", f"{commit}:{path}"), tmp_path, Path(path).name)
    assert_keeps_values(loaded, raw, Path(path).stem)


def test_history_holds_every_bundled_file() -> None:
    if not HISTORY:
        pytest.skip("not a git checkout with history: no past versions")
    today = {f"{BUNDLED}/{p.name}" for p in (ROOT / BUNDLED).glob("*.yaml")}
    assert today <= {path for _, path in HISTORY}


def test_file_with_every_field_loads_with_its_values(tmp_path: Path) -> None:
    loaded, raw = _load_as_file(EVERY_FIELD.read_text(encoding="utf-8"), tmp_path, "every.yaml")
    assert_keeps_values(loaded, raw, "every-field")


def test_comparison_notices_a_changed_value() -> None:
    scenario = load_scenario("dock")
    with pytest.raises(AssertionError, match="duration_s"):
        assert_keeps_values(scenario, {"duration_s": 1.0}, "dock")
    with pytest.raises(AssertionError, match="gone"):
        assert_keeps_values(scenario, {"vessel": {"colour": "red"}}, "dock")
