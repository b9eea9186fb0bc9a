"""Generated encounters: the field's families (DNV trafficgen's head-on, overtaking and
crossing types, 1-3 targets), scaled to this vessel and drawn from a seed (docs/encounters.md).

Read in this order: :mod:`~seahelm.encounters.closest_approach` (the straight-line CPA and where
to put a target for one), :mod:`~seahelm.encounters.settings` (trafficgen's sectors and ranges,
scaled), :mod:`~seahelm.encounters.generator` (one encounter drawn),
:mod:`~seahelm.encounters.scenario_file` (an encounter as a scenario file) and
:mod:`~seahelm.encounters.families` (``generate``, ``scenarios``, ``write_family``).
"""

from seahelm.encounters.families import generate, scenarios, write_family
from seahelm.encounters.generator import Encounter, EncounterTarget, GenerationError
from seahelm.encounters.scenario_file import EncounterScenario
from seahelm.encounters.settings import FAMILIES, EncounterSettings

__all__ = [
    "FAMILIES",
    "Encounter",
    "EncounterScenario",
    "EncounterSettings",
    "EncounterTarget",
    "GenerationError",
    "generate",
    "scenarios",
    "write_family",
]
