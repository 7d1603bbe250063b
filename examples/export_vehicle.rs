//! Exports the complete vehicle of `problems/vehicle.toml` (stage 4: powertrain, mounts,
//! frame, suspension, unsprung masses, tyres; flexible frame) as JSON with this crate's
//! frequencies, for the independent OpenSees check `scripts/validate/opensees_vehicle.py`.
//!
//! Like is compared with like: OpenSees' node mass takes only a diagonal rotary inertia
//! and its `elasticBeamColumn -cMass` uses the torsional mass ρ·J, so the exported
//! reference run (`rust_hz`) zeroes the powertrain's products of inertia and uses
//! `TorsionalMass::TorsionConstant`; the shipped model's frequencies are exported too
//! (`rust_hz_as_shipped`, for information).
//!
//! Usage: `cargo run --release --example export_vehicle -- [OUT.json]` (stdout if omitted).

use mountopt::problem::raw_vehicle::FrameVariant;
use mountopt::vehicle::beam::TorsionalMass;
use mountopt::vehicle::coupled::{run_stage, stage_frame};
use mountopt::vehicle::eigen::lambda_to_hz;
use mountopt::vehicle::spec::VehicleModel;
use serde_json::json;
use std::path::Path;

const MODES: usize = 40;

fn main() -> anyhow::Result<()> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/vehicle.toml");
    let shipped = mountopt::problem::load(&path)?;
    let v0 = shipped
        .vehicle
        .clone()
        .ok_or_else(|| anyhow::anyhow!("{} has no [vehicle] section", path.display()))?;
    let hz = |p: &mountopt::model::Problem, v: &VehicleModel| -> anyhow::Result<Vec<f64>> {
        let r = run_stage(p, v, 4, FrameVariant::Flexible)?;
        Ok(r.modes
            .eigenvalues
            .iter()
            .take(MODES)
            .map(|&l| lambda_to_hz(l))
            .collect())
    };
    let as_shipped = hz(&shipped, &v0)?;
    let mut p = shipped.clone();
    for i in 0..3 {
        for j in 0..3 {
            if i != j {
                p.powertrain.inertia[(i, j)] = 0.0;
            }
        }
    }
    let mut v = v0.clone();
    for m in &mut v.frame.members {
        m.torsional_mass = TorsionalMass::TorsionConstant;
    }
    let reference = hz(&p, &v)?;
    let frame = stage_frame(&v, 4, FrameVariant::Flexible)?.build()?;
    let mounts: Vec<_> = p
        .layout
        .mounts
        .iter()
        .zip(&v.attachments)
        .map(|(m, node)| -> anyhow::Result<_> {
            let a = m.axes;
            Ok(json!({
                "name": m.name,
                "position": [m.position.x, m.position.y, m.position.z],
                "rates": [m.rate.static_rate(0), m.rate.static_rate(1), m.rate.static_rate(2)],
                "u": [a[(0, 0)], a[(1, 0)], a[(2, 0)]],
                "v": [a[(0, 1)], a[(1, 1)], a[(2, 1)]],
                "node": frame.node(node)?,
            }))
        })
        .collect::<anyhow::Result<_>>()?;
    let j = p.powertrain.inertia;
    let out = json!({
        "mesh": frame.mesh_export(),
        "powertrain": {
            "mass": p.powertrain.mass,
            "cg": [p.powertrain.cg.x, p.powertrain.cg.y, p.powertrain.cg.z],
            "inertia_diagonal": [j[(0, 0)], j[(1, 1)], j[(2, 2)]],
        },
        "mounts": mounts,
        "rust_hz": reference,
        "rust_hz_as_shipped": as_shipped,
    });
    let text = serde_json::to_string_pretty(&out)?;
    match std::env::args().nth(1) {
        Some(f) => std::fs::write(f, text)?,
        None => println!("{text}"),
    }
    Ok(())
}
