#!/usr/bin/python3
"""Writes find_peaks_scipy.txt: scipy.signal.find_peaks(x, prominence=p) on random
signals without plateaus (continuous random values), the oracle for
tests/test_find_peaks.cpp. Run from tests/data/:  python3 make_find_peaks_fixture.py
Format, one record per three lines:
  signal <id> <threshold> <n> x0 x1 ...            (values as repr(float): exact doubles)
  peaks <id> <count> i0 i1 ...
  prominences <id> <count> p0 p1 ...
"""
import numpy as np
from scipy.signal import find_peaks

rng = np.random.default_rng(20231216)
records = []
for k in range(48):
    n = int(rng.integers(3, 300))
    kind = k % 3
    if kind == 0:
        x = rng.normal(size=n)
    elif kind == 1:
        x = np.cumsum(rng.normal(size=n))
    else:
        t = np.arange(n)
        x = 30 * np.sin(2 * np.pi * t / rng.uniform(20, 90)) + rng.normal(scale=2.0, size=n)
    assert np.all(np.diff(x) != 0), "no plateaus"
    threshold = [0.0, 0.5, 2.0, 8.0][k % 4]
    peaks, props = find_peaks(x, prominence=threshold)
    records.append((k, threshold, x, peaks, props["prominences"]))

with open("find_peaks_scipy.txt", "w") as f:
    for k, threshold, x, peaks, prom in records:
        f.write(f"signal {k} {threshold!r} {len(x)} " + " ".join(repr(float(v)) for v in x) + "\n")
        f.write(f"peaks {k} {len(peaks)} " + " ".join(str(int(i)) for i in peaks) + "\n")
        f.write(f"prominences {k} {len(prom)} " + " ".join(repr(float(v)) for v in prom) + "\n")
