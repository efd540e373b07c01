"""Disturbance rejection, measured (``tipcast perturb``): controlled wrenches on the held object, per fingertip and
push direction, in the task's contact frame (:mod:`.frames`).

From each start grasp (dealt and paired across fingertips as ``tipcast eval`` deals its episodes): settle, hold
with the hold policy (the built-in gait's hold mode by default), then

- **ramps** (:mod:`.ramp`): a slow force ramp along each direction (torque ramps about the contact axes) until the
  object leaves the displacement bound: load-displacement curve, small-load stiffness, slip load (first
  sustained sliding at the fingertip contacts, :mod:`.slip`), drop load;
- **impulses** (:mod:`.impulse`): one pulse per impulse magnitude and direction: peak displacement, residual
  offset after the observation window, recovered / offset / dropped;
- **random pushes** (:mod:`.push`): the paper's pushes while the gait turns the object: time to drop, turns,
  rotation kept, per push magnitude.

Layout: :mod:`.spec` (settings, the grid), :mod:`.options` (from CLI options), :mod:`.start` (a held start and
its exact copies), :mod:`.worker` (one start's tests), :mod:`.driver` (the run and its journal,
:mod:`.journal`), :mod:`.summary` (per tip, paired over grasps), :mod:`.report` (tables, plots, report.md),
:mod:`.contact` (the same ramps on the fingertip-only probe), :mod:`.api` (the facade the CLI calls).
"""
