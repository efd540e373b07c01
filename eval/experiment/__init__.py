"""Evaluation grids: fingertips x objects x tilts x episodes, seeded, journaled, resumable, run on
:mod:`eval.exec`. Modules: :mod:`.grid` (the grid), :mod:`.journal` (the results journal), :mod:`.stats`
(bootstrap CIs, permutation tests), :mod:`.options` (CLI-style option parsers).
"""
