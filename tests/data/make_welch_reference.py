#!/usr/bin/env python3
"""Reference PSDs from scipy.signal.welch for tests/common/dsp/welch_test.cpp.

Run with scipy available (it is not a build or test dependency):
    scripts/with-scipy.sh /usr/bin/python3 tests/data/make_welch_reference.py

Each case writes tests/data/welch_<name>.txt:
    line 1: fs nperseg noverlap n_samples n_bins
    line 2: the integer input samples, space separated (integers, so both sides read them exactly)
    line 3: the PSD bins of scipy.signal.welch(x, fs, window='hann', nperseg, noverlap,
            detrend='constant', scaling='density'), %.17g
"""
import os
import numpy as np
import scipy
import scipy.signal

HERE = os.path.dirname(os.path.abspath(__file__))
CASES = [
    # name, fs, nperseg, n
    ("n256_even", 100.0, 256, 2000),
    ("n256_oddlen", 100.0, 256, 2001),
    ("n1024", 100.0, 1024, 6000),
    ("n1000_nonpow2", 250.0, 1000, 5003),
    ("n255_oddseg", 50.0, 255, 3000),
]

def main():
    rng = np.random.default_rng(20261213)
    for name, fs, n, length in CASES:
        t = np.arange(length) / fs
        x = 3000 * np.sin(2 * np.pi * 12.3 * t) + 800 * np.sin(2 * np.pi * 1.1 * t) + rng.normal(0, 500, length) + 20000
        x = np.round(x).astype(np.int64)
        f, p = scipy.signal.welch(x.astype(float), fs, window="hann", nperseg=n, noverlap=n // 2,
                                  detrend="constant", scaling="density")
        with open(os.path.join(HERE, f"welch_{name}.txt"), "w") as out:
            out.write(f"{fs} {n} {n // 2} {length} {len(p)}\n")
            out.write(" ".join(str(v) for v in x) + "\n")
            out.write(" ".join("%.17g" % v for v in p) + "\n")
    print("scipy", scipy.__version__, "numpy", np.__version__, "wrote", len(CASES), "cases")

if __name__ == "__main__":
    main()
