//! CalculiX (`ccx` 2.20) input of an [`FeDeck`]: a `*FREQUENCY` step (ARPACK).
//!
//! - The powertrain: `*RIGID BODY` over the engine-side mount nodes with the CG as
//!   `REF NODE` and a `ROT NODE` (whose translations are the body's rotations θ). The
//!   mass `m` is a `MASS` element on the CG node. `ccx` has no rotary-inertia element,
//!   so the tensor `J = Σ_k I_k e_k e_kᵀ` (principal moments `I_k`, axes `e_k`) is carried
//!   exactly by three auxiliary nodes: node `k`'s x-translation is tied by `*EQUATION` to
//!   `e_k · θ` (its y and z held) and carries a `MASS` `I_k`, so its kinetic energy is
//!   `½ I_k (e_k · θ̇)²` and the three sum to `½ θ̇ᵀ J θ̇`. This holds for any positive-
//!   definite `J`, also one that breaks the triangle inequality (the thesis's).
//! - Mount `i`: per local direction a `SPRING2` element (DOF pair 1–1, 2–2, 3–3) with an
//!   `*ORIENTATION, SYSTEM=RECTANGULAR` `a = R e1`, `b = R e2`, the rate its static rate
//!   (N/m); zero rates are left out. The frame-side node is held (6-DOF deck) or joined
//!   to its attachment node by a bracket (below).
//! - Complete vehicle: each of mountopt's beam elements as one `B32R` beam (a midside
//!   node added; `ccx` takes `BOX` sections on `B32R` only) with a `BOX` section
//!   (`a` = height along the section depth `e2`, given as direction 1; `b` = width;
//!   four equal walls): `ccx` expands them into `C3D20R` bricks, so shear deformation and
//!   the section's rotary inertia are in, and its torsion is that of the expanded box,
//!   not Saint-Venant's `J` (a `BOX` only fits `rectangular_hollow` sections; others are
//!   an error). Brackets: a `B31` of a stiff, massless `RECT` section (E = 10⁴ × the
//!   stiffest member's, ρ = 0) from the attachment node to the mount's frame-side node
//!   (`ccx` cannot tie two nodes rigidly: a two-node `*RIGID BODY` leaves the rotation
//!   about their line undefined), or translations tied by `*EQUATION` where the two
//!   coincide. Corners: a `SPRING2` suspension spring to a `MASS` unsprung node free along
//!   the travel direction only, a `SPRING1` tyre to ground; corner nodes held (`*BOUNDARY`)
//!   in their restrained directions.
//!
//! Units: SI (N, m, kg, s), stated in the header. Real numbers carry a decimal point.

use super::deck::{dof_number, FeDeck, FeFrame};
use super::{header_lines, DeckInfo, ExportError};
use crate::model::Problem;
use crate::vehicle::frame::Dof;
use crate::vehicle::section::Section;
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use std::fmt::Write;

/// A real number with a decimal point and 13 significant digits.
fn r(x: f64) -> String {
    format!("{x:.12E}")
}

/// Element id counter and the extra nodes after the deck's.
struct Ids {
    element: usize,
    node: usize,
}

impl Ids {
    fn element(&mut self) -> usize {
        self.element += 1;
        self.element
    }
    fn node(&mut self) -> usize {
        self.node += 1;
        self.node
    }
}

/// The principal moments and axes of `j` (columns), `J = Σ I_k e_k e_kᵀ`.
pub fn principal(j: &Matrix3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    let e = SymmetricEigen::new(*j);
    (e.eigenvalues, e.eigenvectors)
}

fn mass_element(out: &mut String, ids: &mut Ids, node: usize, set: &str, mass: f64) {
    let e = ids.element();
    let _ = writeln!(out, "*ELEMENT, TYPE=MASS, ELSET={set}\n{e}, {node}");
    let _ = writeln!(out, "*MASS, ELSET={set}\n{}", r(mass));
}

fn node_list(out: &mut String, ids: &[usize]) {
    for chunk in ids.chunks(8) {
        let line: Vec<String> = chunk.iter().map(|i| i.to_string()).collect();
        let _ = writeln!(out, "{}", line.join(", "));
    }
}

fn body(out: &mut String, ids: &mut Ids, deck: &FeDeck) {
    let b = &deck.body;
    let rot = ids.node();
    let cg = deck.position(b.cg_node);
    out.push_str(
        "** --- powertrain: rigid body (REF NODE = CG, ROT NODE translations = rotations)\n",
    );
    let _ = writeln!(
        out,
        "*NODE, NSET=PT_ROT\n{rot}, {}, {}, {}",
        r(cg.x),
        r(cg.y),
        r(cg.z)
    );
    out.push_str("*NSET, NSET=PT_POINTS\n");
    let engine: Vec<usize> = deck.mounts.iter().map(|m| m.engine_node).collect();
    node_list(out, &engine);
    let _ = writeln!(
        out,
        "*RIGID BODY, NSET=PT_POINTS, REF NODE={}, ROT NODE={rot}",
        b.cg_node
    );
    mass_element(out, ids, b.cg_node, "PT_MASS", b.mass);
    let (moments, axes) = principal(&b.inertia);
    out.push_str(
        "** rotary inertia: per principal axis e_k an auxiliary node, x = e_k . theta, mass I_k\n",
    );
    for k in 0..3 {
        let aux = ids.node();
        let e = axes.column(k);
        let _ = writeln!(
            out,
            "** principal moment {} kg*m^2 about ({:.9}, {:.9}, {:.9})",
            r(moments[k]),
            e[0],
            e[1],
            e[2]
        );
        let _ = writeln!(
            out,
            "*NODE, NSET=PT_AUX\n{aux}, {}, {}, {}",
            r(cg.x),
            r(cg.y),
            r(cg.z)
        );
        mass_element(out, ids, aux, &format!("PT_ROT{}", k + 1), moments[k]);
        let terms: Vec<String> = (0..3)
            .filter(|&c| e[c] != 0.0)
            .map(|c| format!("{rot}, {}, {}", c + 1, r(-e[c])))
            .collect();
        let _ = writeln!(
            out,
            "*EQUATION\n{}\n{aux}, 1, 1., {}",
            terms.len() + 1,
            terms.join(", ")
        );
        let _ = writeln!(out, "*BOUNDARY\n{aux}, 2, 3");
    }
}

fn mounts(out: &mut String, ids: &mut Ids, deck: &FeDeck) {
    out.push_str("** --- mounts: SPRING2 per local direction, *ORIENTATION a = u, b = v\n");
    for (i, m) in deck.mounts.iter().enumerate() {
        let (u, v) = (m.axes.column(0), m.axes.column(1));
        let _ = writeln!(out, "** mount {:?}", m.name);
        let _ = writeln!(
            out,
            "*ORIENTATION, NAME=OR_M{}, SYSTEM=RECTANGULAR\n{}, {}, {}, {}, {}, {}",
            i + 1,
            r(u[0]),
            r(u[1]),
            r(u[2]),
            r(v[0]),
            r(v[1]),
            r(v[2])
        );
        for (d, name) in ["U", "V", "W"].iter().enumerate() {
            if m.rates[d] == 0.0 {
                continue;
            }
            let set = format!("M{}_{name}", i + 1);
            let e = ids.element();
            let _ = writeln!(
                out,
                "*ELEMENT, TYPE=SPRING2, ELSET={set}\n{e}, {}, {}",
                m.engine_node, m.frame_node
            );
            let _ = writeln!(
                out,
                "*SPRING, ELSET={set}, ORIENTATION=OR_M{}\n{}, {}\n{}",
                i + 1,
                d + 1,
                d + 1,
                r(m.rates[d])
            );
        }
    }
}

/// `BOX` dimensions `a b t1 t2 t3 t4` of member `m`, or the error for a section `ccx`
/// cannot take.
fn box_section(name: &str, s: &Section) -> Result<[f64; 6], ExportError> {
    match *s {
        Section::RectangularHollow {
            height,
            width,
            wall,
        } => Ok([height, width, wall, wall, wall, wall]),
        Section::Channel { .. } => Err(unsupported(name, "channel")),
        Section::ISection { .. } => Err(unsupported(name, "i_section")),
        Section::Explicit { .. } => Err(unsupported(name, "explicit")),
    }
}

fn unsupported(member: &str, kind: &'static str) -> ExportError {
    ExportError::UnsupportedSection {
        member: member.to_string(),
        kind,
    }
}

fn beams(
    out: &mut String,
    ids: &mut Ids,
    deck: &FeDeck,
    frame: &FeFrame,
) -> Result<(), ExportError> {
    out.push_str("** --- frame: B32R beams (a midside node each), BOX sections (direction 1 = section depth)\n");
    for (mi, m) in frame.members.iter().enumerate() {
        let dims = box_section(&m.name, &m.section)?;
        let elements: Vec<_> = frame.beams.iter().filter(|b| b.member == mi).collect();
        let Some(first) = elements.first() else {
            continue;
        };
        let set = format!("B{}", mi + 1);
        let mat = &m.material;
        let _ = writeln!(out, "** member {:?}", m.name);
        let _ = writeln!(
            out,
            "*MATERIAL, NAME=MAT{}\n*ELASTIC\n{}, {}\n*DENSITY\n{}",
            mi + 1,
            r(mat.youngs_modulus),
            r(mat.poisson_ratio),
            r(mat.density)
        );
        let mids: Vec<usize> = elements.iter().map(|_| ids.node()).collect();
        out.push_str("*NODE, NSET=MIDNODES\n");
        for (b, &n) in elements.iter().zip(&mids) {
            let p = (deck.position(b.nodes[0]) + deck.position(b.nodes[1])) / 2.0;
            let _ = writeln!(out, "{n}, {}, {}, {}", r(p.x), r(p.y), r(p.z));
        }
        let _ = writeln!(out, "*ELEMENT, TYPE=B32R, ELSET={set}");
        for (b, &n) in elements.iter().zip(&mids) {
            let e = ids.element();
            let _ = writeln!(out, "{e}, {}, {n}, {}", b.nodes[0], b.nodes[1]);
        }
        let n1 = first.rotation.row(1);
        let _ = writeln!(
            out,
            "*BEAM SECTION, ELSET={set}, MATERIAL=MAT{}, SECTION=BOX\n{}\n{}, {}, {}",
            mi + 1,
            dims.map(r).join(", "),
            r(n1[0]),
            r(n1[1]),
            r(n1[2])
        );
    }
    Ok(())
}

fn brackets(out: &mut String, ids: &mut Ids, deck: &FeDeck, frame: &FeFrame) {
    let e_max = frame
        .members
        .iter()
        .map(|m| m.material.youngs_modulus)
        .fold(0.0, f64::max);
    out.push_str("** --- mount brackets: stiff massless beams (rigid links)\n");
    let _ = writeln!(
        out,
        "*MATERIAL, NAME=BRACKET\n*ELASTIC\n{}, 0.3\n*DENSITY\n0.",
        r(1e4 * e_max)
    );
    for (i, b) in frame.brackets.iter().enumerate() {
        let d = deck.position(b.dependent) - deck.position(b.node);
        let len = d.norm();
        if len < 1e-9 {
            out.push_str("*EQUATION\n");
            for c in 1..=3 {
                let _ = writeln!(out, "2\n{}, {c}, 1., {}, {c}, -1.", b.dependent, b.node);
            }
            continue;
        }
        let set = format!("BRACKET{}", i + 1);
        let e = ids.element();
        let _ = writeln!(
            out,
            "*ELEMENT, TYPE=B31, ELSET={set}\n{e}, {}, {}",
            b.node, b.dependent
        );
        // Any direction not along the bracket.
        let t = d / len;
        let pick = if t.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let n1 = (pick - t * t.dot(&pick)).normalize();
        let side = (0.2 * len).max(0.02);
        let _ = writeln!(
            out,
            "*BEAM SECTION, ELSET={set}, MATERIAL=BRACKET, SECTION=RECT\n{}, {}\n{}, {}, {}",
            r(side),
            r(side),
            r(n1.x),
            r(n1.y),
            r(n1.z)
        );
    }
}

fn corners(out: &mut String, ids: &mut Ids, frame: &FeFrame) -> Result<(), ExportError> {
    out.push_str(
        "** --- suspension corners: SPRING2 to the unsprung MASS, SPRING1 tyre to ground\n",
    );
    for (i, c) in frame.corners.iter().enumerate() {
        let d = dof_number(c.dof);
        let _ = writeln!(out, "** corner {:?}", c.name);
        let e = ids.element();
        let _ = writeln!(
            out,
            "*ELEMENT, TYPE=SPRING2, ELSET=SUSP{}\n{e}, {}, {}\n*SPRING, ELSET=SUSP{}\n{d}, {d}\n{}",
            i + 1,
            c.node,
            c.unsprung_node,
            i + 1,
            r(c.spring_rate)
        );
        mass_element(
            out,
            ids,
            c.unsprung_node,
            &format!("UNSPRUNG{}", i + 1),
            c.unsprung_mass,
        );
        if c.tyre_rate > 0.0 {
            let e = ids.element();
            let _ = writeln!(
                out,
                "*ELEMENT, TYPE=SPRING1, ELSET=TYRE{}\n{e}, {}\n*SPRING, ELSET=TYRE{}\n{d}\n{}",
                i + 1,
                c.unsprung_node,
                i + 1,
                r(c.tyre_rate)
            );
        }
        let others: Vec<String> = (1..=3)
            .filter(|&k| k != d)
            .map(|k| format!("{}, {k}, {k}", c.unsprung_node))
            .collect();
        let _ = writeln!(out, "*BOUNDARY\n{}", others.join("\n"));
    }
    for (k, p) in frame.point_masses.iter().enumerate() {
        let g = p.node;
        if p.inertia.iter().any(|&j| j != 0.0) {
            return Err(ExportError::Unsupported(format!(
                "a point mass with rotary inertia at node {g} (CalculiX has no rotary-inertia element; the Nastran deck carries it as a CONM2)"
            )));
        }
        if p.offset.iter().any(|&d| d != 0.0) {
            return Err(ExportError::Unsupported(format!(
                "a point mass offset from its node {g} (a CalculiX MASS element sits on its node; the Nastran deck carries the offset in its CONM2)"
            )));
        }
        mass_element(out, ids, g, &format!("POINTMASS{}", k + 1), p.mass);
    }
    for (k, &(g, dof, stiffness, _)) in frame.ground_springs.iter().enumerate() {
        if dof_number(dof) > 3 {
            return Err(ExportError::Unsupported(format!(
                "a rotational ground spring at node {g}"
            )));
        }
        let e = ids.element();
        let _ = writeln!(
            out,
            "*ELEMENT, TYPE=SPRING1, ELSET=GROUND{}\n{e}, {g}\n*SPRING, ELSET=GROUND{}\n{}\n{}",
            k + 1,
            k + 1,
            dof_number(dof),
            r(stiffness)
        );
    }
    let held: Vec<String> = frame
        .held
        .iter()
        .flat_map(|(g, dofs)| dofs.iter().map(move |&d| held_line(*g, d)))
        .collect();
    if !held.is_empty() {
        let _ = writeln!(out, "*BOUNDARY\n{}", held.join("\n"));
    }
    Ok(())
}

/// Frequency of the spectator oscillator of the 6-DOF deck, Hz.
pub const SPECTATOR_HZ: f64 = 1e6;

/// Spectator nodes of the 6-DOF deck (three DOFs each).
pub const SPECTATOR_NODES: usize = 8;

/// ARPACK (`*FREQUENCY` in `ccx` 2.20) needs a Krylov space larger than the modes asked
/// for (ncv = 5 × the modes, at most the DOFs), and the 6-DOF deck has exactly six: decoupled 1 kg
/// nodes on grounded springs at [`SPECTATOR_HZ`] add `3 × SPECTATOR_NODES` DOFs whose
/// modes lie far above and touch nothing else.
fn spectator(out: &mut String, ids: &mut Ids, deck: &FeDeck) {
    let p = deck.position(deck.body.cg_node);
    let k = (2.0 * std::f64::consts::PI * SPECTATOR_HZ).powi(2);
    let _ = writeln!(
        out,
        "** --- spectators: ARPACK needs more DOFs than the six modes asked for; {SPECTATOR_NODES} decoupled 1 kg nodes\n\
         ** on grounded springs at {SPECTATOR_HZ:e} Hz (their modes are far above and touch nothing)"
    );
    for s in 1..=SPECTATOR_NODES {
        let n = ids.node();
        let _ = writeln!(
            out,
            "*NODE, NSET=SPECTATORS\n{n}, {}, {}, {}",
            r(p.x),
            r(p.y),
            r(p.z)
        );
        mass_element(out, ids, n, &format!("SPECTATOR{s}_MASS"), 1.0);
        for c in 1..=3 {
            let e = ids.element();
            let _ = writeln!(
                out,
                "*ELEMENT, TYPE=SPRING1, ELSET=SPECTATOR{s}_{c}\n{e}, {n}\n*SPRING, ELSET=SPECTATOR{s}_{c}\n{c}\n{}",
                r(k)
            );
        }
    }
}

fn held_line(node: usize, d: Dof) -> String {
    let k = dof_number(d);
    format!("{node}, {k}, {k}")
}

/// The `ccx` input of `deck`, asking for the `n_modes` lowest modes.
pub fn write(
    deck: &FeDeck,
    problem: &Problem,
    info: &DeckInfo,
    n_modes: usize,
) -> Result<String, ExportError> {
    let mut out = String::new();
    for l in header_lines(deck, problem, info) {
        let _ = writeln!(out, "** {l}");
    }
    let _ = writeln!(
        out,
        "*HEADING\nmountopt {}",
        problem.name.replace(['\n', '\r'], " ")
    );
    out.push_str("*NODE, NSET=NALL\n");
    for n in &deck.nodes {
        let p = n.position;
        let _ = writeln!(
            out,
            "** {}\n{}, {}, {}, {}",
            n.label,
            n.id,
            r(p.x),
            r(p.y),
            r(p.z)
        );
    }
    let mut ids = Ids {
        element: 0,
        node: deck.nodes.len(),
    };
    body(&mut out, &mut ids, deck);
    mounts(&mut out, &mut ids, deck);
    match &deck.frame {
        Some(frame) => {
            beams(&mut out, &mut ids, deck, frame)?;
            brackets(&mut out, &mut ids, deck, frame);
            corners(&mut out, &mut ids, frame)?;
        }
        None => {
            out.push_str("** --- frame side of every mount grounded\n*BOUNDARY\n");
            for m in &deck.mounts {
                let _ = writeln!(out, "{}, 1, 3", m.frame_node);
            }
            spectator(&mut out, &mut ids, deck);
        }
    }
    let _ = writeln!(
        out,
        "** --- the {n_modes} lowest real eigenvalues\n*STEP\n*FREQUENCY\n{n_modes}\n*END STEP"
    );
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn auxiliary_masses_rebuild_the_tensor_even_off_the_triangle_inequality() {
        // The thesis tensor (integral products 0.15, 0.7, 0.45 kg·m²): principal moments
        // 7.94, 13.04, 40.02 break the triangle inequality.
        let j = Matrix3::new(40.0, -0.15, -0.7, -0.15, 13.0, -0.45, -0.7, -0.45, 8.0);
        let (i, e) = principal(&j);
        let mut back = Matrix3::zeros();
        for k in 0..3 {
            back += e.column(k) * e.column(k).transpose() * i[k];
        }
        assert_relative_eq!(back, j, epsilon = 1e-12);
        let mut s: Vec<f64> = i.iter().copied().collect();
        s.sort_by(f64::total_cmp);
        assert!(s[2] > s[0] + s[1]);
    }

    #[test]
    fn reals_have_a_decimal_point() {
        for x in [0.0, 1.0, -2.5e-7, 1e12] {
            assert!(r(x).contains('.'), "{}", r(x));
            assert_relative_eq!(r(x).parse::<f64>().unwrap(), x, max_relative = 1e-12);
        }
    }
}
