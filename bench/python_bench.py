#!/usr/bin/env python3
"""The Python module against the C++ calls it wraps, in the same run
(docs/python.md "Speed"): `detect` on the 720p arena frame of
quadtrack-bench's BM_Detect_720p and `plan` on the paper scenario of
BM_PlanPaper, timed from Python with timeit, beside quadtrack-bench's own
figures. Prints each pair and its ratio (Python / C++), of wall and of CPU
time (means per call on both sides); the bar is at most 1.05, within 5 % of
C++ (docs/benchmarks.md, "Python against C++", has the figures).
Alternates C++ and Python rounds so that both see the same load.

Usage: python_bench.py BUILD_DIR [--rounds N] [--min-time S] [--json OUT]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
import timeit


def cpp_times(build, min_time):
    """BM_PlanPaper and BM_Detect_720p per call [s] from quadtrack-bench: (wall, CPU) means."""
    out = subprocess.run(
        [os.path.join(build, "quadtrack-bench"), "--benchmark_filter=^(BM_PlanPaper|BM_Detect_720p)$",
         f"--benchmark_min_time={min_time}", "--benchmark_format=json"],
        capture_output=True, text=True, check=True).stdout
    scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}
    return {b["name"]: (b["real_time"] * scale[b["time_unit"]], b["cpu_time"] * scale[b["time_unit"]])
            for b in json.loads(out)["benchmarks"]}


def arena(qt):
    """quadtrack-bench's arena (bench/vision_bench.cpp): a 1280x720 camera 6 m above a
    10 m x 5 m floor tilted by 0.17 rad, ten red discs, the goal, the robot's marker."""
    import numpy as np
    K = np.array([[700.0, 0, 639.5], [0, 700.0, 359.5], [0, 0, 1]])
    c, s = np.cos(0.17), np.sin(0.17)
    R = np.array([[1, 0, 0], [0, c, -s], [0, s, c]]) @ np.diag([1.0, -1.0, -1.0])
    H = qt.vision.floor_homography(K, R, [5.0, 3.55, 6.0])
    cam = qt.vision.Camera(camera={"image_size": [1280, 720], "H_image_floor": H.tolist()})
    palette = qt.vision.Palette.default()
    xs = [1.5, 3.0, 4.5, 6.0, 7.5, 2.2, 3.8, 5.4, 7.0, 8.6]
    discs = [(x, 1.4 if i < 5 else 3.8, 0.25, "red") for i, x in enumerate(xs)]
    discs.append((9.0, 4.2, 0.15, "green"))
    image = qt.vision.render_scene(cam, discs, robot=(0.8, 0.6, 0.5), palette=palette, noise=2.0,
                                   seed=7)
    return image, cam, palette


def py_time(stmt, min_time):
    """Seconds per call, (wall, CPU) means over one run of about min_time, as Google
    Benchmark reports its means (not the best of several repeats, which would favour Python)."""
    n, _ = timeit.Timer(stmt).autorange()
    n = max(n, int(n * min_time / 0.2) + 1)
    wall = timeit.Timer(stmt).timeit(number=n) / n
    cpu = timeit.Timer(stmt, timer=time.process_time).timeit(number=n) / n
    return wall, cpu


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--min-time", type=float, default=0.5)
    ap.add_argument("--json")
    a = ap.parse_args()
    sys.path.insert(0, os.path.join(a.build, "python"))
    import quadtrack as qt

    qt.vision.set_opencv_threads(1)  # as quadtrack-bench
    scenario = qt.Scenario.paper()
    image, cam, palette = arena(qt)
    d = qt.vision.detect(image, palette=palette, camera=cam)
    assert len(d.objects) >= 12 and d.robot is not None, d.to_dict()
    calls = {"BM_PlanPaper": lambda: qt.plan(scenario),
             "BM_Detect_720p": lambda: qt.vision.detect(image, palette=palette, camera=cam)}
    rows = {k: {"cpp": [], "python": []} for k in calls}
    for _ in range(a.rounds):
        for k, v in cpp_times(a.build, a.min_time).items():
            rows[k]["cpp"].append(v)
        for k, f in calls.items():
            rows[k]["python"].append(py_time(f, a.min_time))
    # Each round's Python figure over the C++ figure of the same round (the two minutes
    # nearest in time, under the same load); the median of those ratios.
    report = {}
    for k, r in rows.items():
        entry = {"rounds": a.rounds}
        line = f"{k}:"
        for i, clock in enumerate(("wall", "cpu")):
            cpp = statistics.median(x[i] for x in r["cpp"])
            py = statistics.median(x[i] for x in r["python"])
            ratio = statistics.median(p[i] / c[i] for p, c in zip(r["python"], r["cpp"]))
            entry[clock] = {"cpp_s": cpp, "python_s": py, "ratio": ratio}
            line += f" {clock}: C++ {cpp * 1e3:.4f} ms, Python {py * 1e3:.4f} ms, ratio {ratio:.3f};"
        report[k] = entry
        print(line + f" (medians over {a.rounds} alternated rounds)")
    if a.json:
        with open(a.json, "w", encoding="utf-8") as f:
            json.dump(report, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
