//! `[[vehicle.mass]]` (issue 13, item 3): lumped masses at frame nodes enter the frame's
//! mass matrix in every stage and variant. The stage-4 vehicle's rigid-body mass
//! projections rise by exactly the added mass and its inertia about the axis (offset and
//! products included); on a symmetric rigid frame the bounce pair moves as the two-mass
//! chain's closed form says; the file's units do not change the result; the
//! Craig–Bampton reduction carries them.

use mountopt::problem::raw_vehicle::FrameVariant;
use mountopt::problem::{from_str, Format, LoadedProblem};
use mountopt::vehicle::cb::ReducedVehicle;
use mountopt::vehicle::coupled::{assemble_stage, run_stage, solve_stage, stage1_shapes};
use nalgebra::{DVector, Vector3};
use std::f64::consts::PI;
use std::path::Path;

fn vehicle_text() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/vehicle.toml"
    ))
    .unwrap()
}

fn load(text: &str) -> LoadedProblem {
    from_str(text, Format::Toml, Path::new("test.toml")).unwrap()
}

/// A 300 kg body (mm, kg, kg·mm², products integral as the file's powertrain) at a node
/// 0.15, 0.4, −0.2 m off it.
const BODY: &str = r#"
[[vehicle.mass]]
name = "body"
node = "L_z-1.20"
mass = 300
inertia = { xx = 4.0e7, yy = 6.0e7, zz = 3.0e7, xy = 2.0e6, xz = -1.0e6, yz = 5.0e5 }
offset = [150, 400, -200]
"#;

/// `vᵀ M v` for the stage-4 system's rigid motion: translation `t` plus rotation `w`
/// about the origin (unsprung masses follow their corner direction's translation).
fn rigid_projection(
    lp: &LoadedProblem,
    variant: FrameVariant,
    t: Vector3<f64>,
    w: Vector3<f64>,
) -> f64 {
    let (p, v) = (&lp.problem, lp.vehicle.as_ref().unwrap());
    let sys = assemble_stage(p, v, 4, variant).unwrap();
    let f = sys.frame.as_ref().unwrap();
    let n = sys.m.nrows();
    let at = |name: &str| f.nodes.iter().find(|m| m.name == name).unwrap().position;
    let mut x = DVector::zeros(n);
    let cg = p.powertrain.cg;
    let ucg = t + w.cross(&cg);
    for i in 0..3 {
        x[i] = ucg[i];
        x[i + 3] = w[i];
    }
    for i in 0..f.n_dofs() {
        let (name, dof) = f.dof_label(i).unwrap();
        x[6 + i] = match dof {
            Some(d) => {
                let u = t + w.cross(&at(&name));
                if d.index() < 3 {
                    u[d.index()]
                } else {
                    w[d.index() - 3]
                }
            }
            // wheel: moves along its corner's direction with the corner node
            None => {
                let c = v.corners.iter().find(|c| c.name == name).unwrap();
                let u = t + w.cross(&f.node_position(&c.node).unwrap());
                u[c.direction.index()]
            }
        };
    }
    (x.transpose() * &sys.m * &x)[0]
}

#[test]
fn stage4_mass_rises_by_exactly_the_added_mass_and_inertia() {
    let base = load(&vehicle_text());
    let with = load(&(vehicle_text() + BODY));
    let v = with.vehicle.as_ref().unwrap();
    assert_eq!(v.mass_names, ["body"]);
    let pm = &v.frame.point_masses[0];
    // integral products in the file: the tensor's entries are their negatives, kg·m²
    let j = pm.inertia();
    assert!((j[(0, 1)] + 2.0).abs() < 1e-12 && (j[(0, 2)] - 1.0).abs() < 1e-12);
    assert!((j[(1, 2)] + 0.5).abs() < 1e-12 && (j[(0, 0)] - 40.0).abs() < 1e-12);
    let d = Vector3::from(pm.offset);
    assert!((d - Vector3::new(0.15, 0.4, -0.2)).norm() < 1e-15);
    let x = v.frame.build().unwrap().node_position("L_z-1.20").unwrap() + d;
    for variant in [FrameVariant::Flexible, FrameVariant::Rigid] {
        // translations: the total mass (the vertical one includes the unsprung masses)
        for (k, t) in [Vector3::x(), Vector3::y(), Vector3::z()]
            .iter()
            .enumerate()
        {
            let w0 = Vector3::zeros();
            let dm =
                rigid_projection(&with, variant, *t, w0) - rigid_projection(&base, variant, *t, w0);
            assert!((dm - 300.0).abs() < 1e-9, "{variant:?} axis {k}: {dm}");
        }
        // rotations about the axes through the origin: m |e × x|² + eᵀ J e
        for e in [
            Vector3::x(),
            Vector3::y(),
            Vector3::z(),
            Vector3::new(0.6, 0.0, 0.8),
        ] {
            let z = Vector3::zeros();
            let di =
                rigid_projection(&with, variant, z, e) - rigid_projection(&base, variant, z, e);
            let want = 300.0 * e.cross(&x).norm_squared() + (e.transpose() * j * e)[0];
            assert!(
                (di - want).abs() < 1e-9 * want,
                "{variant:?} {e:?}: {di} vs {want}"
            );
        }
    }
    // a heavier vehicle has lower modes, also in the reduced model
    let f = |lp: &LoadedProblem| {
        let (p, v) = (&lp.problem, lp.vehicle.as_ref().unwrap());
        run_stage(p, v, 4, FrameVariant::Flexible)
            .unwrap()
            .modes
            .frequencies_hz()
    };
    let (fa, fb) = (f(&base), f(&with));
    assert!(fb[0] < fa[0], "{} vs {}", fb[0], fa[0]);
    let red = |lp: &LoadedProblem| {
        let (p, v) = (&lp.problem, lp.vehicle.as_ref().unwrap());
        ReducedVehicle::new(p, v)
            .unwrap()
            .powertrain_modes(&p.layout)
    };
    let (ra, rb) = (red(&base), red(&with));
    assert!(ra.iter().zip(&rb).any(|(a, b)| (a - b).abs() > 1e-3 * a));
}

/// A square rigid frame (1 m, corners on equal vertical springs, held in x and z), the
/// powertrain on four symmetric mounts at its centre, units `length`, `mass`, `inertia`.
fn square(units: &str, l: f64, kg: f64, inertia: f64, extra: &str) -> String {
    let p = |x: f64, y: f64, z: f64| format!("[{}, {}, {}]", x / l, y / l, z / l);
    let mut s = format!(
        r#"name = "square"
[units]
{units}
stiffness = "N/m"
angle = "deg"
[axes]
vertical = "+y"
crank = "+x"
[powertrain]
mass = {m}
cg = {cg}
inertia = {{ xx = {ixx}, yy = {iyy}, zz = {izz} }}
products_of_inertia = "integral"
[engine]
cylinders = 4
strokes = 4
idle_rpm = 900
[vehicle]
frame = "rigid"
rigid_factor = 1e6
max_element_length = {le}
[vehicle.material]
youngs_modulus_gpa = 200
poisson_ratio = 0.3
density_kg_m3 = 7850
[vehicle.section]
kind = "rectangular_hollow"
height = {h}
width = {w}
wall = {t}
"#,
        m = 120.0 / kg,
        cg = p(0.0, 0.4, -0.5),
        ixx = 6.0 / inertia,
        iyy = 8.0 / inertia,
        izz = 5.0 / inertia,
        le = 0.5 / l,
        h = 0.1 / l,
        w = 0.05 / l,
        t = 0.004 / l,
    );
    for (i, (x, z)) in [(-0.2, -0.3), (0.2, -0.3), (-0.2, -0.7), (0.2, -0.7)]
        .iter()
        .enumerate()
    {
        s += &format!(
            "[[mount]]\nname = \"m{i}\"\nposition = {}\nstiffness = [1e5, 2e5, 1e5]\norientation = {{ euler_zxz = [0, 0, 0] }}\n",
            p(*x, 0.3, *z)
        );
    }
    let nodes = [
        ("c1", -0.5, 0.0),
        ("c2", 0.5, 0.0),
        ("c3", 0.5, -1.0),
        ("c4", -0.5, -1.0),
        ("a", -0.5, -0.5),
        ("b", 0.5, -0.5),
        ("mid", 0.0, -0.5),
    ];
    for (n, x, z) in nodes {
        s += &format!(
            "[[vehicle.node]]\nname = \"{n}\"\nposition = {}\n",
            p(x, 0.0, z)
        );
    }
    for (a, b) in [
        ("c1", "c2"),
        ("c4", "c3"),
        ("c1", "a"),
        ("a", "c4"),
        ("c2", "b"),
        ("b", "c3"),
        ("a", "mid"),
        ("mid", "b"),
    ] {
        s += &format!("[[vehicle.member]]\nname = \"{a}-{b}\"\nstart = \"{a}\"\nend = \"{b}\"\n");
    }
    for i in 0..4 {
        s += &format!("[[vehicle.attachment]]\nmount = \"m{i}\"\nnode = \"mid\"\n");
    }
    for c in ["c1", "c2", "c3", "c4"] {
        s += &format!(
            "[[vehicle.corner]]\nname = \"{c}\"\nnode = \"{c}\"\nspring_rate = 2e4\nunsprung_mass = {}\ntyre_rate = 2e5\nrestrained = [\"x\", \"z\"]\n",
            20.0 / kg
        );
    }
    s + extra
}

/// The stage-3 frequencies (Hz, all modes) of the square frame.
fn stage3(text: &str) -> (Vec<f64>, f64) {
    let lp = load(text);
    let (p, v) = (&lp.problem, lp.vehicle.as_ref().unwrap());
    let s1 = stage1_shapes(p, v).unwrap();
    let sys = assemble_stage(p, v, 3, FrameVariant::Rigid).unwrap();
    let frame_mass = sys.frame.as_ref().unwrap().structural_mass();
    let r = solve_stage(sys, &s1).unwrap();
    (r.modes.frequencies_hz(), frame_mass)
}

/// The two-mass chain: `m1` on `k1` on `m2` on `k2` to ground, its two frequencies (Hz).
fn chain(m1: f64, k1: f64, m2: f64, k2: f64) -> [f64; 2] {
    let (a, b, c) = (m1 * m2, -(m1 * (k1 + k2) + m2 * k1), k1 * k2);
    let disc = (b * b - 4.0 * a * c).sqrt();
    [(-b - disc) / (2.0 * a), (-b + disc) / (2.0 * a)].map(|w2: f64| w2.sqrt() / (2.0 * PI))
}

fn closest(f: &[f64], want: f64) -> f64 {
    f.iter()
        .map(|x| (x - want).abs() / want)
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn a_mass_at_a_node_of_a_rigid_frame_moves_the_bounce_as_the_closed_form_says() {
    let si = r#"length = "m"
mass = "kg"
inertia = "kg*m^2""#;
    let body = "[[vehicle.mass]]\nname = \"body\"\nnode = \"mid\"\nmass = 250\n";
    let (bare, mf) = stage3(&square(si, 1.0, 1.0, 1.0, ""));
    let (loaded, _) = stage3(&square(si, 1.0, 1.0, 1.0, body));
    let (km, ks) = (4.0 * 2e5, 4.0 * 2e4);
    for (f, m2) in [(&bare, mf), (&loaded, mf + 250.0)] {
        for want in chain(120.0, km, m2, ks) {
            let d = closest(f, want);
            assert!(
                d < 1e-6,
                "bounce {want:.4} Hz (frame {m2} kg): nearest {d:e} off"
            );
        }
    }
    // the added mass does move the lower bounce (by ≈ √(m2/(m2 + 250)))
    let [lo_bare, _] = chain(120.0, km, mf, ks);
    let [lo, _] = chain(120.0, km, mf + 250.0, ks);
    assert!(lo < 0.7 * lo_bare && closest(&bare, lo) > 0.1);
}

#[test]
fn the_file_units_do_not_change_the_result() {
    let si = "length = \"m\"\nmass = \"kg\"\ninertia = \"kg*m^2\"";
    let mm = "length = \"mm\"\nmass = \"t\"\ninertia = \"kg*mm^2\"";
    // the same body in each file's units: 250 kg, 12 kg·m², 0.1 m up from the node
    let body = |kg: f64, l: f64, inertia: f64| {
        format!(
            "[[vehicle.mass]]\nname = \"body\"\nnode = \"mid\"\nmass = {}\ninertia = {{ xx = {}, yy = {}, zz = {}, xy = {} }}\noffset = [0, {}, 0]\n",
            250.0 / kg,
            12.0 / inertia,
            15.0 / inertia,
            9.0 / inertia,
            1.0 / inertia,
            0.1 / l
        )
    };
    let (a, _) = stage3(&square(si, 1.0, 1.0, 1.0, &body(1.0, 1.0, 1.0)));
    let (b, _) = stage3(&square(mm, 1e-3, 1e3, 1e-6, &body(1e3, 1e-3, 1e-6)));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() < 1e-9 * x, "{x} vs {y}");
    }
    let lp = load(&square(mm, 1e-3, 1e3, 1e-6, &body(1e3, 1e-3, 1e-6)));
    let pm = &lp.vehicle.unwrap().frame.point_masses[0];
    assert!((pm.mass - 250.0).abs() < 1e-12 && (pm.offset[1] - 0.1).abs() < 1e-15);
    assert!((pm.rotary_inertia[0] - 12.0).abs() < 1e-9 && (pm.products[0] + 1.0).abs() < 1e-12);
}
