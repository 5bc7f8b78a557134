#!/usr/bin/env python3
"""Times scipy.signal.welch on the float64 array in FILE for each nperseg given; prints
"nperseg seconds" lines. Used by bench/welch_bench.cpp (run through scripts/with-scipy.sh)."""
import sys
import time
import numpy as np
import scipy.signal

x = np.fromfile(sys.argv[1], dtype=np.float64)
for n in (int(a) for a in sys.argv[2:]):
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        scipy.signal.welch(x, 100.0, window="hann", nperseg=n, noverlap=n // 2, detrend="constant", scaling="density")
        best = min(best, time.perf_counter() - t0)
    print(n, best)
