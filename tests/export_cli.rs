//! `mountopt export` end to end, without external solvers: the decks are read back here
//! (a small large-field bulk-data reader and a CalculiX keyword reader) and their
//! numbers re-assembled into `K` and `M` by the textbook relations, independently of
//! `src/export`: `K = Σ Bᵀ A diag(K1, K2, K3) Aᵀ B` with `A` the axes of the `CORD2R`
//! (Nastran's construction from its points A, B, C) and `B = [I | −[r]×]` of the `CBUSH`
//! grid tied by the `RBE2` to the CG; `M = blockdiag(m I, J)` with `J` from the `CONM2`
//! fields (`I21 = −J₁₂`). They must equal `Problem::stiffness_matrix()` and
//! `mass_matrix()`. Also: card counts, the vehicle deck's mass balance, and bad input
//! (exit 2, nothing written). The solvers themselves run in `scripts/validate/fe_decks.sh`.

mod common;

use common::{mountopt, replace_once, write, THESIS};
use nalgebra::{Matrix3, Matrix6, Vector3};
use std::collections::HashMap;
use std::path::Path;

/// A bulk-data card: name and fields 2.. (strings, trimmed).
#[derive(Debug, Clone)]
struct Card {
    name: String,
    fields: Vec<String>,
}

impl Card {
    fn int(&self, i: usize) -> usize {
        self.fields[i]
            .parse()
            .unwrap_or_else(|_| panic!("{self:?} field {i}"))
    }
    fn real(&self, i: usize) -> f64 {
        let f = self.fields.get(i).map(String::as_str).unwrap_or("");
        if f.is_empty() {
            return 0.0;
        }
        f.parse().unwrap_or_else(|_| panic!("{self:?} field {i}"))
    }
}

/// Reads the bulk data after `BEGIN BULK`: large-field (`NAME*`, 16-column fields,
/// `*` continuations) and small-field (8 columns, blank-first-field continuations), each
/// physical line padded to its full field count (4 or 8), so field positions are those
/// of the Quick Reference (field 2 is `fields[0]`).
fn read_bdf_padded(text: &str) -> Vec<Card> {
    let bulk = text.split("BEGIN BULK\n").nth(1).expect("BEGIN BULK");
    let mut cards: Vec<Card> = Vec::new();
    for line in bulk.lines() {
        if line.starts_with('$') || line.starts_with("ENDDATA") || line.starts_with("PARAM") {
            continue;
        }
        let head = &line[..line.len().min(8)];
        let large = head.trim_end().ends_with('*');
        let (width, per_line) = if large { (16, 4) } else { (8, 8) };
        let body = if line.len() > 8 { &line[8..] } else { "" };
        let mut fields: Vec<String> = body
            .as_bytes()
            .chunks(width)
            .map(|c| String::from_utf8_lossy(c).trim().to_string())
            .collect();
        fields.resize(per_line, String::new());
        let name = head.trim().trim_end_matches('*');
        if name.is_empty() {
            cards
                .last_mut()
                .expect("continuation")
                .fields
                .extend(fields);
        } else {
            cards.push(Card {
                name: name.to_string(),
                fields,
            });
        }
    }
    cards
}

fn count(cards: &[Card], name: &str) -> usize {
    cards.iter().filter(|c| c.name == name).count()
}

fn skew(r: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0)
}

/// `K` and `M` about the CG re-assembled from a 6-DOF Nastran deck.
fn nastran_k_m(text: &str) -> (Matrix6<f64>, Matrix6<f64>, Vec<Matrix3<f64>>) {
    let cards = read_bdf_padded(text);
    let grids: HashMap<usize, Vector3<f64>> = cards
        .iter()
        .filter(|c| c.name == "GRID")
        .map(|c| (c.int(0), Vector3::new(c.real(2), c.real(3), c.real(4))))
        .collect();
    let conm2 = cards.iter().find(|c| c.name == "CONM2").unwrap();
    let cg_grid = conm2.int(1);
    let cg = grids[&cg_grid];
    let [i11, i21, i22, i31, i32, i33] = std::array::from_fn(|k| conm2.real(8 + k));
    let j = Matrix3::new(i11, -i21, -i31, -i21, i22, -i32, -i31, -i32, i33);
    let mut m = Matrix6::zeros();
    for k in 0..3 {
        m[(k, k)] = conm2.real(3);
    }
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&j);
    let rbe2 = cards.iter().find(|c| c.name == "RBE2").unwrap();
    assert_eq!(rbe2.int(1), cg_grid);
    assert_eq!(rbe2.int(2), 123456);
    let dependents: Vec<usize> = rbe2.fields[3..]
        .iter()
        .filter(|f| !f.is_empty())
        .map(|f| f.parse().unwrap())
        .collect();
    let coords: HashMap<usize, Matrix3<f64>> = cards
        .iter()
        .filter(|c| c.name == "CORD2R")
        .map(|c| {
            let p = |i: usize| Vector3::new(c.real(i), c.real(i + 1), c.real(i + 2));
            let (a, b, cc) = (p(2), p(5), p(8));
            let z = (b - a).normalize();
            let y = z.cross(&(cc - a)).normalize();
            let x = y.cross(&z);
            (c.int(0), Matrix3::from_columns(&[x, y, z]))
        })
        .collect();
    let pbush: HashMap<usize, Vector3<f64>> = cards
        .iter()
        .filter(|c| c.name == "PBUSH")
        .map(|c| {
            assert_eq!(c.fields[1], "K");
            (c.int(0), Vector3::new(c.real(2), c.real(3), c.real(4)))
        })
        .collect();
    let mut k = Matrix6::zeros();
    let mut axes = Vec::new();
    for c in cards.iter().filter(|c| c.name == "CBUSH") {
        let (pid, ga, cid) = (c.int(1), c.int(2), c.int(7));
        assert!(
            dependents.contains(&ga),
            "CBUSH GA {ga} is rigid with the CG"
        );
        let a = coords[&cid];
        let kg = a * Matrix3::from_diagonal(&pbush[&pid]) * a.transpose();
        let mut b = nalgebra::Matrix3x6::zeros();
        b.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        b.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-skew(&(grids[&ga] - cg))));
        k += b.transpose() * kg * b;
        axes.push(a);
    }
    (k, m, axes)
}

fn export(file: &Path, format: &str, vehicle: bool, out: &Path) -> common::Output {
    let mut args = vec![
        "export".to_string(),
        file.display().to_string(),
        "--format".into(),
        format.into(),
        "--out".into(),
        out.display().to_string(),
    ];
    if vehicle {
        args.push("--vehicle".into());
    }
    mountopt(&args, None)
}

fn assert_matrix_close(a: &Matrix6<f64>, b: &Matrix6<f64>, rel: f64, what: &str) {
    let scale = b.abs().max();
    for i in 0..6 {
        for j in 0..6 {
            // Each block relative to its own magnitude (translational, coupling, rotational):
            // the deck carries 9 significant digits, the coupling block sums with cancellation.
            let bi = (i / 3, j / 3);
            let block = b
                .view((3 * bi.0, 3 * bi.1), (3, 3))
                .abs()
                .max()
                .max(1e-12 * scale);
            assert!(
                (a[(i, j)] - b[(i, j)]).abs() <= rel * block,
                "{what}[{i},{j}]: deck {} vs mountopt {}",
                a[(i, j)],
                b[(i, j)]
            );
        }
    }
}

/// The thesis with general mount orientations (no symmetry to hide a transposed axis) and
/// products of inertia given in the tensor convention.
fn rotated_problem() -> String {
    let t = replace_once(
        THESIS,
        "orientation = { euler_zxz = [0, -20, 0] }",
        "orientation = { euler_zyx = [30, -20, 50] }",
    );
    let t = replace_once(
        &t,
        "orientation = { euler_zxz = [0, 0, 0] }",
        "orientation = { euler_xyz = [-15, 40, 25] }",
    );
    let t = replace_once(
        &t,
        "inertia = { xx = 4.0e7, yy = 1.3e7, zz = 8.0e6, xy = 1.5e5, xz = 7.0e5, yz = 4.5e5 }",
        "inertia = { xx = 2.0e7, yy = 1.3e7, zz = 1.6e7, xy = 2.5e6, xz = -1.1e6, yz = 0.8e6 }",
    );
    replace_once(
        &t,
        "products_of_inertia = \"integral\"",
        "products_of_inertia = \"tensor\"",
    )
}

#[test]
fn nastran_6dof_deck_reassembles_k_and_m_of_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in [
        ("thesis.toml", THESIS.to_string()),
        ("rotated.toml", rotated_problem()),
    ] {
        let file = write(dir.path(), name, &text);
        let out = dir.path().join(format!("out-{name}"));
        let r = export(&file, "nastran", false, &out);
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        let deck = std::fs::read_to_string(out.join("powertrain.bdf")).unwrap();
        let cards = read_bdf_padded(&deck);
        for (card, n) in [
            ("GRID", 9),
            ("CONM2", 1),
            ("RBE2", 1),
            ("CORD2R", 4),
            ("PBUSH", 4),
            ("CBUSH", 4),
            ("SPC1", 4),
            ("EIGR", 1),
        ] {
            assert_eq!(count(&cards, card), n, "{name}: {card}");
        }
        assert!(deck.contains("$ units: SI (N, m, kg, s)"));
        assert!(deck.contains(&format!("$ source: {}", file.display())));
        let problem = mountopt::problem::load(&file).unwrap();
        let (k, m, axes) = nastran_k_m(&deck);
        assert_matrix_close(&k, &problem.stiffness_matrix(), 1e-7, "K");
        assert_matrix_close(&m, &problem.mass_matrix(), 1e-7, "M");
        // Each CORD2R reproduces its mount's axes.
        for (a, mt) in axes.iter().zip(&problem.layout.mounts) {
            assert!(
                (a - mt.axes).abs().max() < 1e-8,
                "{name} {}: {a} vs {}",
                mt.name,
                mt.axes
            );
        }
    }
}

#[test]
fn conm2_products_follow_the_integral_convention() {
    // The thesis gives Ixy = 1.5e5 kg*mm^2 = 0.15 kg*m^2 (integral): CONM2's I21 is +0.15,
    // the tensor's entry −0.15.
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "thesis.toml", THESIS);
    let out = dir.path().join("out");
    assert_eq!(export(&file, "nastran", false, &out).code, Some(0));
    let cards = read_bdf_padded(&std::fs::read_to_string(out.join("powertrain.bdf")).unwrap());
    let c = cards.iter().find(|c| c.name == "CONM2").unwrap();
    let want = [40.0, 0.15, 13.0, 0.7, 0.45, 8.0];
    for (k, w) in want.iter().enumerate() {
        assert!(
            (c.real(8 + k) - w).abs() < 1e-9 * w,
            "field {k}: {}",
            c.real(8 + k)
        );
    }
}

/// `*KEYWORD, A=B` blocks of a CalculiX deck: (keyword line, data lines).
fn read_inp(text: &str) -> Vec<(String, Vec<Vec<String>>)> {
    let mut out: Vec<(String, Vec<Vec<String>>)> = Vec::new();
    for line in text.lines() {
        if line.starts_with("**") {
            continue;
        }
        if line.starts_with('*') {
            out.push((line.to_string(), vec![]));
        } else if let Some(last) = out.last_mut() {
            last.1
                .push(line.split(',').map(|s| s.trim().to_string()).collect());
        }
    }
    out
}

fn param<'a>(kw: &'a str, key: &str) -> Option<&'a str> {
    kw.split(',')
        .map(str::trim)
        .find_map(|p| p.strip_prefix(&format!("{key}=")))
}

#[test]
fn calculix_6dof_deck_reassembles_k_and_m_of_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "rotated.toml", &rotated_problem());
    let out = dir.path().join("out");
    let r = export(&file, "calculix", false, &out);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let blocks = read_inp(&std::fs::read_to_string(out.join("powertrain.inp")).unwrap());
    let num = |s: &str| s.parse::<f64>().unwrap();
    let mut nodes: HashMap<usize, Vector3<f64>> = HashMap::new();
    let mut elements: HashMap<String, Vec<Vec<usize>>> = HashMap::new();
    let mut orient: HashMap<String, Matrix3<f64>> = HashMap::new();
    let mut masses: HashMap<String, f64> = HashMap::new();
    let mut springs: Vec<(String, usize, f64, Option<String>)> = vec![];
    let mut equations: Vec<Vec<String>> = vec![];
    let mut rigid = None;
    for (kw, data) in &blocks {
        let name = kw.split(',').next().unwrap().to_uppercase();
        match name.as_str() {
            "*NODE" => {
                for d in data {
                    nodes.insert(
                        d[0].parse().unwrap(),
                        Vector3::new(num(&d[1]), num(&d[2]), num(&d[3])),
                    );
                }
            }
            "*ELEMENT" => {
                let set = param(kw, "ELSET").unwrap().to_string();
                let e = elements.entry(set).or_default();
                for d in data {
                    e.push(d.iter().map(|x| x.parse().unwrap()).collect());
                }
            }
            "*ORIENTATION" => {
                let v: Vec<f64> = data[0].iter().map(|x| num(x)).collect();
                let a = Vector3::new(v[0], v[1], v[2]);
                let b = Vector3::new(v[3], v[4], v[5]);
                orient.insert(
                    param(kw, "NAME").unwrap().to_string(),
                    Matrix3::from_columns(&[a, b, a.cross(&b)]),
                );
            }
            "*MASS" => {
                masses.insert(param(kw, "ELSET").unwrap().to_string(), num(&data[0][0]));
            }
            "*SPRING" => {
                let dof: usize = data[0][0].parse().unwrap();
                assert_eq!(data[0].len(), 1.max(data[0].len()));
                springs.push((
                    param(kw, "ELSET").unwrap().to_string(),
                    dof,
                    num(&data[1][0]),
                    param(kw, "ORIENTATION").map(String::from),
                ));
            }
            "*EQUATION" => equations.extend(data.iter().skip(1).step_by(2).cloned()),
            "*RIGID BODY" => {
                rigid = Some((
                    param(kw, "REF NODE").unwrap().parse::<usize>().unwrap(),
                    param(kw, "ROT NODE").unwrap().parse::<usize>().unwrap(),
                ));
            }
            _ => {}
        }
    }
    let (ref_node, rot_node) = rigid.expect("*RIGID BODY");
    let problem = mountopt::problem::load(&file).unwrap();
    let cg = nodes[&ref_node];
    // M: the CG's MASS, and per auxiliary node I_k c cᵀ with c the ROT NODE coefficients.
    let mut m = Matrix6::zeros();
    for k in 0..3 {
        m[(k, k)] = masses["PT_MASS"];
    }
    for eq in &equations {
        let aux: usize = eq[0].parse().unwrap();
        let set = elements
            .iter()
            .find(|(s, e)| s.starts_with("PT_ROT") && e[0][1] == aux)
            .unwrap()
            .0;
        let mut c = Vector3::zeros();
        for t in eq[3..].chunks(3) {
            assert_eq!(t[0].parse::<usize>().unwrap(), rot_node);
            c[t[1].parse::<usize>().unwrap() - 1] = -num(&t[2]) / num(&eq[2]);
        }
        let j = c * c.transpose() * masses[set];
        let mut v = m.fixed_view_mut::<3, 3>(3, 3);
        v += j;
    }
    // K: per SPRING2 of a mount, k a aᵀ along its orientation's axis `dof`.
    let mut k = Matrix6::zeros();
    for (set, dof, rate, or) in &springs {
        if !set.starts_with('M') {
            continue;
        }
        let e = &elements[set][0];
        let axis = orient[or.as_ref().unwrap()].column(dof - 1).into_owned();
        let r = nodes[&e[1]] - cg;
        let mut b = nalgebra::Matrix3x6::zeros();
        b.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        b.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(&r)));
        k += b.transpose() * (axis * axis.transpose() * *rate) * b;
    }
    assert_matrix_close(&k, &problem.stiffness_matrix(), 1e-10, "K");
    assert_matrix_close(&m, &problem.mass_matrix(), 1e-10, "M");
}

/// The `--vehicle` deck of `problems/vehicle.toml` in `format`, the loaded problem and
/// its stage-4 frame mesh.
fn vehicle_deck(
    format: &str,
    name: &str,
) -> (
    String,
    mountopt::problem::LoadedProblem,
    mountopt::vehicle::frame::FrameModel,
) {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/vehicle.toml");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let r = export(&file, format, true, &out);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let text = std::fs::read_to_string(out.join(name)).unwrap();
    let problem = mountopt::problem::load(&file).unwrap();
    let v = problem.vehicle.as_ref().unwrap();
    let model = mountopt::vehicle::coupled::stage_frame(v, 4, v.variant)
        .unwrap()
        .build()
        .unwrap();
    (text, problem, model)
}

#[test]
fn vehicle_nastran_deck_structure_and_mass_balance() {
    let (text, problem, model) = vehicle_deck("nastran", "vehicle.bdf");
    let cards = read_bdf_padded(&text);
    let v = problem.vehicle.as_ref().unwrap();
    assert_eq!(count(&cards, "CBAR"), model.elements.len());
    assert_eq!(count(&cards, "PBAR"), model.member_names().len());
    assert_eq!(count(&cards, "MAT1"), model.member_names().len());
    assert_eq!(count(&cards, "RBE2"), 1 + problem.layout.mounts.len());
    assert_eq!(count(&cards, "CBUSH"), problem.layout.mounts.len());
    assert_eq!(count(&cards, "CELAS2"), 2 * v.corners.len());
    assert_eq!(count(&cards, "EIGRL"), 1);
    // Each mount's CBUSH ends on a grid that an RBE2 ties to its attachment node's grid.
    let grid_at = |c: &Card| Vector3::new(c.real(2), c.real(3), c.real(4));
    let grid_of: HashMap<usize, Vector3<f64>> = cards
        .iter()
        .filter(|c| c.name == "GRID")
        .map(|c| (c.int(0), grid_at(c)))
        .collect();
    let brackets: HashMap<usize, usize> = cards
        .iter()
        .filter(|c| c.name == "RBE2" && c.fields[3..].iter().filter(|f| !f.is_empty()).count() == 1)
        .map(|c| (c.int(3), c.int(1)))
        .collect();
    let bushes: Vec<&Card> = cards.iter().filter(|c| c.name == "CBUSH").collect();
    for ((bush, mount), node) in bushes
        .iter()
        .zip(&problem.layout.mounts)
        .zip(&v.attachments)
    {
        let gb = bush.int(3);
        assert!(
            (grid_of[&gb] - mount.position).norm() < 1e-9,
            "{}",
            mount.name
        );
        let x = model.node_position(node).unwrap();
        assert!(
            (grid_of[&brackets[&gb]] - x).norm() < 1e-9,
            "{} bracket",
            mount.name
        );
    }
    // Mass balance: CONM2 masses + Σ ρ A L over the CBARs = powertrain + frame + unsprung.
    let grids: HashMap<usize, Vector3<f64>> = cards
        .iter()
        .filter(|c| c.name == "GRID")
        .map(|c| (c.int(0), Vector3::new(c.real(2), c.real(3), c.real(4))))
        .collect();
    let rho: HashMap<usize, f64> = cards
        .iter()
        .filter(|c| c.name == "MAT1")
        .map(|c| (c.int(0), c.real(4)))
        .collect();
    let pbar: HashMap<usize, f64> = cards
        .iter()
        .filter(|c| c.name == "PBAR")
        .map(|c| (c.int(0), rho[&c.int(1)] * c.real(2)))
        .collect();
    let beams: f64 = cards
        .iter()
        .filter(|c| c.name == "CBAR")
        .map(|c| pbar[&c.int(1)] * (grids[&c.int(3)] - grids[&c.int(2)]).norm())
        .sum();
    let points: f64 = cards
        .iter()
        .filter(|c| c.name == "CONM2")
        .map(|c| c.real(3))
        .sum();
    let unsprung: f64 = v.corners.iter().map(|c| c.unsprung_mass).sum();
    let want = problem.powertrain.mass + model.structural_mass() + unsprung;
    assert!(
        ((beams + points) - want).abs() < 1e-7 * want,
        "{} vs {want}",
        beams + points
    );
}

#[test]
fn vehicle_calculix_deck_has_one_beam_per_element() {
    let (text, _, model) = vehicle_deck("calculix", "vehicle.inp");
    let blocks = read_inp(&text);
    let b32: usize = blocks
        .iter()
        .filter(|(k, _)| k.contains("TYPE=B32R"))
        .map(|(_, d)| d.len())
        .sum();
    assert_eq!(b32, model.elements.len());
    let sections = blocks
        .iter()
        .filter(|(k, _)| k.contains("SECTION=BOX"))
        .count();
    assert_eq!(sections, model.member_names().len());
    assert_eq!(
        blocks
            .iter()
            .filter(|(k, _)| k.starts_with("*FREQUENCY"))
            .count(),
        1
    );
}

#[test]
fn bad_input_is_exit_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let thesis = write(dir.path(), "thesis.toml", THESIS);
    let channel = write(
        dir.path(),
        "channel.toml",
        &replace_once(
            &std::fs::read_to_string(
                Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/vehicle.toml"),
            )
            .unwrap(),
            "kind = \"rectangular_hollow\"\nheight = 100\nwidth = 50\nwall = 4",
            "kind = \"channel\"\nheight = 100\nwidth = 50\nweb = 4\nflange = 4",
        ),
    );
    let broken = write(
        dir.path(),
        "broken.toml",
        &replace_once(THESIS, "mass = 150", "mass = -150"),
    );
    let cases: Vec<(&Path, &str, bool, &str)> = vec![
        (
            &thesis,
            "abaqus",
            false,
            "--format `abaqus`: expected `nastran` or `calculix`",
        ),
        (&thesis, "nastran", true, "no [vehicle] section"),
        (
            &channel,
            "calculix",
            true,
            "a channel section cannot be written as a CalculiX beam section",
        ),
        (&broken, "nastran", false, "powertrain.mass"),
        (
            Path::new("/nonexistent/problem.toml"),
            "nastran",
            false,
            "problem.toml",
        ),
    ];
    for (file, format, vehicle, msg) in cases {
        let out = dir.path().join(format!(
            "out-{format}-{vehicle}-{}",
            file.file_stem().unwrap().to_string_lossy()
        ));
        let r = export(file, format, vehicle, &out);
        assert_eq!(r.code, Some(2), "{format} {vehicle}: {}", r.stderr);
        assert!(r.stderr.contains(msg), "expected {msg:?} in: {}", r.stderr);
        assert!(!out.exists(), "{} written", out.display());
    }
    // The channel frame is fine for Nastran.
    let out = dir.path().join("channel-nastran");
    assert_eq!(export(&channel, "nastran", true, &out).code, Some(0));
    assert!(out.join("vehicle.bdf").exists());
}
