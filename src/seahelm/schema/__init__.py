"""The scenario schema, one module per part: every field a scenario file can hold, its bounds,
its default and its meaning. :mod:`seahelm.scenario` joins the parts and loads files."""
