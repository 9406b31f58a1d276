"""Speed of gesture capture: can the driver keep up with a remote, and is measuring instant?

Three timings:

- driver: a 60 s stream of 0x31 reports (6000 reports, plus unsolicited status
  reports and foreign read replies every second) through the fake remote, the
  driver and the B-delimited recorder, in the fake's virtual time. A remote
  sends 100 reports per second; the target is 20 times that, so the recorder
  thread leaves the CPU to the UI that plots the stream.
- measure: the section 4.2 double integration of one gesture (target 5 ms, so
  the UI can show the magnitude the moment B is released).
- simulate: one simulated performance (target 20 ms, the sample-data
  generator makes 50 of them).

Run:  .venv/bin/python benchmarks/capture_speed.py [--repeat 5]
Prints the best and median times and exits 1 when a best time misses its
target. The best of several runs is the criterion: on a shared machine the
median measures the other jobs' load as much as this code.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

PROJECT_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(PROJECT_ROOT))

from workbench.capture import protocol  # noqa: E402
from workbench.capture.fakeremote import FakeHidBackend, FakeRemote, Faults  # noqa: E402
from workbench.capture.measure import measure  # noqa: E402
from workbench.capture.recording import BUTTON_B  # noqa: E402
from workbench.capture.simulated import simulate_gesture  # noqa: E402
from workbench.capture.wiimote import ButtonRecorder, Wiimote  # noqa: E402

N_REPORTS = 6000
TARGET_REPORTS_PER_S = 2000.0
TARGET_MEASURE_MS = 5.0
TARGET_SIMULATE_MS = 20.0


def _driver_run() -> float:
    """Seconds to record N_REPORTS reports; B held from the 1st to the last second."""
    calibration = protocol.decode_calibration(protocol.REAL_CALIBRATION_BLOCK)
    t = np.arange(N_REPORTS) / 100.0
    g = np.column_stack([np.sin(t), np.cos(t), np.ones_like(t)])
    buttons = np.zeros(N_REPORTS, dtype=np.int64)
    buttons[100:N_REPORTS - 100] = BUTTON_B
    every_second = tuple(range(150, N_REPORTS - 150, 100))
    remote = FakeRemote(calibration.g_to_counts(g), buttons,
                        faults=Faults(status_at=every_second, foreign_replies_at=every_second))
    wiimote = Wiimote.open(backend=FakeHidBackend([remote]), clock=remote.now)
    begin = time.perf_counter()
    recording = ButtonRecorder(wiimote, pre_roll_s=1.0, post_roll_s=1.0).record(timeout=600)
    elapsed = time.perf_counter() - begin
    if recording.n_samples != N_REPORTS:
        raise SystemExit(f"driver lost samples: {recording.n_samples} of {N_REPORTS}")
    return elapsed


def _time(function, repeat: int) -> list[float]:
    times = []
    for _ in range(repeat):
        begin = time.perf_counter()
        function()
        times.append(time.perf_counter() - begin)
    return times


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs of each timing")
    args = parser.parse_args(argv)
    gesture = simulate_gesture("circle", seed=1)
    driver = [_driver_run() for _ in range(args.repeat)]
    measuring = _time(lambda: measure(gesture), max(args.repeat, 20))
    simulating = _time(lambda: simulate_gesture("shake", seed=2), args.repeat)
    rate = N_REPORTS / min(driver)
    rows = [
        ("driver", f"{rate:,.0f} reports/s best, {N_REPORTS / statistics.median(driver):,.0f} "
                   f"median (target {TARGET_REPORTS_PER_S:,.0f})", rate >= TARGET_REPORTS_PER_S),
        ("measure", f"{min(measuring) * 1e3:.2f} ms best, {statistics.median(measuring) * 1e3:.2f}"
                    f" median (target {TARGET_MEASURE_MS} ms)",
         min(measuring) * 1e3 <= TARGET_MEASURE_MS),
        ("simulate", f"{min(simulating) * 1e3:.2f} ms best, "
                     f"{statistics.median(simulating) * 1e3:.2f} median "
                     f"(target {TARGET_SIMULATE_MS} ms)",
         min(simulating) * 1e3 <= TARGET_SIMULATE_MS),
    ]
    for name, text, ok in rows:
        print(f"{name:9s} {text} {'ok' if ok else 'MISSED'}")
    return 0 if all(ok for _, _, ok in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
