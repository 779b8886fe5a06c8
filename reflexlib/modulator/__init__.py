"""Modulators P(v) and what walks them: the PWLS fit, generated gaits, the live walker, speed
transitions, the traced figure runs and the swapped datasets."""
