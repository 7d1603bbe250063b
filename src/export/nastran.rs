//! Nastran bulk data (SOL 103, real eigenvalues) of an [`FeDeck`], large-field format
//! (16-character fields: 9 significant digits, so the 6-DOF deck reproduces mountopt's
//! modes to ~1e-9).
//!
//! Cards (MSC/NX/Autodesk Nastran Quick Reference; MYSTRAN reads all of them):
//!
//! - `GRID` per node (basic system = the problem's vehicle axes, m);
//! - `CONM2` at the CG: mass `m` and `I11 I21 I22 I31 I32 I33`, the Nastran inertia
//!   matrix being `[[I11, −I21, −I31], [−I21, I22, −I32], [−I31, −I32, I33]]`, so
//!   `I21 = −J₁₂ = +∫xy dm` (etc.) from the tensor `J`;
//! - `RBE2` from the CG (independent, all six components) to the engine-side mount
//!   grids: `u_p = u + θ × (p − cg)`;
//! - per mount a `CORD2R` from its axes (`A = p`, `B = p + R e3` on the z axis,
//!   `C = p + R e1` in the xz-plane), a `PBUSH` with `K1..K3 = ku, kv, kw` (static rates,
//!   N/m; `K4..K6 = 0`), and a `CBUSH` from the engine-side to the frame-side grid with
//!   that `CID` (the grids coincide, so the element axes are the system's);
//! - 6-DOF deck: the frame-side grids held (`SPC1 123456`); `EIGR` with the Givens
//!   method for all six modes (`ND = 6`, no frequency range or `NE`: MYSTRAN then
//!   extracts all six; a Lanczos `EIGRL` asking for as many roots as the a-set has DOFs
//!   is refused by some solvers, MYSTRAN among them);
//! - complete vehicle: per member a `MAT1` (E, G, ν, ρ) and `PBAR` (`A`, `I1 = Iz`
//!   (bending in the plane of the orientation vector, the section depth), `I2 = Iy`, `J`;
//!   Timoshenko members `K1 = A_sy/A`, `K2 = A_sz/A`, else shear-rigid), per element a
//!   `CBAR` with the orientation vector `e2` (the section's depth direction); `CONM2`
//!   rotary inertia at the frame grids for the beams' torsional mass, which `CBAR`
//!   mass matrices lack (`ρ I_t L / 2 · e1 e1ᵀ` per element end, `I_t = Ip` or `J` as
//!   in mountopt); an `RBE2` per mount bracket (attachment grid → frame-side grid);
//!   per corner a `CELAS2` suspension spring (corner grid → unsprung grid, travel
//!   component), a `CONM2` unsprung mass, a `CELAS2` tyre to a held ground grid (a
//!   grounded `CELAS2` with blank G2 is refused by MYSTRAN); `SPC1` for the held corner
//!   DOFs, the unsprung grids' other components and the ground grids; `PARAM,COUPMASS,1` and
//!   `EIGRL` for the modes up to `vehicle.modes_up_to_hz`.
//!
//! Units: SI (N, m, kg, s), stated in the header.

use super::deck::{dof_number, FeDeck, FeFrame};
use super::{header_lines, DeckInfo};
use crate::model::Problem;
use crate::vehicle::beam::BeamTheory;
use crate::vehicle::frame::Dof;
use nalgebra::{Matrix3, Vector3};
use std::fmt::Write;

/// One bulk-data field.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Field {
    Int(usize),
    Real(f64),
    Text(&'static str),
    Blank,
}

/// A real number in at most 16 characters, 9 significant digits, `E±XX` exponent.
pub fn real16(x: f64) -> String {
    if x == 0.0 {
        return "0.".into();
    }
    let s = format!("{x:.8E}");
    let (mantissa, exp) = s.split_once('E').unwrap_or((&s, "0"));
    let e: i32 = exp.parse().unwrap_or(0);
    let sign = if e < 0 { '-' } else { '+' };
    format!("{mantissa}E{sign}{:02}", e.abs())
}

impl Field {
    fn render(&self) -> String {
        match self {
            Field::Int(i) => i.to_string(),
            Field::Real(x) => real16(*x),
            Field::Text(t) => t.to_string(),
            Field::Blank => String::new(),
        }
    }
}

/// Appends a large-field card: `NAME*` and four 16-character fields per line,
/// continuation lines starting with `*`, an even number of lines (a large-field entry
/// is read in pairs of lines).
fn card(out: &mut String, name: &str, fields: &[Field]) {
    let chunks: Vec<&[Field]> = fields.chunks(4).collect();
    for (i, chunk) in chunks.iter().enumerate() {
        let head = if i == 0 {
            format!("{name}*")
        } else {
            "*".to_string()
        };
        let mut line = format!("{head:<8}");
        for f in chunk.iter() {
            let _ = write!(line, "{:>16}", f.render());
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    if chunks.len() % 2 == 1 {
        out.push_str("*\n");
    }
}

/// A real number in at most 8 characters (for the few small-field values: frequency
/// limits).
fn real8(x: f64) -> String {
    let s = format!("{x:?}");
    if s.len() <= 8 {
        return s;
    }
    let s = format!("{x:.2E}");
    s.replace("E-", "-").replace('E', "+")
}

/// Appends a small-field card (8-character fields, eight per line, continuation lines
/// with a blank first field): for cards of integers and short labels.
fn small(out: &mut String, name: &str, fields: &[Field]) {
    for (i, chunk) in fields.chunks(8).enumerate() {
        let mut line = format!("{:<8}", if i == 0 { name } else { "" });
        for f in chunk {
            let text = match f {
                Field::Real(x) => real8(*x),
                f => f.render(),
            };
            let _ = write!(line, "{text:>8}");
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
}

/// Id counters: elements, properties, coordinate systems, materials.
#[derive(Default)]
struct Ids {
    element: usize,
    property: usize,
    coord: usize,
    material: usize,
}

impl Ids {
    fn element(&mut self) -> usize {
        self.element += 1;
        self.element
    }
    fn property(&mut self) -> usize {
        self.property += 1;
        self.property
    }
    fn coord(&mut self) -> usize {
        self.coord += 1;
        self.coord
    }
    fn material(&mut self) -> usize {
        self.material += 1;
        self.material
    }
}

/// The `CONM2` inertia fields `I11 I21 I22 I31 I32 I33` of a tensor `j` (entries of the
/// inertia matrix; Nastran's off-diagonal fields are their negatives).
pub fn conm2_inertia(j: &Matrix3<f64>) -> [f64; 6] {
    [
        j[(0, 0)],
        -j[(1, 0)],
        j[(1, 1)],
        -j[(2, 0)],
        -j[(2, 1)],
        j[(2, 2)],
    ]
}

/// The three points of a `CORD2R` for a system at `p` with axes `r` (columns):
/// `A = p`, `B = p + r e3`, `C = p + r e1`.
pub fn cord2r_points(p: &Vector3<f64>, r: &Matrix3<f64>) -> [Vector3<f64>; 3] {
    [p, &(p + r.column(2)), &(p + r.column(0))].map(|v| *v)
}

fn conm2(out: &mut String, ids: &mut Ids, grid: usize, mass: f64, j: &Matrix3<f64>) {
    conm2_offset(out, ids, grid, mass, &Vector3::zeros(), j);
}

/// `CONM2` with its centre `x` (m, basic axes) from the grid and `j` about that centre.
fn conm2_offset(
    out: &mut String,
    ids: &mut Ids,
    grid: usize,
    mass: f64,
    x: &Vector3<f64>,
    j: &Matrix3<f64>,
) {
    let i = conm2_inertia(j);
    use Field::*;
    card(
        out,
        "CONM2",
        &[
            Int(ids.element()),
            Int(grid),
            Int(0),
            Real(mass),
            Real(x[0]),
            Real(x[1]),
            Real(x[2]),
            Blank,
            Real(i[0]),
            Real(i[1]),
            Real(i[2]),
            Real(i[3]),
            Real(i[4]),
            Real(i[5]),
        ],
    );
}

fn rbe2(out: &mut String, ids: &mut Ids, independent: usize, dependents: &[usize]) {
    let mut f = vec![
        Field::Int(ids.element()),
        Field::Int(independent),
        Field::Int(123456),
    ];
    f.extend(dependents.iter().map(|&g| Field::Int(g)));
    small(out, "RBE2", &f);
}

/// `SPC1` cards of set 1: one per node and component string.
fn spc1(out: &mut String, node: usize, dofs: &[Dof]) {
    let mut c: Vec<usize> = dofs.iter().map(|&d| dof_number(d)).collect();
    c.sort_unstable();
    c.dedup();
    let comps: String = c.iter().map(|d| d.to_string()).collect();
    let comps: usize = comps.parse().unwrap_or(0);
    small(
        out,
        "SPC1",
        &[Field::Int(1), Field::Int(comps), Field::Int(node)],
    );
}

fn mounts(out: &mut String, ids: &mut Ids, deck: &FeDeck) {
    use Field::*;
    for m in &deck.mounts {
        let _ = writeln!(
            out,
            "$ mount {:?}: ku, kv, kw = {:.6e}, {:.6e}, {:.6e} N/m along its local u, v, w",
            m.name, m.rates.x, m.rates.y, m.rates.z
        );
        let p = deck.position(m.engine_node);
        let [a, b, c] = cord2r_points(&p, &m.axes);
        let cid = ids.coord();
        card(
            out,
            "CORD2R",
            &[
                Int(cid),
                Int(0),
                Real(a.x),
                Real(a.y),
                Real(a.z),
                Real(b.x),
                Real(b.y),
                Real(b.z),
                Real(c.x),
                Real(c.y),
                Real(c.z),
            ],
        );
        let pid = ids.property();
        card(
            out,
            "PBUSH",
            &[
                Int(pid),
                Text("K"),
                Real(m.rates.x),
                Real(m.rates.y),
                Real(m.rates.z),
                Real(0.0),
                Real(0.0),
                Real(0.0),
            ],
        );
        card(
            out,
            "CBUSH",
            &[
                Int(ids.element()),
                Int(pid),
                Int(m.engine_node),
                Int(m.frame_node),
                Blank,
                Blank,
                Blank,
                Int(cid),
            ],
        );
    }
}

/// The beams' torsional rotary inertia lumped at their end grids, `ρ I_t L / 2 · e1 e1ᵀ`
/// per end (kg·m², vehicle axes), by grid id.
fn torsional_lumps(frame: &FeFrame, n_nodes: usize) -> Vec<Matrix3<f64>> {
    let mut j = vec![Matrix3::zeros(); n_nodes + 1];
    for b in &frame.beams {
        let e1 = b.rotation.row(0).transpose();
        let it = frame.members[b.member].torsional_inertia_per_length() * b.length / 2.0;
        for &n in &b.nodes {
            j[n] += e1 * e1.transpose() * it;
        }
    }
    j
}

/// The suspension corners: spring, unsprung mass, tyre to its ground grid.
fn corner_cards(out: &mut String, ids: &mut Ids, frame: &FeFrame) {
    use Field::*;
    out.push_str("$ --- suspension corners: spring to the unsprung mass, tyre to ground\n");
    for c in &frame.corners {
        let d = dof_number(c.dof);
        let _ = writeln!(out, "$ corner {:?}", c.name);
        card(
            out,
            "CELAS2",
            &[
                Int(ids.element()),
                Real(c.spring_rate),
                Int(c.node),
                Int(d),
                Int(c.unsprung_node),
                Int(d),
            ],
        );
        conm2(
            out,
            ids,
            c.unsprung_node,
            c.unsprung_mass,
            &Matrix3::zeros(),
        );
        if c.tyre_rate > 0.0 {
            card(
                out,
                "CELAS2",
                &[
                    Int(ids.element()),
                    Real(c.tyre_rate),
                    Int(c.unsprung_node),
                    Int(d),
                    Int(c.ground_node),
                    Int(d),
                ],
            );
        }
    }
}

fn frame_cards(out: &mut String, ids: &mut Ids, deck: &FeDeck, frame: &FeFrame) {
    use Field::*;
    out.push_str("$ --- frame: one MAT1 + PBAR per member, one CBAR per element (orientation vector = section depth)\n");
    let mut pids = Vec::new();
    for m in &frame.members {
        let mid = ids.material();
        let mat = &m.material;
        card(
            out,
            "MAT1",
            &[
                Int(mid),
                Real(mat.youngs_modulus),
                Real(mat.shear_modulus()),
                Real(mat.poisson_ratio),
                Real(mat.density),
            ],
        );
        let pid = ids.property();
        let p = &m.properties;
        let mut f = vec![
            Int(pid),
            Int(mid),
            Real(p.area),
            Real(p.iz),
            Real(p.iy),
            Real(p.j),
        ];
        if m.theory == BeamTheory::Timoshenko {
            f.extend([Blank, Blank]);
            f.extend([Blank; 8]);
            f.extend([Real(p.shear_area_y / p.area), Real(p.shear_area_z / p.area)]);
        }
        let _ = writeln!(out, "$ member {:?}", m.name);
        card(out, "PBAR", &f);
        pids.push(pid);
    }
    for b in &frame.beams {
        let v = b.rotation.row(1);
        card(
            out,
            "CBAR",
            &[
                Int(ids.element()),
                Int(pids[b.member]),
                Int(b.nodes[0]),
                Int(b.nodes[1]),
                Real(v[0]),
                Real(v[1]),
                Real(v[2]),
            ],
        );
    }
    out.push_str("$ torsional rotary inertia of the beams (rho*It*L/2 about each element axis per end; CBAR mass matrices carry none)\n");
    for (g, j) in torsional_lumps(frame, deck.nodes.len()).iter().enumerate() {
        if j.norm() > 0.0 {
            conm2(out, ids, g, 0.0, j);
        }
    }
    for p in &frame.point_masses {
        conm2_offset(out, ids, p.node, p.mass, &p.offset, &p.inertia);
    }
    for &(g, d, k, ground) in &frame.ground_springs {
        let c = dof_number(d);
        card(
            out,
            "CELAS2",
            &[
                Int(ids.element()),
                Real(k),
                Int(g),
                Int(c),
                Int(ground),
                Int(c),
            ],
        );
    }
    out.push_str(
        "$ --- mount brackets: rigid from the attachment grid to the mount's frame-side grid\n",
    );
    for b in &frame.brackets {
        rbe2(out, ids, b.node, &[b.dependent]);
    }
    corner_cards(out, ids, frame);
    for (g, dofs) in &frame.held {
        spc1(out, *g, dofs);
    }
    for c in &frame.corners {
        let others: Vec<Dof> = Dof::ALL.iter().copied().filter(|&d| d != c.dof).collect();
        spc1(out, c.unsprung_node, &others);
    }
    for g in frame.ground_nodes() {
        spc1(out, g, &Dof::ALL);
    }
}

/// The bulk-data deck of `deck` (the problem `problem` gives names and axes).
pub fn write(
    deck: &FeDeck,
    problem: &Problem,
    info: &DeckInfo,
    modes_up_to_hz: Option<f64>,
) -> String {
    let mut out = String::new();
    for l in header_lines(deck, problem, info) {
        let _ = writeln!(out, "$ {l}");
    }
    out.push_str("$ CONM2 I21, I31, I32 = +integral(xy dm) etc. (Nastran's inertia matrix has -I21 off the diagonal)\n");
    out.push_str("SOL 103\nCEND\n");
    let _ = writeln!(
        out,
        "TITLE = mountopt {}",
        problem.name.replace(['\n', '\r'], " ")
    );
    out.push_str("ECHO = NONE\nSPC = 1\nMETHOD = 1\nDISPLACEMENT = ALL\nBEGIN BULK\n");
    let mut ids = Ids::default();
    if deck.frame.is_some() {
        out.push_str("PARAM,COUPMASS,1\n");
    }
    out.push_str("$ --- grids (basic system = vehicle axes, m)\n");
    for n in &deck.nodes {
        let _ = writeln!(out, "$ {} {}", n.id, n.label);
        use Field::*;
        card(
            &mut out,
            "GRID",
            &[
                Int(n.id),
                Int(0),
                Real(n.position.x),
                Real(n.position.y),
                Real(n.position.z),
            ],
        );
    }
    out.push_str(
        "$ --- powertrain: mass and inertia about the CG, rigid to the engine-side mount grids\n",
    );
    let b = &deck.body;
    conm2(&mut out, &mut ids, b.cg_node, b.mass, &b.inertia);
    let engine: Vec<usize> = deck.mounts.iter().map(|m| m.engine_node).collect();
    rbe2(&mut out, &mut ids, b.cg_node, &engine);
    out.push_str(
        "$ --- mounts: CORD2R from the mount's axes (A = p, B = p + w, C = p + u), PBUSH, CBUSH\n",
    );
    mounts(&mut out, &mut ids, deck);
    use Field::*;
    match (&deck.frame, modes_up_to_hz) {
        (Some(frame), limit) => {
            frame_cards(&mut out, &mut ids, deck, frame);
            let _ = writeln!(
                out,
                "$ --- real eigenvalues up to {:.6} Hz (Lanczos)",
                limit.unwrap_or(100.0)
            );
            small(
                &mut out,
                "EIGRL",
                &[Int(1), Blank, Real(limit.unwrap_or(100.0)), Int(200)],
            );
        }
        (None, _) => {
            out.push_str("$ --- frame side of every mount grounded\n");
            for m in &deck.mounts {
                spc1(&mut out, m.frame_node, &Dof::ALL);
            }
            out.push_str("$ --- all six real eigenvalues (Givens)\n");
            small(
                &mut out,
                "EIGR",
                &[
                    Int(1),
                    Text("GIV"),
                    Blank,
                    Blank,
                    Blank,
                    Int(6),
                    Blank,
                    Blank,
                    Text("MASS"),
                ],
            );
        }
    }
    out.push_str("ENDDATA\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::EulerSequence;
    use approx::assert_relative_eq;

    #[test]
    fn real16_fits_and_round_trips() {
        for x in [1.5e5, -4.5e-1, 7.0e-100, -1.23456789012e300, 150.0, 1e-3] {
            let s = real16(x);
            assert!(s.len() <= 16, "{s}");
            assert!(s.contains('.'), "{s}");
            let back: f64 = s.parse().unwrap();
            assert_relative_eq!(back, x, max_relative = 1e-8);
        }
        assert_eq!(real16(0.0), "0.");
        assert_eq!(real16(150.0), "1.50000000E+02");
    }

    #[test]
    fn conm2_fields_are_plus_integral_products() {
        // Integral-convention products Ixy = 1.5, Ixz = 0.7, Iyz = 0.45: J has −Ixy …
        let j = Matrix3::new(40.0, -1.5, -0.7, -1.5, 13.0, -0.45, -0.7, -0.45, 8.0);
        assert_eq!(conm2_inertia(&j), [40.0, 1.5, 13.0, 0.7, 0.45, 8.0]);
    }

    #[test]
    fn cord2r_points_give_back_the_axes() {
        let r = EulerSequence::EulerZxz.matrix([0.3, 1.2, -0.7]);
        let p = Vector3::new(0.1, -0.2, 0.3);
        let [a, b, c] = cord2r_points(&p, &r);
        // Nastran: z = (B − A)/|B − A|, y = z × (C − A) normalised, x = y × z.
        let z = (b - a).normalize();
        let y = z.cross(&(c - a)).normalize();
        let x = y.cross(&z);
        assert_relative_eq!(x, r.column(0).into_owned(), epsilon = 1e-14);
        assert_relative_eq!(y, r.column(1).into_owned(), epsilon = 1e-14);
        assert_relative_eq!(z, r.column(2).into_owned(), epsilon = 1e-14);
    }

    #[test]
    fn large_field_lines_are_at_most_72_columns() {
        let mut s = String::new();
        card(
            &mut s,
            "CONM2",
            &[
                Field::Int(1),
                Field::Int(2),
                Field::Int(0),
                Field::Real(-1.23456789e-100),
            ],
        );
        assert_eq!(s.lines().count(), 2);
        assert!(s.lines().all(|l| l.len() <= 72));
        assert!(s.starts_with("CONM2*  "));
    }
}
