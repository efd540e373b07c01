"""The grid's jobs as the executor runs them: module-level job functions (picklable by reference) over small
tuples, and the order the grasp-cache jobs run in.

- ``warm_job((cfg, tip, obj, chunk))`` -> one grasp-cache chunk's one-line summary (:func:`.worker.warm_task`);
- ``episode_job((cfg, task, traj_dir))`` -> the episode's journal record (:func:`.worker.run_task`).

``cfg`` is :func:`.worker.job_config` of the job's grid.
"""

from __future__ import annotations

import json

from fingertips.common import sha256_json

from .worker import run_task, warm_task


def warm_job(job: tuple) -> dict:
    """Build (or load) one chunk of a grasp cache: ``job`` = (cfg, tip, obj, chunk)."""
    cfg, tip, obj, chunk = job
    return warm_task(cfg, tip, obj, chunk)


def episode_job(job: tuple) -> dict:
    """Run one episode: ``job`` = (cfg, task, traj_dir or None)."""
    cfg, task, traj_dir = job
    return run_task(cfg, task, traj_dir)


def twins_last(grids, jobs_warm: list) -> list[list]:
    """Grasp-cache jobs in two batches: the first cell of each fingertip geometry and object, then the cells
    that share one with an earlier job (a preset and its ``KX:KY`` twin: one cache entry), so that a twin
    loads the cache its first built instead of building it again in a parallel worker. Ordering only.
    ``grids``: the GridSpecs the jobs come from."""
    from ..sim.hands import geometry_spec

    specs = {s.name: s for g in grids for s in g.fingertips}
    hands = {h.tip: h.folder for g in grids for h in g.hands}
    seen, first, twins = set(), [], []
    for job in jobs_warm:
        cfg, tip, obj, chunk = job
        ident = (
            chunk,
            json.dumps(geometry_spec(specs[tip]).to_dict(), sort_keys=True),
            obj,
            hands.get(tip),
            cfg["cache_dir"],
            sha256_json({k: v for k, v in cfg["config"].items() if k not in ("fingertips", "hands")}),
        )
        (twins if ident in seen else first).append(job)
        seen.add(ident)
    return [first, twins]
