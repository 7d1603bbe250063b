//! Exports the example ladder frame's mesh (free–free, held at the suspension nodes
//! in x, y, z, and on its suspension springs, unsprung masses and tyres) as JSON, together with this crate's frequencies for both torsional-mass
//! conventions, for the independent OpenSees check in `scripts/validate/`.
//!
//! Usage: `cargo run --release --example export_frame -- [OUT.json]` (stdout if omitted).

use mountopt::vehicle::beam::TorsionalMass;
use mountopt::vehicle::eigen::{solve_generalized, EigenOptions};
use mountopt::vehicle::frame::{
    example_ladder_frame, example_ladder_frame_held_at_suspension,
    example_ladder_frame_with_suspension, FrameSpec,
};
use serde_json::json;

/// Number of modes exported per configuration.
const MODES: usize = 40;

fn frequencies(spec: &FrameSpec, torsion: TorsionalMass) -> anyhow::Result<Vec<f64>> {
    let mut spec = spec.clone();
    for m in &mut spec.members {
        m.torsional_mass = torsion;
    }
    let model = spec.build()?;
    let (k, m) = model.assemble();
    let modes = solve_generalized(
        &k,
        &m,
        &EigenOptions {
            max_modes: Some(MODES),
            ..Default::default()
        },
    )?;
    Ok(modes.frequencies_hz())
}

fn main() -> anyhow::Result<()> {
    let mut configs = serde_json::Map::new();
    for (name, spec, rigid) in [
        ("free", example_ladder_frame(), 6),
        (
            "held_at_suspension",
            example_ladder_frame_held_at_suspension(),
            0,
        ),
        // vertical suspension only: x, z translations and yaw stay free
        ("on_suspension", example_ladder_frame_with_suspension(), 3),
    ] {
        let model = spec.build()?;
        configs.insert(
            name.into(),
            json!({
                "rigid_body_modes": rigid,
                "mesh": model.mesh_export(),
                "rust_hz_torsion_j": frequencies(&spec, TorsionalMass::TorsionConstant)?,
                "rust_hz_torsion_ip": frequencies(&spec, TorsionalMass::PolarMoment)?,
            }),
        );
    }
    let text = serde_json::to_string_pretty(&json!({ "configs": configs }))?;
    match std::env::args().nth(1) {
        Some(path) => std::fs::write(path, text)?,
        None => println!("{text}"),
    }
    Ok(())
}
