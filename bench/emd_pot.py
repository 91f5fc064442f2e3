#!/usr/bin/python3
"""Reference EMD values and timings from POT (ot.emd2), for crowdctl's EMD test and benchmark.

Usage: /usr/bin/python3 bench/emd_pot.py PROBLEMS_FILE [--repeat R]
PROBLEMS_FILE (text): first line P (number of problems); then per problem a line "n m",
a line with n source masses, a line with m target masses, and n lines of m costs.
Prints one line per problem: "<emd2 value %.17g> <seconds per solve %.9g>", timing only the
ot.emd2 call (best of R repeats, default 5). Exits 3 if POT is not installed.
"""
import sys
import time

try:
    import numpy as np
    import ot
except ImportError as e:  # pragma: no cover
    print("POT not available: %s" % e, file=sys.stderr)
    sys.exit(3)


def main():
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    repeat = 5
    if "--repeat" in sys.argv:
        repeat = int(sys.argv[sys.argv.index("--repeat") + 1])
    with open(sys.argv[1]) as f:
        tok = f.read().split()
    pos = 0
    count = int(tok[pos]); pos += 1
    for _ in range(count):
        n, m = int(tok[pos]), int(tok[pos + 1]); pos += 2
        a = np.array(tok[pos:pos + n], dtype=np.float64); pos += n
        b = np.array(tok[pos:pos + m], dtype=np.float64); pos += m
        M = np.array(tok[pos:pos + n * m], dtype=np.float64).reshape(n, m); pos += n * m
        a /= a.sum()
        b /= b.sum()
        best = float("inf")
        val = None
        for _ in range(repeat):
            t0 = time.perf_counter()
            val = ot.emd2(a, b, M, numItermax=10000000)
            best = min(best, time.perf_counter() - t0)
        print("%.17g %.9g" % (float(val), best))


if __name__ == "__main__":
    main()
