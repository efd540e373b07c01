"""A run's results as the report reads them: the grid configuration and its episodes in grid order."""

from __future__ import annotations

from ..errors import EvalError
from ..experiment.aggregate import group_metrics
from ..experiment.journal import read_journal
from ..sim.metrics import DURATION_CAP_S


class Results:
    """Episodes of one run (``journal.jsonl``) with their grid configuration: fingertip, object and tilt names in
    grid order, the episode cap (s) and selection helpers."""

    def __init__(self, out_dir):
        header, eps = read_journal(out_dir)
        if header is None:
            raise EvalError(f"journal in {out_dir} has no header line")
        cfg = header["config"]
        self.config = cfg
        self.tips = [t["name"] for t in cfg["fingertips"]]
        self.objects = [o["name"] for o in cfg["objects"]]
        self.tilts = [float(t) for t in cfg["tilts"]]
        self.cap = float(cfg.get("episode", {}).get("cap_s", DURATION_CAP_S))
        self.episodes_per_cell = max(1, int(cfg.get("episodes", 1)))
        self.replicates = int(cfg.get("replicates", 1))
        order = {
            (tp, o, t): i
            for i, (tp, o, t) in enumerate((a, b, c) for a in self.tips for b in self.objects for c in self.tilts)
        }
        self.episodes = sorted(
            eps, key=lambda e: (order.get((e["tip"], e["object"], float(e["tilt"])), 1 << 30), e["index"])
        )

    def select(self, tip=None, obj=None, tilt=None, include_skipped: bool = False) -> list[dict]:
        """Episode records matching the given fingertip, object and tilt (None = any); ``skipped`` records (episode
        indices past a cell's stable grasps, never run) only with ``include_skipped``."""
        return [
            e
            for e in self.episodes
            if (tip is None or e["tip"] == tip)
            and (obj is None or e["object"] == obj)
            and (tilt is None or float(e["tilt"]) == tilt)
            and (include_skipped or e["summary"].get("termination") != "skipped")
        ]

    def metrics(self, tip=None, obj=None, tilt=None) -> dict:
        """:func:`eval.experiment.aggregate.group_metrics` of the selection ({"n": 0} when empty), with the
        between-replicate spread where the run has replicates."""
        eps = self.select(tip, obj, tilt, include_skipped=True)
        if not eps:
            return {"n": 0, "n_skipped": 0}
        reps = [int(e.get("replicate", e["index"] // self.episodes_per_cell)) for e in eps]
        return group_metrics([e["summary"] for e in eps], cap_s=self.cap, replicates=reps)

    def tips_present(self) -> list[str]:
        """Fingertips with at least one episode, in grid order."""
        return [t for t in self.tips if self.select(tip=t)]

    def cells(self) -> list[tuple[str, float]]:
        """(object, tilt) cells with episodes, in grid order."""
        return [(o, t) for o in self.objects for t in self.tilts if self.select(obj=o, tilt=t)]
