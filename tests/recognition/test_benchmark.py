"""The structure of ``workbench bench``'s report (no timing is asserted here)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from conftest import PROJECT_ROOT
from workbench.recognition.benchmark import run_benchmark


def test_report_has_medians_and_both_ratios_per_case():
    report = run_benchmark(n_iter=1, runs=2, cases=("single",), recognizer=False)
    assert report["iterations"] == 1 and report["runs"] == 2 and report["blas_threads"] == 1
    case = report["cases"]["single"]
    assert case["shape"].startswith("1 x 50 sequences x 40 frames x 3 features, 3 states x 3")
    for name in ("ours", "hmmlearn_log", "hmmlearn_scaling"):
        assert len(case["runs_s"][name]) == 2
        assert case[f"{name}_s"] == pytest.approx(sorted(case["runs_s"][name])[0] / 2
                                                  + sorted(case["runs_s"][name])[1] / 2)
    assert case["ratio_log"] == pytest.approx(case["hmmlearn_log_s"] / case["ours_s"])
    assert case["ratio_scaling"] == pytest.approx(case["hmmlearn_scaling_s"] / case["ours_s"])
    # The three trained the same models.
    assert case["loglik_rel_diff"] < 1e-8


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="unknown benchmark case"):
        run_benchmark(n_iter=1, runs=1, cases=("huge",))
    with pytest.raises(ValueError, match="runs"):
        run_benchmark(n_iter=1, runs=0)


def test_bench_command_prints_strict_json():
    result = subprocess.run(
        [sys.executable, "-m", "workbench", "bench", "--iterations", "1", "--runs", "1",
         "--case", "single", "--json"], capture_output=True, text=True, cwd=PROJECT_ROOT,
        timeout=600)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout, parse_constant=lambda name: pytest.fail(name))
    assert set(report["cases"]) == {"single"}
    assert {"ratio_log", "ratio_scaling"} <= set(report["cases"]["single"])
    assert math.isfinite(report["train_vocabulary_s"]) and math.isfinite(report["recognize_one_s"])
    for key in ("train_vocabulary", "recognize_one"):
        assert report[f"{key}_ratio"] == pytest.approx(report[f"{key}_hmmlearn_s"] / report[f"{key}_s"])
        assert report[f"{key}_cpu_s"] > 0 and report[f"{key}_hmmlearn_cpu_s"] > 0
