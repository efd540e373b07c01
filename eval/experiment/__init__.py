"""Evaluation grids: fingertips x objects x tilts x episodes, seeded, journaled, resumable, run on :mod:`eval.exec`.

Modules: :mod:`.spec` (what a grid is: :class:`.spec.GridSpec`, its episodes), :mod:`.seeding` (episode seeds,
grasp dealing), :mod:`.keys` (episode keys and file stems), :mod:`.worker` (a process's state per grid and one
episode or grasp cache run in it), :mod:`.jobs` (the job functions the executor calls), :mod:`.driver`
(:func:`.driver.run_grid`, :func:`.driver.run_grids`), :mod:`.checks` (everything checked before a run writes),
:mod:`.journal` (the results journal), :mod:`.aggregate` (group metrics of a cell), :mod:`.stats` (bootstrap
CIs, permutation tests), :mod:`.options` (CLI-style option parsers).
"""
