"""The physics core of the evaluation (SI units; hand frame F_h = the ``palm`` body frame, palm normal +x).

Modules: :mod:`.frames` (rotations), :mod:`.objects` (the objects), :mod:`.hands` (fingertip items ->
specs, the embedded hand), :mod:`.variants` (hand variant folders), :mod:`.scene` (hand at a palm tilt +
object, physics), :mod:`.canonical` (the claw grasp), :mod:`.grasp_cache` (stable start grasps),
:mod:`.episode` (what an episode is), :mod:`.interface` (the policy interface), :mod:`.runner` (the one
episode loop), :mod:`.metrics` (per-episode metrics), :mod:`.landing` (contact landing), :mod:`.quality`
(grasp quality), :mod:`.probe` (the rolling probe), :mod:`.cells` (the per-process scenes and grasp sets of
the jobs that run episodes). Imports nothing of the eval package above it.
"""
