"""scripts/benchmark.py: medians, message counts from the wiring, target verdicts, one real in-process child run."""

from __future__ import annotations

import argparse
import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("benchmark", ROOT / "scripts" / "benchmark.py")
bm = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bm)


def fake_run(speed: float, cpu_speed: float | None = None) -> dict:
    sim = 2.0
    return {"sim_s": sim, "wall_s": sim / speed, "cpu_s": sim / (cpu_speed or speed), "startup_s": 1.0,
            "maxrss_kb": 102400, "step_s": {"drivetrain": 0.5 * sim / speed}}


def test_median_of_runs_ignores_failed_runs_and_keeps_the_spread():
    med = bm.median_run([fake_run(1.0), fake_run(3.0), {"error": "timed out"}, fake_run(2.0)])
    assert med["n"] == 3 and med["speed"] == pytest.approx(2.0)
    assert med["spread"] == pytest.approx((1.0, 3.0))
    assert med["physics_frac"] == pytest.approx(0.5)        # half the wall time inside step()
    assert med["maxrss_mb"] == pytest.approx(100.0)
    assert med["errors"] == ["timed out"]
    assert bm.median_run([{"error": "boom"}])["n"] == 0


def test_port_messages_follow_the_rates_of_the_wiring():
    per = bm.port_messages_per_sim_s("simplified_2")
    # simplified_2 (5 ms control and mech, 10 ms slow): the plant receives mech, grid, rsc_cmd at
    # 200/s and publishes meas and torque at 200/s; the wind source publishes wind at 100/s
    assert per["electrical_plant"] == pytest.approx((600.0, 400.0))
    assert per["wind_source"] == pytest.approx((0.0, 100.0))
    assert "gsc_controller" not in per


def report_with(speeds: dict) -> "bm.Report":
    results = {key: bm.median_run([fake_run(v)]) for key, v in speeds.items()}
    return bm.Report(results, argparse.Namespace(repeats=1), bm.QUICK_CASE, {})


def test_targets_compare_cost_ratios_and_turbine_scaling_the_right_way_round():
    rep = report_with({("inproc", "full", 1): 2.0, ("inproc", "simplified_1", 1): 10.0,
                       ("inproc", "simplified_2", 1): 20.0, ("inproc", "simplified_2", 3): 12.0})
    verdict = {label: (measured, status) for label, measured, status in rep.targets()}
    assert verdict["full at 20 us >= 1x real time in-process"][1] == "reached / reached"
    assert verdict["simplified_2 >= 100x real time in-process"][1] == "NOT reached / NOT reached"
    assert verdict["full / simplified_1 cost >= 4 (inproc)"] == ("5 (5)", "reached / reached")
    assert verdict["full / simplified_2 cost >= 16 (inproc)"][0] == "10 (10)"
    # 3 turbines at 12 sim-s/wall-s against 20 for one: cost 1.67x < 2x
    assert verdict["three turbines < 2x one turbine in-process (simplified_2)"][1] == "reached / reached"
    assert "not run" in rep.scaling_table()


def test_one_in_process_child_run_reports_speed_and_step_times():
    res = bm.child_inproc("simplified_2", 0.2, 0.1, 2)
    assert res["sim_s"] >= 0.2 and res["wall_s"] >= bm.MIN_WALL_S
    assert res["ticks"] == res["repetitions"] * 40                  # 0.2 s of 5 ms ticks per run
    assert set(res["step_s"]) >= {"drivetrain", "electrical_plant", "rsc_controller"}
    assert 0.0 < sum(res["step_s"].values()) < res["wall_s"]
