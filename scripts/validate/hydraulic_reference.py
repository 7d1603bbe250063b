#!/usr/bin/env python3
"""Independent reference for the hydraulic mount model (issue 12): numpy solves the
chamber-continuity and track-momentum equations as a linear system at each frequency
(not the closed form mountopt uses) and writes tests/data/hydraulic_reference.csv.

Unknowns per frequency (unit piston displacement x = 1): the upper-chamber pressure p1
and the volume V_k through each fluid path k (inertia track; decoupler when open):
    C1 p1 + sum_k V_k = A_p x                      (upper chamber: p1 = (A_p x - sum V)/C1)
    (-w^2 I_k + i w R_k) V_k = p1 - (sum V)/C2     (momentum of path k, lower chamber p2)
and the force on the mount F = (k_r + i w b_r) x + A_p p1.
Parameters: the plausible set of shared/notes/mount-dynamics.md; the decoupler case adds
I_d = 2e4 kg/m^4, R_d = 1e6 N s/m^5. Run: python3 scripts/validate/hydraulic_reference.py
(writes the file); with --check (CI) it recomputes and compares with the committed file
to 1e-12 relative, exit 1 on a difference.
"""
import csv
import os
import sys
import numpy as np

KR, BR, AP, C1, C2, IT, RT = 2e5, 50.0, 4e-3, 6.4e-11, 5e-9, 4e6, 1.5e8
DEC = (2e4, 1e6)


def k_star(f, paths):
    w = 2 * np.pi * f
    n = len(paths)
    a = np.zeros((n + 1, n + 1), dtype=complex)
    b = np.zeros(n + 1, dtype=complex)
    a[0, 0] = C1
    a[0, 1:] = 1.0
    b[0] = AP
    for k, (i_k, r_k) in enumerate(paths):
        row = k + 1
        a[row, 0] = -1.0
        a[row, 1:] = 1.0 / C2
        a[row, row] += -w * w * i_k + 1j * w * r_k
    p1 = np.linalg.solve(a, b)[0]
    return KR + 1j * w * BR + AP * p1


def rows():
    freqs = np.concatenate([np.geomspace(0.1, 300.0, 60), [3.8, 8.0, 10.0, 11.4, 100.0]])
    for case, paths in [("track", [(IT, RT)]), ("decoupler", [(IT, RT), DEC])]:
        for f in sorted(freqs):
            k = k_star(f, paths)
            yield [case, float(f), float(k.real), float(k.imag)]


def main():
    out = os.path.join(os.path.dirname(__file__), "..", "..", "tests", "data", "hydraulic_reference.csv")
    if "--check" in sys.argv:
        with open(out) as fh:
            stored = list(csv.reader(fh))[1:]
        new = list(rows())
        bad = 0
        for s, n in zip(stored, new):
            vals = [float(x) for x in s[1:]]
            scale = abs(complex(vals[1], vals[2]))
            if s[0] != n[0] or abs(vals[0] - n[1]) > 1e-12 * vals[0] or \
                    abs(vals[1] - n[2]) > 1e-12 * scale or abs(vals[2] - n[3]) > 1e-12 * scale:
                bad += 1
        if len(stored) != len(new) or bad:
            print(f"hydraulic reference: {bad} rows differ from a fresh numpy solve ({len(stored)} vs {len(new)} rows)")
            sys.exit(1)
        print(f"hydraulic reference: {len(new)} rows equal a fresh numpy solve (numpy {np.__version__})")
        return
    with open(out, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["case", "frequency_hz", "re_n_per_m", "im_n_per_m"])
        for r in rows():
            w.writerow([r[0]] + [repr(x) for x in r[1:]])
    print(f"wrote {os.path.normpath(out)}")


if __name__ == "__main__":
    main()
