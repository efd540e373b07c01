"""One frozen options object per command that runs work (``tipcast eval``, ``perturb``, ``sweep``, ``policy tune``,
``policy train``, ``policy study``): filled once from the CLI and checked once, in its constructor, before any work
(every option, whatever later steps the run skips: seeds, ranges, paths, the fingertip grammar, tilts, objects,
policy files). Each then runs its command (:meth:`run`) through the library rooms' keyword-only entry points.

Field names are the commands' option names: cli.py spells field ``cache_seed`` as ``--cache-seed``; errors name
fields by :func:`eval.errors.opt`, which cli.py renders the same way (no library module knows a flag).
"""

from .evaluate import EvalOptions, video_settings
from .perturb import PerturbOptions
from .policy import StudyOptions, TrainOptions, TuneOptions
from .sweep import SweepOptions

__all__ = [
    "EvalOptions",
    "PerturbOptions",
    "StudyOptions",
    "SweepOptions",
    "TrainOptions",
    "TuneOptions",
    "video_settings",
]
