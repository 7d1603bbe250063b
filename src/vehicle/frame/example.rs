//! The example ladder frame of the issue text (thesis chapter 6) and its variants: the
//! shared fixture of the unit tests, `tests/`, `benches/` and `examples/` (public,
//! hence not `cfg(test)`).

use super::{Dof, FrameSpec, Material, Member, Node, Support, WheelStation};
use crate::vehicle::beam::{BeamTheory, TorsionalMass};
use crate::vehicle::section::Section;

/// The example ladder frame's section: rectangular hollow 100 mm tall (local y,
/// vertical) × 50 mm wide × 4 mm wall.
pub const EXAMPLE_SECTION: Section = Section::RectangularHollow {
    height: 0.100,
    width: 0.050,
    wall: 0.004,
};

/// Rail stations (m, z) of the example frame's named rail nodes.
pub const EXAMPLE_RAIL_Z: [f64; 10] = [-0.2, -0.3, -0.5, -1.2, -1.75, -2.0, -2.4, -2.6, -2.9, -3.0];
/// Cross-member stations (z, m).
pub const EXAMPLE_CROSS_Z: [f64; 5] = [-0.3, -1.2, -1.75, -2.4, -2.9];
/// Front / rear suspension stations (z, m).
pub const EXAMPLE_AXLE_Z: [f64; 2] = [-0.5, -2.6];
/// Front mount bracket node (on the z = −1.2 cross member at x = −0.05).
pub const EXAMPLE_FRONT_MOUNT_NODE: &str = "mount_front";
/// Mid mount bracket node (on the z = −1.75 cross member at x = −0.04).
pub const EXAMPLE_MID_MOUNT_NODE: &str = "mount_mid";
/// Rear mount bracket nodes (rails at z = −2.0; left x = +0.4, right x = −0.4).
pub const EXAMPLE_REAR_MOUNT_NODES: [&str; 2] = ["L_z-2.00", "R_z-2.00"];
/// Suspension nodes: front left, front right, rear left, rear right.
pub const EXAMPLE_SUSPENSION_NODES: [&str; 4] = ["L_z-0.50", "R_z-0.50", "L_z-2.60", "R_z-2.60"];
/// Tyre vertical rate assumed for the example (N/m): the thesis gives none; 200 N/mm
/// is a typical passenger/light-truck value.
pub const EXAMPLE_TYRE_STIFFNESS: f64 = 200e3;

/// Name of the example's rail node: side `'L'` (x = +0.40) or `'R'` (x = −0.40) at `z`.
pub fn example_rail_node(side: char, z: f64) -> String {
    format!("{side}_z{z:.2}")
}

/// The example ladder frame (issue text): steel, rails at x = ±0.40, y = 0.20 from
/// z = −0.2 to −3.0, five cross members at z = −0.3, −1.2, −1.75, −2.4, −2.9 sharing
/// nodes with the rails, every member [`EXAMPLE_SECTION`] with its depth vertical,
/// elements ≤ 0.1 m; bracket nodes [`EXAMPLE_FRONT_MOUNT_NODE`], [`EXAMPLE_MID_MOUNT_NODE`],
/// [`EXAMPLE_REAR_MOUNT_NODES`], suspension nodes [`EXAMPLE_SUSPENSION_NODES`].
/// Free–free (no suspension, no supports).
pub fn example_ladder_frame() -> FrameSpec {
    let y = 0.20;
    let mut nodes = Vec::new();
    for (side, x) in [('L', 0.40), ('R', -0.40)] {
        for &z in &EXAMPLE_RAIL_Z {
            nodes.push(Node {
                name: example_rail_node(side, z),
                position: [x, y, z],
            });
        }
    }
    nodes.push(Node {
        name: EXAMPLE_FRONT_MOUNT_NODE.into(),
        position: [-0.05, y, -1.2],
    });
    nodes.push(Node {
        name: EXAMPLE_MID_MOUNT_NODE.into(),
        position: [-0.04, y, -1.75],
    });
    let member = |name: String, start: String, end: String| Member {
        name,
        start,
        end,
        section: EXAMPLE_SECTION,
        material: Material::steel(),
        up: [0.0, 1.0, 0.0],
        torsional_mass: TorsionalMass::PolarMoment,
        theory: BeamTheory::EulerBernoulli,
    };
    let mut members = Vec::new();
    for side in ['L', 'R'] {
        for w in EXAMPLE_RAIL_Z.windows(2) {
            members.push(member(
                format!("rail_{side}_{:.2}_{:.2}", w[0], w[1]),
                example_rail_node(side, w[0]),
                example_rail_node(side, w[1]),
            ));
        }
    }
    for &z in &EXAMPLE_CROSS_Z {
        let (l, r) = (example_rail_node('L', z), example_rail_node('R', z));
        let mid = if z == -1.2 {
            Some(EXAMPLE_FRONT_MOUNT_NODE)
        } else if z == -1.75 {
            Some(EXAMPLE_MID_MOUNT_NODE)
        } else {
            None
        };
        match mid {
            Some(mnode) => {
                members.push(member(format!("cross_{z:.2}_L"), l, mnode.into()));
                members.push(member(format!("cross_{z:.2}_R"), mnode.into(), r));
            }
            None => members.push(member(format!("cross_{z:.2}"), l, r)),
        }
    }
    FrameSpec {
        nodes,
        members,
        max_element_length: 0.1,
        point_masses: vec![],
        ground_springs: vec![],
        wheels: vec![],
        supports: vec![],
    }
}

/// The example frame on its suspension (thesis chapter 6): vertical suspension springs
/// 25 N/mm front, 30 N/mm rear, wheel masses 12 kg front, 25 kg rear, tyres
/// [`EXAMPLE_TYRE_STIFFNESS`]. Wheel stations `FL, FR, RL, RR`. The frame stays free in
/// x, z and yaw (vertical springs only), so its K is singular.
pub fn example_ladder_frame_with_suspension() -> FrameSpec {
    let mut spec = example_ladder_frame();
    let data = [
        ("FL", EXAMPLE_SUSPENSION_NODES[0], 25e3, 12.0),
        ("FR", EXAMPLE_SUSPENSION_NODES[1], 25e3, 12.0),
        ("RL", EXAMPLE_SUSPENSION_NODES[2], 30e3, 25.0),
        ("RR", EXAMPLE_SUSPENSION_NODES[3], 30e3, 25.0),
    ];
    spec.wheels = data
        .iter()
        .map(|&(name, node, ks, mu)| WheelStation {
            name: name.into(),
            node: node.into(),
            dof: Dof::Uy,
            suspension_stiffness: ks,
            unsprung_mass: mu,
            tyre_stiffness: EXAMPLE_TYRE_STIFFNESS,
        })
        .collect();
    spec
}

/// The example frame held in x, y, z at its four suspension nodes.
pub fn example_ladder_frame_held_at_suspension() -> FrameSpec {
    let mut spec = example_ladder_frame();
    spec.supports = EXAMPLE_SUSPENSION_NODES
        .iter()
        .map(|n| Support {
            node: (*n).into(),
            dofs: Dof::TRANSLATIONS.to_vec(),
        })
        .collect();
    spec
}
