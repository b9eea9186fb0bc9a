"""``seahelm encounters``: generated encounter scenarios (docs/encounters.md) as files, with an
index."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from seahelm.cli.checks import check_seed
from seahelm.errors import SeahelmError

__all__ = ["encounters"]


FAMILY_HELP = (
    "head-on, overtaking-give-way, overtaking-stand-on, crossing-give-way, crossing-stand-on, "
    "or all (each of the five)"
)


def encounters(
    out: Annotated[Path | None, typer.Option(help="folder for the files and index.json")] = None,
    family: Annotated[str, typer.Option(help=FAMILY_HELP)] = "all",
    count: Annotated[int, typer.Option(help="encounters per family")] = 10,
    targets: Annotated[str, typer.Option(help="target ships per encounter: 2, or 1-3")] = "1-3",
    seed: Annotated[int, typer.Option(help="seed of every draw")] = 0,
    tcpa: Annotated[str, typer.Option(help="seconds to the closest approach")] = "200-300",
    dcpa: Annotated[
        str,
        typer.Option(help="closest-approach distance in metres: 0 (a collision course), or 0-20"),
    ] = "0",
    manoeuvring: Annotated[
        float,
        typer.Option(help="share of targets that turn onto their collision course (0-1)"),
    ] = 0.0,
) -> None:
    """Write COUNT encounter scenarios per family and index.json (each file's parameters)."""
    from seahelm.encounters.families import (
        MAX_TARGETS,
        family_types,
        generate,
        parse_range,
        write_family,
    )
    from seahelm.encounters.settings import encounter_settings

    family_types(family)  # an unknown name fails first
    lo, hi = parse_range(targets, "--targets", 1, MAX_TARGETS, integers=True)
    tcpa_s = parse_range(tcpa, "--tcpa", 1.0, 1e5)
    dcpa_m = parse_range(dcpa, "--dcpa", 0.0, 1e4)
    check_seed(seed)
    settings = encounter_settings(tcpa_s, dcpa_m, manoeuvring)
    if out is None:
        raise SeahelmError("--out: expected a folder for the scenario files, got none")
    if out.exists() and not out.is_dir():
        raise SeahelmError(f"--out: expected a folder, got the file {out}")
    found = generate(family, count, (int(lo), int(hi)), seed, settings)
    call = {
        "family": family,
        "count": count,
        "targets": [int(lo), int(hi)],
        "seed": seed,
        "tcpa_s": list(tcpa_s),
        "dcpa_m": list(dcpa_m),
        "manoeuvring": manoeuvring,
    }
    try:
        index = write_family(found, out, call)
    except OSError as exc:
        why = exc.strerror or type(exc).__name__
        raise SeahelmError(f"--out: expected a writable folder, got {out} ({why})") from None
    print(f"{len(found)} encounter scenarios and {index}")
