#!/usr/bin/env python3
"""CPD speed, zimorph against PyPI pycpd, on identical points, side by side.

    bash scripts/full-fonts.sh
    python3 -m venv target/bench-venv && target/bench-venv/bin/pip install pycpd numpy
    target/bench-venv/bin/python scripts/bench-cpd.py [FONT] [CHAR]

Runs `zimorph bench cpd` (which dumps the normalised skeleton of CHAR and its template's medians
to target/bench/cpd/ and times 50 affine and 50 non-rigid iterations), then times pycpd's
AffineRegistration and DeformableRegistration for the same 50 iterations (tolerance 0, so
neither stops early; w = 0.1, beta = 2, lambda = 2) and prints the ratios.
"""
import subprocess, sys, time
import numpy as np
from pycpd import AffineRegistration, DeformableRegistration

font = sys.argv[1] if len(sys.argv) > 1 else "target/full-fonts/wqy-microhei.ttc"
ch = sys.argv[2] if len(sys.argv) > 2 else "永"
out = subprocess.run(["cargo", "run", "--release", "-q", "--", "bench", "cpd", font, "--ch", ch, "--iterations", "50"],
                     check=True, capture_output=True, text=True).stdout
print(out.strip())
ours = {k: float(out.split(k + " ")[1].split(" ms")[0]) for k in ("affine", "non-rigid")}
X = np.loadtxt("target/bench/cpd/X.txt")
Y = np.loadtxt("target/bench/cpd/Y.txt")


def timed(make):
    runs = []
    for _ in range(5):
        reg = make()
        t0 = time.perf_counter()
        reg.register()
        runs.append((time.perf_counter() - t0) * 1e3)
    return sorted(runs)[2]


ta = timed(lambda: AffineRegistration(X=X, Y=Y, w=0.1, max_iterations=50, tolerance=0.0))
tn = timed(lambda: DeformableRegistration(X=X, Y=Y, w=0.1, alpha=2.0, beta=2.0, max_iterations=50, tolerance=0.0))
print(f"pycpd: affine {ta:.3f} ms, non-rigid {tn:.3f} ms (median of 5)")
print(f"ratio pycpd / zimorph: affine {ta / ours['affine']:.1f}x, non-rigid {tn / ours['non-rigid']:.1f}x")
