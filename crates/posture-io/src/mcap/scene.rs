//! The `/body` channel: a stick figure as a `foxglove.SceneUpdate` for Foxglove's 3D panel.
//!
//! Its schema is Foxglove's published one (for the fields written; the primitive kinds that are
//! not used are empty arrays), kept as JSON in `foxglove_scene_update.json`: it is a fixed
//! external format, not one derived from these types.
//!
//! The scene is in metres with `x` anterior, `y` lateral and `z` up; the body moves in the
//! `x`-`z` plane: foot (heel, toe, ankle), leg (ankle to hip), trunk (hip to head), joints,
//! and the COP as a red marker on the ground.

use nalgebra::Vector4;
use posture_model::Body;
use posture_sim::StepRecord;
use serde::Serialize;

use super::{time_ns, SCENE_FRAME};

/// Name of the schema of `/body`.
pub const SCENE_UPDATE_SCHEMA_NAME: &str = "foxglove.SceneUpdate";

/// The JSON Schema of `foxglove.SceneUpdate` (compact JSON, keys sorted).
pub(crate) fn scene_update_schema() -> Vec<u8> {
    let v: serde_json::Value = serde_json::from_str(include_str!("foxglove_scene_update.json"))
        .expect("the shipped foxglove.SceneUpdate schema is JSON");
    serde_json::to_vec(&v).expect("JSON serializes")
}

// ---------------------------------------------------------------------------------------------
// foxglove.SceneUpdate (https://docs.foxglove.dev/docs/visualization/message-schemas/scene-update)
// ---------------------------------------------------------------------------------------------

#[derive(Debug, Clone, Copy, Serialize)]
struct Time {
    sec: u64,
    nsec: u32,
}

#[derive(Debug, Clone, Copy, Serialize)]
struct Vec3 {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(Debug, Clone, Copy, Serialize)]
struct Quat {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

#[derive(Debug, Clone, Copy, Serialize)]
struct Pose {
    position: Vec3,
    orientation: Quat,
}

#[derive(Debug, Clone, Copy, Serialize)]
struct Color {
    r: f64,
    g: f64,
    b: f64,
    a: f64,
}

#[derive(Debug, Serialize)]
struct LinePrimitive {
    /// 0 LINE_STRIP, 1 LINE_LOOP, 2 LINE_LIST.
    #[serde(rename = "type")]
    kind: u8,
    pose: Pose,
    thickness: f64,
    scale_invariant: bool,
    points: Vec<Vec3>,
    color: Color,
    colors: [Color; 0],
    indices: [u32; 0],
}

#[derive(Debug, Serialize)]
struct ShapePrimitive {
    pose: Pose,
    size: Vec3,
    color: Color,
}

#[derive(Debug, Serialize)]
struct SceneEntity {
    timestamp: Time,
    frame_id: &'static str,
    id: &'static str,
    lifetime: Time,
    frame_locked: bool,
    metadata: [(); 0],
    arrows: [(); 0],
    cubes: Vec<ShapePrimitive>,
    spheres: Vec<ShapePrimitive>,
    cylinders: [(); 0],
    lines: Vec<LinePrimitive>,
    triangles: [(); 0],
    texts: [(); 0],
    models: [(); 0],
}

/// `foxglove.SceneUpdate` with one entity, the body.
#[derive(Debug, Serialize)]
pub(crate) struct SceneUpdate {
    deletions: [(); 0],
    entities: [SceneEntity; 1],
}

const IDENTITY: Quat = Quat {
    x: 0.0,
    y: 0.0,
    z: 0.0,
    w: 1.0,
};
const ORIGIN: Pose = at(p(0.0, 0.0));
/// A colour of red, green, blue and opacity, each in `[0, 1]`.
const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}
const FOOT_COLOR: Color = rgba(0.45, 0.45, 0.5, 1.0);
const LEG_COLOR: Color = rgba(0.15, 0.4, 0.85, 1.0);
const TRUNK_COLOR: Color = rgba(0.1, 0.65, 0.35, 1.0);
const JOINT_COLOR: Color = rgba(0.1, 0.1, 0.1, 1.0);
const HEAD_COLOR: Color = rgba(0.95, 0.75, 0.55, 1.0);
const COP_COLOR: Color = rgba(0.9, 0.1, 0.1, 1.0);
const GROUND_COLOR: Color = rgba(0.8, 0.8, 0.8, 0.6);

/// The point at `x` (anterior) and `z` (up) in the body's plane.
const fn p(x: f64, z: f64) -> Vec3 {
    Vec3 { x, y: 0.0, z }
}

/// The pose at `position`, unrotated.
const fn at(position: Vec3) -> Pose {
    Pose {
        position,
        orientation: IDENTITY,
    }
}

fn sphere(c: Vec3, d: f64, color: Color) -> ShapePrimitive {
    ShapePrimitive {
        pose: at(c),
        size: Vec3 { x: d, y: d, z: d },
        color,
    }
}

fn line(kind: u8, points: Vec<Vec3>, thickness: f64, color: Color) -> LinePrimitive {
    LinePrimitive {
        kind,
        pose: ORIGIN,
        thickness,
        scale_invariant: false,
        points,
        color,
        colors: [],
        indices: [],
    }
}

/// The stick figure at step `r`.
pub(crate) fn scene_update(body: &Body, r: &StepRecord) -> SceneUpdate {
    let [ankle, hip, head] = posture_model::cop::stick_figure(body, &Vector4::from(r.state));
    let f = &body.foot;
    let (ankle, hip, head) = (
        p(ankle[0], ankle[1]),
        p(hip[0], hip[1]),
        p(head[0], head[1]),
    );
    let heel = p(f.heel_x, 0.0);
    let toe = p(f.toe_x, 0.0);
    let ns = time_ns(r.t_s);
    let stamp = Time {
        sec: ns / 1_000_000_000,
        nsec: (ns % 1_000_000_000) as u32,
    };
    let foot_len = f.toe_x - f.heel_x;
    let head_d = 0.13 * body.height;
    // The trunk segment (head, arms and trunk) ends at the top of the head: the head's sphere
    // is centred half a diameter below that point, along the segment.
    let (dx, dz) = (head.x - hip.x, head.z - hip.z);
    let len = (dx * dx + dz * dz).sqrt().max(1e-9);
    let head_c = p(
        head.x - 0.5 * head_d * dx / len,
        head.z - 0.5 * head_d * dz / len,
    );
    SceneUpdate {
        deletions: [],
        entities: [SceneEntity {
            timestamp: stamp,
            frame_id: SCENE_FRAME,
            id: "body",
            lifetime: Time { sec: 0, nsec: 0 },
            frame_locked: false,
            metadata: [],
            arrows: [],
            cubes: vec![ShapePrimitive {
                // The base of support on the ground, heel to toe.
                pose: at(p(0.5 * (f.heel_x + f.toe_x), -0.005)),
                size: Vec3 {
                    x: foot_len,
                    y: 0.12,
                    z: 0.01,
                },
                color: GROUND_COLOR,
            }],
            spheres: vec![
                sphere(ankle, 0.05, JOINT_COLOR),
                sphere(hip, 0.06, JOINT_COLOR),
                sphere(head_c, head_d, HEAD_COLOR),
                sphere(p(r.cop_m, 0.0), 0.035, COP_COLOR),
            ],
            cylinders: [],
            lines: vec![
                line(1, vec![heel, toe, ankle], 0.02, FOOT_COLOR),
                line(0, vec![ankle, hip], 0.05, LEG_COLOR),
                line(0, vec![hip, head], 0.06, TRUNK_COLOR),
            ],
            triangles: [],
            texts: [],
            models: [],
        }],
    }
}
