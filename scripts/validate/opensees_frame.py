#!/usr/bin/env python3
"""Independent check of mountopt's vehicle frame FE model with OpenSees.

Reads the mesh exported by `cargo run --release --example export_frame -- FILE.json`
(identical nodes and elements), rebuilds it in OpenSeesPy with `elasticBeamColumn`
elements (Linear geometric transformation, `vecxz` = the element's local z from Rust,
consistent mass `-cMass`), solves the eigenproblem for the frame free-free and held
in x, y, z at the suspension nodes, and on its suspension (zeroLength springs, a
1-DOF unsprung-mass node per wheel, tyre springs to fixed ground nodes), and compares
the frequencies.

Torsional mass: OpenSees' ElasticBeam3d consistent mass uses a rotary inertia of
(mass per length) * Jx / A = rho*J (SRC/element/elasticBeamColumn/ElasticBeam3d.cpp,
getMass), whereas mountopt defaults to rho*Ip (Ip = Iy + Iz). Like is compared with
like: OpenSees against mountopt's TorsionalMass::TorsionConstant run
(`rust_hz_torsion_j`); the difference to the rho*Ip default is printed for information.

Asserts: largest relative difference <= 0.5 % for the non-rigid modes below 30 Hz
(none exist in the bare frames: their first elastic modes are ~47 and ~51 Hz; on the
suspension they are the bounce/pitch/roll and wheel-hop modes) and for the first 20
non-rigid modes, and that OpenSees finds the rigid-body modes at ~0 Hz. Exit status 1
on failure.
"""
import json
import sys

import openseespy.opensees as ops

TOL = 5e-3
DOF_INDEX = {"ux": 0, "uy": 1, "uz": 2, "rx": 3, "ry": 4, "rz": 5}


def build_frame(mesh):
    """A fresh OpenSees model of the exported mesh: nodes, held DOFs, beams (cMass)."""
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    for i, node in enumerate(mesh["nodes"]):
        ops.node(i + 1, *node["position"])
    for node_index, dofs in mesh["held"]:
        flags = [0] * 6
        for d in dofs:
            flags[DOF_INDEX[d]] = 1
        ops.fix(node_index + 1, *flags)
    for e, el in enumerate(mesh["elements"]):
        tag = e + 1
        ops.geomTransf("Linear", tag, *el["local_z"])
        i, j = el["nodes"]
        ops.element(
            "elasticBeamColumn", tag, i + 1, j + 1,
            el["area"], el["youngs_modulus"], el["shear_modulus"], el["j"],
            el["iy"], el["iz"], tag,
            "-mass", el["density"] * el["area"], "-cMass",
        )


def opensees_frequencies(mesh, n_modes):
    build_frame(mesh)
    n_nodes = len(mesh["nodes"])
    for pm in mesh.get("point_masses", []):
        j = pm["inertia"]
        if any(pm["offset"]) or any(j[a][b] for a in range(3) for b in range(3) if a != b):
            raise SystemExit("opensees_frame: an offset point mass or products of inertia are not modelled here")
        ops.mass(pm["node"] + 1, pm["mass"], pm["mass"], pm["mass"], j[0][0], j[1][1], j[2][2])
    mat_tag = 1
    ele_tag = len(mesh["elements"]) + 1
    extra = n_nodes + 1
    ground = []
    for node_index, dof, k in mesh.get("ground_springs", []):
        g = extra
        extra += 1
        ops.node(g, *mesh["nodes"][node_index]["position"])
        ops.fix(g, 1, 1, 1, 1, 1, 1)
        ops.uniaxialMaterial("Elastic", mat_tag, k)
        ops.element("zeroLength", ele_tag, g, node_index + 1, "-mat", mat_tag,
                    "-dir", DOF_INDEX[dof] + 1)
        mat_tag += 1
        ele_tag += 1
        ground.append(g)
    for w in mesh.get("wheels", []):
        # unsprung mass: a node at the frame node's position, free only along the
        # suspension travel; suspension spring to the frame node, tyre spring to ground
        pos = mesh["nodes"][w["node"]]["position"]
        d = DOF_INDEX[w["dof"]]
        wheel, gnd = extra, extra + 1
        extra += 2
        ops.node(wheel, *pos)
        ops.node(gnd, *pos)
        ops.fix(wheel, *[0 if c == d else 1 for c in range(6)])
        ops.fix(gnd, 1, 1, 1, 1, 1, 1)
        masses = [0.0] * 6
        masses[d] = w["unsprung_mass"]
        ops.mass(wheel, *masses)
        ops.uniaxialMaterial("Elastic", mat_tag, w["suspension_stiffness"])
        ops.element("zeroLength", ele_tag, w["node"] + 1, wheel, "-mat", mat_tag,
                    "-dir", d + 1)
        mat_tag += 1
        ele_tag += 1
        if w["tyre_stiffness"] > 0.0:
            ops.uniaxialMaterial("Elastic", mat_tag, w["tyre_stiffness"])
            ops.element("zeroLength", ele_tag, wheel, gnd, "-mat", mat_tag, "-dir", d + 1)
            mat_tag += 1
            ele_tag += 1
    # full generalized LAPACK solver: handles the singular K of the free-free frame
    lambdas = ops.eigen("-fullGenLapack", n_modes)
    freqs = []
    for lam in lambdas:
        lam = float(lam)
        f = (abs(lam) ** 0.5) / (2.0 * 3.141592653589793)
        freqs.append(f if lam >= 0 else -f)
    return freqs


def rel(a, b):
    return abs(a - b) / abs(b)


def main(path):
    data = json.load(open(path))
    ok = True
    for name, cfg in data["configs"].items():
        rigid = cfg["rigid_body_modes"]
        n = rigid + 20
        ops_hz = opensees_frequencies(cfg["mesh"], n)
        rust_j = cfg["rust_hz_torsion_j"][:n]
        rust_ip = cfg["rust_hz_torsion_ip"][:n]
        print(f"== {name}: {len(cfg['mesh']['nodes'])} nodes, "
              f"{len(cfg['mesh']['elements'])} elements, {rigid} rigid-body modes")
        print(f"{'mode':>4} {'OpenSees Hz':>12} {'mountopt rho*J':>15} {'rel diff':>9} "
              f"{'mountopt rho*Ip':>16} {'rel diff':>9}")
        for k in range(n):
            if k < rigid:
                print(f"{k + 1:>4} {ops_hz[k]:>12.4f} {rust_j[k]:>15.4f} {'(rigid)':>9} "
                      f"{rust_ip[k]:>16.4f}")
                continue
            print(f"{k + 1:>4} {ops_hz[k]:>12.4f} {rust_j[k]:>15.4f} "
                  f"{rel(rust_j[k], ops_hz[k]):>9.2e} {rust_ip[k]:>16.4f} "
                  f"{rel(rust_ip[k], ops_hz[k]):>9.2e}")
        rigid_ok = all(abs(f) < 1e-2 for f in ops_hz[:rigid])
        elastic = range(rigid, n)
        below30 = [k for k in elastic if ops_hz[k] < 30.0]
        d30 = max((rel(rust_j[k], ops_hz[k]) for k in below30), default=0.0)
        d20 = max(rel(rust_j[k], ops_hz[k]) for k in elastic)
        dip = max(rel(rust_ip[k], ops_hz[k]) for k in elastic)
        print(f"{name}: largest rel. difference (like with like, rho*J): "
              f"{len(below30)} modes below 30 Hz: {d30:.2e}; first 20 elastic modes: {d20:.2e}; "
              f"(rho*Ip default vs OpenSees: {dip:.2e}); rigid modes ~0 in OpenSees: {rigid_ok}")
        ok = ok and d30 <= TOL and d20 <= TOL and rigid_ok
    print("opensees comparison:", "PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "target/frame_mesh.json"))
