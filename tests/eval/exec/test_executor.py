"""The generic executor (eval.exec): job order, completion order, per-process state, refusals."""

import math

import pytest

from eval import EvalError
from eval.exec import Executor, process_state, run_jobs
from eval.exec import state as exec_state


@pytest.mark.parametrize("workers", [1, 2])
def test_map_keeps_the_job_order_and_run_hands_every_result(workers):
    jobs = [float(x) for x in range(9, 0, -1)]
    seen = []
    with Executor("process", workers) as ex:
        assert ex.map(math.sqrt, jobs, on_result=seen.append) == [math.sqrt(x) for x in jobs]
        assert sorted(seen) == sorted(math.sqrt(x) for x in jobs)
        done = []
        ex.run(math.sqrt, jobs, done.append)
        assert sorted(done) == sorted(seen)
        assert ex.map(math.sqrt, []) == []
        assert (ex._pool is not None) == (workers > 1)  # two workers: a spawn pool ran the jobs
    out = []
    run_jobs([4.0, 9.0], math.sqrt, workers=workers, on_result=out.append)
    assert sorted(out) == [2.0, 3.0]


def test_bad_executor_is_refused():
    with pytest.raises(EvalError, match="executor = 'threads'; valid: process, ray"):
        Executor("threads")


def test_process_state_keeps_the_current_and_a_few_recent_states(monkeypatch):
    monkeypatch.setattr(exec_state, "_CURRENT", {})
    monkeypatch.setattr(exec_state, "_ASIDE", {})
    built = []

    def build(k):
        built.append(k)
        return {"key": k}

    first = process_state("a", lambda: build("a"))
    assert process_state("a", lambda: build("a")) is first and built == ["a"]
    for k in "bcdefghij":  # nine more: "a", the oldest kept aside, makes room
        process_state(k, lambda k=k: build(k))
    assert process_state("c", lambda: build("c")) == {"key": "c"} and built.count("c") == 1  # kept aside
    process_state("a", lambda: build("a"))
    assert built.count("a") == 2  # "a" had been dropped: built again
