"""The rules of the road (COLREG 1972, Part B), measured: encounter classification (rules
13-15) and the evaluation of a run's passing manoeuvres (rules 8 and 13-17)."""
