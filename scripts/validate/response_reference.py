#!/usr/bin/env python3
"""Independent reference for the 6-DOF forced response (issue 13): numpy reads
tests/data/response_reference.toml itself (tomllib), builds its own rotation, mass,
stiffness and damping matrices and loads, solves (K*(f) + i w C - w^2 M) x = F with
numpy.linalg.solve at every speed and component, and writes
tests/data/response_reference.csv: per speed and component the frequency, the CG's
displacement amplitudes and each mount's force-on-the-body amplitudes per vehicle axis.

Conventions (README "Excitation", shared/pms-model.md): x = [translation; rotation] at
the CG; a point at r from the CG moves by B x with B = [I | -[r]x]; mount stiffness
R diag(k*) R^T in vehicle axes, R = Rz(a) Rx(b) Rz(c) for euler_zxz; laws hysteretic
k_dyn (1 + i eta), Kelvin-Voigt k + i w c, constant k; modal damping
C = M Phi diag(2 zeta w_j) Phi^T M with the static modes (Phi^T M Phi = I); the firing
torque T(rpm) e^{i phase} about +crank at order cylinders*2/strokes, linear in its
table; a point load at P acts at the CG as [F; M + (P - cg) x F].

Run: python3 scripts/validate/response_reference.py (writes the file); --check (CI)
recomputes and compares with the committed file to 1e-12 relative, exit 1 on a
difference.
"""
import csv
import os
import sys
import tomllib
import numpy as np

HERE = os.path.dirname(__file__)
DATA = os.path.join(HERE, "..", "..", "tests", "data")


def rot(axis, deg):
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def skew(r):
    return np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])


def axis(spec):
    sign = -1.0 if spec[0] == "-" else 1.0
    v = np.zeros(3)
    v["xyz".index(spec[-1])] = sign
    return v


def model(p):
    mm = 1e-3
    cg = np.array(p["powertrain"]["cg"]) * mm
    i = p["powertrain"]["inertia"]
    inertia = np.array([[i["xx"], -i["xy"], -i["xz"]], [-i["xy"], i["yy"], -i["yz"]], [-i["xz"], -i["yz"], i["zz"]]])
    m = np.zeros((6, 6))
    m[:3, :3] = p["powertrain"]["mass"] * np.eye(3)
    m[3:, 3:] = inertia
    mounts = []
    for s in p["mount"]:
        r = np.eye(3)
        if "orientation" in s:
            a, b, c = s["orientation"]["euler_zxz"]
            r = rot("z", a) @ rot("x", b) @ rot("z", c)
        k = np.array(s["stiffness"]) * 1e3
        law = s.get("rate_model", {}).get("all", {"model": "constant"})
        arm = np.array(s["position"]) * mm - cg
        b = np.hstack([np.eye(3), -skew(arm)])
        mounts.append((s["name"], r, k, law, b))
    return cg, m, mounts


def rates(k, law, w):
    if law["model"] == "hysteretic":
        return k * law["dynamic_ratio"] * (1 + 1j * law["loss_factor"])
    if law["model"] == "kelvin_voigt":
        return k + 1j * w * law["damping"] * 1e3
    return k.astype(complex)


def loads(p, cg):
    """Components: (label, order or None, fixed Hz or None, function rpm -> F)."""
    out = []
    crank = axis(p["axes"]["crank"])
    f = p["excitation"]["firing"]
    e = p["engine"]
    order = e["cylinders"] * 2 / e["strokes"]
    phase = np.exp(1j * np.radians(f.get("phase_deg", 0.0)))
    table = f["amplitude"]

    def firing(rpm):
        t = np.interp(rpm, table["rpm"], table["torque"])
        return np.concatenate([np.zeros(3), t * phase * crank])

    out.append((order, None, firing))
    for l in p["excitation"].get("load", []):
        ph = np.exp(1j * np.radians(l.get("phase_deg", 0.0)))
        force = np.array(l.get("force_n", [0, 0, 0])) * ph
        moment = np.array(l.get("moment_n_m", [0, 0, 0])) * ph
        arm = np.array(l["point"]) * 1e-3 - cg
        vec = np.concatenate([force, moment + np.cross(arm, force)])
        out.append((l.get("order"), l.get("frequency_hz"), lambda rpm, v=vec: v))
    # mountopt orders the components: orders ascending, then fixed frequencies.
    out.sort(key=lambda c: (0, c[0]) if c[0] is not None else (1, c[1]))
    return out


def rows():
    with open(os.path.join(DATA, "response_reference.toml"), "rb") as fh:
        p = tomllib.load(fh)
    cg, m, mounts = model(p)
    k0 = sum(b.T @ r @ np.diag(k) @ r.T @ b for _, r, k, _, b in mounts)
    lam, v = np.linalg.eigh(np.linalg.inv(np.linalg.cholesky(m)) @ k0 @ np.linalg.inv(np.linalg.cholesky(m)).T)
    phi = np.linalg.inv(np.linalg.cholesky(m)).T @ v
    zeta = p["excitation"].get("damping_ratio", 0.0)
    c = m @ phi @ np.diag(2 * zeta * np.sqrt(lam)) @ phi.T @ m
    ex = p["excitation"]
    speeds = np.linspace(p["engine"]["idle_rpm"], ex["max_rpm"], ex["rpm_points"])
    comps = loads(p, cg)
    for rpm in speeds:
        for ci, (order, fixed, load) in enumerate(comps):
            f = order * rpm / 60 if order is not None else fixed
            w = 2 * np.pi * f
            ks = [(b, r @ np.diag(rates(k, law, w)) @ r.T) for _, r, k, law, b in mounts]
            a = sum(b.T @ kk @ b for b, kk in ks) + 1j * w * c - w * w * m
            x = np.linalg.solve(a, load(rpm))
            row = [float(rpm), ci, float(f)] + [float(v) for v in np.abs(x)]
            for b, kk in ks:
                row += [float(v) for v in np.abs(kk @ (b @ x))]
            yield row


def main():
    out = os.path.join(DATA, "response_reference.csv")
    with open(os.path.join(DATA, "response_reference.toml"), "rb") as fh:
        names = [m["name"] for m in tomllib.load(fh)["mount"]]
    header = ["rpm", "component", "f_hz"] + [f"cg_{c}" for c in ["x_m", "y_m", "z_m", "rx_rad", "ry_rad", "rz_rad"]]
    header += [f"{n}_f{a}_n" for n in names for a in "xyz"]
    if "--check" in sys.argv:
        with open(out) as fh:
            stored = [[float(v) for v in r] for r in list(csv.reader(fh))[1:]]
        new = list(rows())
        bad = sum(
            1
            for s, n in zip(stored, new)
            if any(abs(a - b) > 1e-12 * max(abs(b), 1e-300) for a, b in zip(s, n))
        )
        if len(stored) != len(new) or bad:
            print(f"response reference: {bad} rows differ from a fresh numpy solve ({len(stored)} vs {len(new)} rows)")
            sys.exit(1)
        print(f"response reference: {len(new)} rows equal a fresh numpy solve (numpy {np.__version__})")
        return
    with open(out, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for r in rows():
            w.writerow([repr(v) for v in r])
    print(f"wrote {os.path.normpath(out)}")


if __name__ == "__main__":
    main()
