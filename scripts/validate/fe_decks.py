#!/usr/bin/env python3
"""Solve mountopt's exported FE decks with two independent FE solvers and compare.

Exports (`mountopt export`) the thesis problem (6-DOF powertrain on grounded mounts) and
the complete vehicle of problems/vehicle.toml (stage 4, `--vehicle`) as Nastran bulk data
and CalculiX input, solves them with MYSTRAN (Nastran dialect) and ccx, parses the
frequencies (MYSTRAN's F06 table `MODE EXTRACTION EIGENVALUE RADIANS CYCLES`, ccx's .dat
table `E I G E N V A L U E   O U T P U T`), and compares them with mountopt's own
(`mountopt analyze --json`, `mountopt vehicle --json`, stage 4 `modes_hz`):

- 6-DOF decks: all six modes within 1e-6 relative (the decks carry the same K and M);
- vehicle, MYSTRAN: every mode up to `vehicle.modes_up_to_hz` (CBAR lumped translational
  mass plus the deck's torsional CONM2 lumps, against mountopt's consistent mass)
  within 0.5 %;
- vehicle, ccx: the modes below 30 Hz (powertrain, body and wheel-hop modes) within
  0.5 %; the frame modes above are printed, not asserted: ccx expands B32R BOX beams
  into bricks whose torsion is not Saint-Venant's J (the first frame torsion mode comes
  out ~13 % higher).

pyNastran must read both BDFs (cross-referenced) with no warning or error logged and no
card rejected. Prints one table per deck
and exits 1 on any mismatch.
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys

TOL_RIGID = 1e-6
TOL_FRAME = 5e-3
CCX_BELOW_HZ = 30.0


def run(cmd, cwd=None):
    r = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.stderr.write(r.stdout + r.stderr)
        raise SystemExit(f"failed ({r.returncode}): {' '.join(cmd)}")
    return r.stdout


def mystran_hz(bdf, mystran):
    d, name = os.path.split(bdf)
    run([mystran, name], cwd=d)
    f06 = os.path.join(d, os.path.splitext(name)[0] + ".F06")
    text = open(f06).read()
    if "FATAL" in text or "*ERROR" in text:
        raise SystemExit(f"MYSTRAN reported an error in {f06}")
    out = []
    block = text.split("MODE  EXTRACTION      EIGENVALUE")[-1]
    for line in block.splitlines()[1:]:
        f = line.split()
        if len(f) == 7 and f[0].isdigit():
            out.append(float(f[4]))
        elif out and not line.strip():
            break
    return out


def ccx_hz(inp):
    d, name = os.path.split(inp)
    stem = os.path.splitext(name)[0]
    log = run(["ccx", stem], cwd=d)
    if "*ERROR" in log:
        raise SystemExit(f"ccx reported an error on {inp}:\n{log}")
    text = open(os.path.join(d, stem + ".dat")).read()
    block = text.split("E I G E N V A L U E   O U T P U T")[1]
    out = []
    for line in block.splitlines():
        f = line.split()
        if len(f) == 5 and f[0].isdigit():
            out.append(float(f[3]))
        elif out and "P A R T" in line:
            break
    return out


class RecordingLog:
    """A pyNastran logger that keeps every warning and error."""

    def __init__(self):
        self.problems = []

    def debug(self, msg):
        pass

    def info(self, msg):
        pass

    def warning(self, msg):
        self.problems.append("warning: " + str(msg))

    def error(self, msg):
        self.problems.append("error: " + str(msg))

    def exception(self, msg):
        self.problems.append("exception: " + str(msg))

    def critical(self, msg):
        self.problems.append("critical: " + str(msg))


def pynastran_check(bdf):
    from pyNastran.bdf.bdf import BDF

    log = RecordingLog()
    model = BDF(log=log)
    model.read_bdf(bdf, xref=True)
    for name, n in sorted(model.reject_count.items()):
        log.problems.append(f"rejected (unknown to pyNastran): {name} x {n}")
    counts = ", ".join(f"{k} {v}" for k, v in sorted(model.card_count.items()) if k != "ENDDATA")
    print(f"pyNastran read {bdf}: {counts}; {len(log.problems)} warnings or rejected cards")
    for p in log.problems:
        print("  " + p)
    return not log.problems


def compare(title, ref, got, n, tol, extra_note=""):
    print(f"== {title}")
    print(f"{'mode':>4} {'mountopt Hz':>13} {'solver Hz':>13} {'rel diff':>10}")
    worst = 0.0
    for k in range(max(len(ref), len(got))):
        r = ref[k] if k < len(ref) else float("nan")
        g = got[k] if k < len(got) else float("nan")
        d = abs(g - r) / abs(r) if k < len(ref) and k < len(got) else float("nan")
        mark = "" if k < n else "  (not compared)"
        if k < n:
            worst = max(worst, d) if not math.isnan(d) else float("inf")
        print(f"{k + 1:>4} {r:>13.6f} {g:>13.6f} {d:>10.2e}{mark}")
    ok = n > 0 and len(got) >= n and worst <= tol
    print(f"{title}: {n} lowest modes compared, largest relative difference {worst:.2e} "
          f"(limit {tol:.0e}){extra_note}: {'PASS' if ok else 'FAIL'}")
    return ok


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--mountopt", default="target/release/mountopt")
    ap.add_argument("--mystran", required=True)
    ap.add_argument("--out", default="target/validate/fe_decks")
    a = ap.parse_args()
    out = os.path.abspath(a.out)
    ok = True
    rigid_ref = [m["frequency_hz"] for m in json.loads(
        run([a.mountopt, "analyze", "problems/thesis.toml", "--json"]))["modes"]]
    veh = json.loads(run([a.mountopt, "vehicle", "problems/vehicle.toml", "--json"]))
    stage4 = [s for s in veh["stages"] if s["stage"] == 4][0]
    veh_ref = stage4["modes_hz"]
    for fmt in ["nastran", "calculix"]:
        run([a.mountopt, "export", "problems/thesis.toml", "--format", fmt,
             "--out", os.path.join(out, "thesis")])
        run([a.mountopt, "export", "problems/vehicle.toml", "--vehicle", "--format", fmt,
             "--out", os.path.join(out, "vehicle")])
    for deck in ["thesis/powertrain.bdf", "vehicle/vehicle.bdf"]:
        ok &= pynastran_check(os.path.join(out, deck))
    got = mystran_hz(os.path.join(out, "thesis/powertrain.bdf"), a.mystran)
    ok &= compare("thesis 6-DOF deck, MYSTRAN (CONM2, RBE2, CBUSH/CORD2R)", rigid_ref, got, 6, TOL_RIGID)
    got = ccx_hz(os.path.join(out, "thesis/powertrain.inp"))
    ok &= compare("thesis 6-DOF deck, CalculiX (RIGID BODY, aux inertia nodes, SPRING2)",
                  rigid_ref, got[:6], 6, TOL_RIGID)
    got = mystran_hz(os.path.join(out, "vehicle/vehicle.bdf"), a.mystran)
    ok &= compare(f"vehicle stage-4 deck ({stage4['frame']} frame), MYSTRAN (CBAR/PBAR, CELAS2)",
                  veh_ref, got[:len(veh_ref)], len(veh_ref), TOL_FRAME,
                  f"; every mode up to {max(veh_ref):.1f} Hz")
    got = ccx_hz(os.path.join(out, "vehicle/vehicle.inp"))
    n_low = sum(1 for f in veh_ref if f < CCX_BELOW_HZ)
    ok &= compare(f"vehicle stage-4 deck ({stage4['frame']} frame), CalculiX (B32R BOX, SPRING2/1)",
                  veh_ref, got[:len(veh_ref)], n_low, TOL_FRAME,
                  f"; the modes below {CCX_BELOW_HZ:.0f} Hz")
    print("fe deck comparison:", "PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
