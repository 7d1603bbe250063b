#!/usr/bin/env python3
"""Independent check of mountopt's complete vehicle (stage 4 of problems/vehicle.toml)
with OpenSees.

Reads the model exported by `cargo run --release --example export_vehicle -- FILE.json`:
the stage-4 frame mesh (elasticBeamColumn, consistent mass -cMass, corner nodes held in
x and z, unsprung-mass nodes free along y only, suspension and tyre zeroLength springs),
the powertrain as one node at its CG with mass m and rotary inertia diag(Ixx, Iyy, Izz),
and each mount as a zeroLength element (local axes u, v from the mount's orientation,
rates ku, kv, kw) between an engine-side node and a frame-side node at the mount's
position, tied by rigidLink beam constraints to the CG node and to the attachment node
(the rigid bracket u = u_n + theta_n x d).

Like with like: OpenSees node mass has no products of inertia and -cMass uses the
torsional mass rho*J, so the Rust reference (`rust_hz`) zeroes the products of inertia
and uses rho*J; `rust_hz_as_shipped` is printed for information.
Asserts the largest relative frequency difference <= 0.5 % over the modes below 30 Hz.
"""
import json
import math
import sys

import openseespy.opensees as ops

from opensees_frame import DOF_INDEX, build_frame

TOL = 5e-3


def build_and_solve(data, n_modes):
    mesh = data["mesh"]
    build_frame(mesh)
    mat = 1
    ele = len(mesh["elements"]) + 1
    nxt = len(mesh["nodes"]) + 1
    for w in mesh["wheels"]:
        pos = mesh["nodes"][w["node"]]["position"]
        d = DOF_INDEX[w["dof"]]
        wheel, gnd = nxt, nxt + 1
        nxt += 2
        ops.node(wheel, *pos)
        ops.node(gnd, *pos)
        ops.fix(wheel, *[0 if c == d else 1 for c in range(6)])
        ops.fix(gnd, 1, 1, 1, 1, 1, 1)
        masses = [0.0] * 6
        masses[d] = w["unsprung_mass"]
        ops.mass(wheel, *masses)
        ops.uniaxialMaterial("Elastic", mat, w["suspension_stiffness"])
        ops.element("zeroLength", ele, w["node"] + 1, wheel, "-mat", mat, "-dir", d + 1)
        mat += 1
        ele += 1
        ops.uniaxialMaterial("Elastic", mat, w["tyre_stiffness"])
        ops.element("zeroLength", ele, wheel, gnd, "-mat", mat, "-dir", d + 1)
        mat += 1
        ele += 1
    pt = data["powertrain"]
    cg = nxt
    nxt += 1
    ops.node(cg, *pt["cg"])
    m = pt["mass"]
    ops.mass(cg, m, m, m, *pt["inertia_diagonal"])
    for mt in data["mounts"]:
        eng, frm = nxt, nxt + 1
        nxt += 2
        ops.node(eng, *mt["position"])
        ops.node(frm, *mt["position"])
        ops.rigidLink("beam", cg, eng)
        ops.rigidLink("beam", mt["node"] + 1, frm)
        mats = []
        for k in mt["rates"]:
            ops.uniaxialMaterial("Elastic", mat, k)
            mats.append(mat)
            mat += 1
        ops.element("zeroLength", ele, frm, eng, "-mat", *mats, "-dir", 1, 2, 3,
                    "-orient", *mt["u"], *mt["v"])
        ele += 1
    ops.constraints("Transformation")
    ops.numberer("RCM")
    lambdas = ops.eigen("-fullGenLapack", n_modes)
    return [math.copysign(math.sqrt(abs(l)), l) / (2 * math.pi) for l in lambdas]


def main(path):
    data = json.load(open(path))
    ref = data["rust_hz"]
    shipped = data["rust_hz_as_shipped"]
    n = min(len(ref), 30)
    ops_hz = build_and_solve(data, n)
    print(f"== complete vehicle (stage 4, flexible frame): {len(data['mesh']['nodes'])} frame nodes, "
          f"{len(data['mesh']['elements'])} elements, {len(data['mounts'])} mounts")
    print(f"{'mode':>4} {'OpenSees Hz':>12} {'mountopt Hz':>12} {'rel diff':>9} {'as shipped':>11}")
    worst = 0.0
    count = 0
    for k in range(n):
        d = abs(ref[k] - ops_hz[k]) / abs(ops_hz[k])
        if ops_hz[k] < 30.0:
            worst = max(worst, d)
            count += 1
        print(f"{k + 1:>4} {ops_hz[k]:>12.4f} {ref[k]:>12.4f} {d:>9.2e} {shipped[k]:>11.4f}")
    ok = count > 0 and worst <= TOL
    print(f"complete vehicle: {count} modes below 30 Hz, largest relative difference "
          f"{worst:.2e} (limit {TOL:.1e}; products of inertia zeroed and rho*J in both)")
    print("opensees vehicle comparison:", "PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "target/validate/vehicle_model.json"))
