"""The API in scripts and notebooks (issue 22): an unguarded script fails loudly instead of
recursing, a failed run makes compare/sweep raise, real signatures, ``dir``, reprs."""

from __future__ import annotations

import inspect
import os
import pydoc
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import pytest

import gameplan_sumo as gs
from gameplan_sumo import api
from gameplan_sumo.study import sweep as sweep_module

from .conftest import ROOT

UNGUARDED = """
import gameplan_sumo as gs
c = gs.compare("merge", ["sumo"], seeds=1, out="cmp", duration_s=60, workers=1)
print("finished", c.runs["status"].tolist())
"""


def test_signatures_docstrings_and_dir():
    run = inspect.signature(gs.run).parameters
    assert {"scenario_arg", "out", "force", "fcd", "backend", "overrides"} <= set(run)
    assert {"strategies", "seeds", "baseline", "allow_failed"} <= set(
        inspect.signature(gs.compare).parameters
    )
    assert {"out", "resume", "force", "allow_failed"} <= set(inspect.signature(gs.sweep).parameters)
    text = pydoc.render_doc(gs.run, renderer=pydoc.plaintext)
    assert "Simulate a scenario once" in text and "force: 'bool' = False" in text
    assert {"run", "compare", "sweep", "scenario", "RunResult", "RunsFailed"} <= set(dir(gs))
    assert "sys" not in dir(gs) and "importlib" not in dir(gs)


@pytest.mark.sumo
def test_an_unguarded_script_fails_loudly(tmp_path):
    script = tmp_path / "unguarded.py"
    script.write_text(UNGUARDED, encoding="utf-8")
    proc = subprocess.run(
        [sys.executable, str(script)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=240,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert proc.returncode != 0
    assert "RuntimeError: worker processes could not start" in proc.stderr
    assert 'if __name__ == "__main__":' in proc.stderr
    assert "finished" not in proc.stdout


def _in_process(workers=None):
    return lambda: ThreadPoolExecutor(1)


def test_a_failed_run_makes_compare_and_sweep_raise(tmp_path, monkeypatch):
    def broken(*args, **kwargs):
        raise OSError("disk on fire")

    monkeypatch.setattr(sweep_module, "run", broken)
    monkeypatch.setattr(api, "_pool", _in_process)
    with pytest.raises(
        gs.RunsFailed, match=r"2 of 2 runs failed \(first: OSError: disk on fire\)"
    ) as exc:
        gs.compare("merge", ["sumo", "fifo"], seeds=1, out=tmp_path / "c", duration_s=60)
    assert len(exc.value.failed) == 2 and exc.value.result.table.empty
    kept = gs.compare(
        "merge", ["sumo", "fifo"], seeds=1, out=tmp_path / "c", duration_s=60, allow_failed=True
    )
    assert set(kept.runs["status"]) == {"failed"} and kept.warnings
    assert "(no finished run)" in kept._repr_markdown_()

    sweep_file = tmp_path / "s.yaml"
    sweep_file.write_text(
        "schema_version: 1\nbase: merge\nset: {duration_s: 60}\nseeds: 1\n", encoding="utf-8"
    )
    with pytest.raises(gs.RunsFailed, match="1 of 1 runs failed"):
        gs.sweep(sweep_file, tmp_path / "s", executor=_in_process())


@pytest.mark.sumo
def test_results_show_themselves_in_a_notebook(tmp_path):
    r = gs.run("merge", duration_s=60, drain_s=60, out=tmp_path / "r")
    md, html = r._repr_markdown_(), r._repr_html_()
    assert "| vehicles_arrived |" in md and f"{r.summary.vehicles_planned}" in md
    assert html.startswith("<table>") and "mean_time_loss_s" in html
