//! What a renderer draws: the scene as a list of [`SceneEntity`]s, each locked to a TF frame.
//!
//! The robot gives one entity per body (id `robot/<body>`, frame = the body's link, the frame `/tf` moves), holding
//! its visual shapes with their URDF material colours; the floor is an entity in the `world` frame. Recordings write
//! this list once as a `foxglove_msgs/msg/SceneUpdate` ([`crate::Recorder::write_scene`]); the Python viewer draws it
//! (`hsl.Sim.scene()`). The RoboCup field (turf, lines, goals) is drawn in the `world` frame and the ball is locked to
//! its own `ball` frame, which `/tf` moves ([`field_entities`], [`ball_entity`]).
//!
//! The built-in robot ([`Model::builtin`], whose physics uses the primitive-shape `robot.urdf`) is drawn with its CAD
//! meshes: `robot_meshes.urdf` and the 20 STL files of `assets/robots/mrl_hsl/meshes/` are embedded in the library
//! (11 MB), so a recording shows the robot with no file on disk. Any other robot is drawn from its own visuals.

use std::collections::HashMap;
use std::sync::{Arc, OnceLock};

use rapier3d_f64::math::{Pose, Vector};

use crate::description::{RobotDescription, Shape};
use crate::model::{BUILTIN_URDF, Model};
use crate::stl::{StlMesh, parse_stl};

/// The geometry of a [`ScenePrimitive`], in the primitive's own frame.
#[non_exhaustive]
#[derive(Clone, Debug)]
pub enum SceneGeometry {
    /// A triangle mesh, vertices in metres (already scaled).
    Mesh {
        /// The mesh.
        mesh: Arc<StlMesh>,
        /// Where it came from (the URDF `filename`), for messages.
        source: String,
    },
    /// A box centred on the origin with these edge lengths [m].
    Box {
        /// Edge lengths along x, y, z [m].
        size: [f64; 3],
    },
    /// A sphere centred on the origin.
    Sphere {
        /// Radius [m].
        radius: f64,
    },
    /// A cylinder along z centred on the origin.
    Cylinder {
        /// Radius [m].
        radius: f64,
        /// Length along z [m].
        length: f64,
    },
}

/// One shape of an entity.
#[derive(Clone, Debug)]
pub struct ScenePrimitive {
    /// `frame_from_primitive`: the shape's pose in its entity's frame [m].
    pub pose: Pose,
    /// The geometry.
    pub geometry: SceneGeometry,
    /// Colour, linear RGBA in [0, 1].
    pub color: [f64; 4],
}

/// Something drawn in the scene, rigidly attached to a TF frame (the renderer follows `/tf`).
#[derive(Clone, Debug)]
pub struct SceneEntity {
    /// Unique id within the scene, e.g. `robot/chest`, `floor`.
    pub id: String,
    /// The TF frame the entity is locked to, e.g. `chest`, `world`.
    pub frame_id: String,
    /// Its shapes.
    pub primitives: Vec<ScenePrimitive>,
}

/// The colour of a visual without a `<material>` [linear RGBA].
pub const DEFAULT_COLOR: [f64; 4] = [0.6, 0.6, 0.6, 1.0];

/// The floor's colour [linear RGBA].
pub const FLOOR_COLOR: [f64; 4] = [0.72, 0.72, 0.70, 1.0];

/// The built-in robot's mesh description, embedded.
const BUILTIN_MESH_URDF: &str = include_str!("../../../assets/robots/mrl_hsl/robot_meshes.urdf");

macro_rules! meshes {
    ($($name:literal),* $(,)?) => {
        [$(($name, include_bytes!(concat!("../../../assets/robots/mrl_hsl/meshes/", $name)) as &[u8])),*]
    };
}

/// The 20 CAD meshes of the built-in robot (binary STL, mm), embedded: (file name, bytes).
const BUILTIN_MESHES: [(&str, &[u8]); 20] = meshes!(
    "Chest.STL",
    "Head.STL",
    "Hip1.STL",
    "Left_Ankle.STL",
    "Left_Arm.STL",
    "Left_Foot.STL",
    "Left_Forearm.STL",
    "Left_Hip2.STL",
    "Left_Lower_Leg.STL",
    "Left_Shoulder.STL",
    "Left_Thigh.STL",
    "Neck.STL",
    "Right_Ankle.STL",
    "Right_Arm.STL",
    "Right_Foot.STL",
    "Right_Forearm.STL",
    "Right_Hip2.STL",
    "Right_Lower_Leg.STL",
    "Right_Shoulder.STL",
    "Right_Thigh.STL",
);

/// The scene of a model: its robot ([`robot_entities`]), the ground (the floor, [`floor_entity`], or the field,
/// [`field_entities`]) and the ball ([`ball_entity`]) if it has one.
pub fn scene_of(model: &Model) -> Vec<SceneEntity> {
    let mut scene = robot_entities(&model.description);
    match model.options.scene.field_options() {
        None => scene.push(floor_entity()),
        Some(f) => scene.extend(field_entities(f)),
    }
    if let Some(b) = &model.options.scene.ball {
        scene.push(ball_entity(b));
    }
    scene
}

/// The TF frame of the ball (`world` → `ball` in `/tf`).
pub const BALL_FRAME: &str = "ball";

/// The field in the `world` frame: `field/turf` (the carpet, field plus border strip, its top at z = 0),
/// `field/lines` (flat boxes 1 mm above the turf, [`crate::field::line_segments`]) and, with goals, `field/goals`
/// (posts and crossbars white, nets translucent, [`crate::field::goal_parts`]).
pub fn field_entities(f: &crate::field::FieldOptions) -> Vec<SceneEntity> {
    use crate::field::{LINE_COLOR, NET_COLOR, TURF_COLOR, goal_parts, line_segments};
    let d = &f.dimensions;
    let [hx, hy] = d.carpet_half_extents();
    let mut out = vec![SceneEntity {
        id: "field/turf".into(),
        frame_id: "world".into(),
        primitives: vec![ScenePrimitive {
            pose: Pose::from_translation(Vector::new(0.0, 0.0, -0.005)),
            geometry: SceneGeometry::Box {
                size: [2.0 * hx, 2.0 * hy, 0.01],
            },
            color: TURF_COLOR,
        }],
    }];
    let lines = line_segments(d)
        .into_iter()
        .map(|(c, size, yaw)| ScenePrimitive {
            pose: Pose::from_parts(
                Vector::new(c[0], c[1], 0.0005),
                rapier3d_f64::math::Rotation::from_rotation_z(yaw),
            ),
            geometry: SceneGeometry::Box {
                size: [size[0], size[1], 0.001],
            },
            color: LINE_COLOR,
        })
        .collect();
    out.push(SceneEntity {
        id: "field/lines".into(),
        frame_id: "world".into(),
        primitives: lines,
    });
    if f.goals {
        let parts = goal_parts(d)
            .into_iter()
            .map(|g| ScenePrimitive {
                pose: Pose::from_translation(Vector::from_array(g.centre)),
                geometry: SceneGeometry::Box { size: g.size },
                color: if g.kind == "net" {
                    NET_COLOR
                } else {
                    LINE_COLOR
                },
            })
            .collect();
        out.push(SceneEntity {
            id: "field/goals".into(),
            frame_id: "world".into(),
            primitives: parts,
        });
    }
    out
}

/// The ball, locked to the [`BALL_FRAME`]: a white sphere with a dark patch on its equator, so that its rolling shows.
pub fn ball_entity(b: &crate::field::BallOptions) -> SceneEntity {
    SceneEntity {
        id: "ball".into(),
        frame_id: BALL_FRAME.into(),
        primitives: vec![
            ScenePrimitive {
                pose: Pose::IDENTITY,
                geometry: SceneGeometry::Sphere { radius: b.radius },
                color: [0.97, 0.97, 0.97, 1.0],
            },
            ScenePrimitive {
                pose: Pose::from_translation(Vector::new(0.0, b.radius * 0.8, 0.0)),
                geometry: SceneGeometry::Sphere {
                    radius: b.radius * 0.3,
                },
                color: [0.05, 0.05, 0.05, 1.0],
            },
        ],
    }
}

/// The robot's entities: the built-in robot's CAD meshes ([`builtin_robot_entities`]) when `desc` is the built-in
/// `robot.urdf`, otherwise the description's own visuals with their URDF material colours.
pub fn robot_entities(desc: &RobotDescription) -> Vec<SceneEntity> {
    if desc.urdf_text == BUILTIN_URDF {
        return builtin_robot_entities().to_vec();
    }
    let colors = urdf_visual_colors(&desc.urdf_text);
    let mut taken: HashMap<&str, usize> = HashMap::new();
    desc.bodies
        .iter()
        .map(|b| {
            let mut primitives = Vec::new();
            for v in &b.visuals {
                let k = taken.entry(v.link.as_str()).or_default();
                let color = colors
                    .get(&v.link)
                    .and_then(|c| c.get(*k))
                    .copied()
                    .flatten()
                    .unwrap_or(DEFAULT_COLOR);
                *k += 1;
                primitives.extend(primitives_of(&v.shape, v.pose, color, &v.link));
            }
            SceneEntity {
                id: format!("robot/{}", b.name),
                frame_id: b.name.clone(),
                primitives,
            }
        })
        .collect()
}

/// The built-in MRL-HSL robot drawn with its CAD meshes: one entity per link of `robot_meshes.urdf`, built once from
/// the embedded files and shared.
pub fn builtin_robot_entities() -> &'static [SceneEntity] {
    static SCENE: OnceLock<Vec<SceneEntity>> = OnceLock::new();
    SCENE.get_or_init(|| {
        let robot = urdf_rs::read_from_string(BUILTIN_MESH_URDF)
            .expect("the embedded robot_meshes.urdf parses (tests/robot_model.rs)");
        let colors = urdf_visual_colors(BUILTIN_MESH_URDF);
        let mut cache: HashMap<&str, Arc<StlMesh>> = HashMap::new();
        let mut out = Vec::new();
        for link in &robot.links {
            let mut primitives = Vec::new();
            for (k, v) in link.visual.iter().enumerate() {
                let urdf_rs::Geometry::Mesh { filename, scale } = &v.geometry else {
                    continue;
                };
                let file = filename.trim_start_matches("meshes/");
                let (name, bytes) = BUILTIN_MESHES
                    .iter()
                    .find(|(n, _)| *n == file)
                    .expect("every mesh of robot_meshes.urdf is embedded");
                let mesh = cache.entry(*name).or_insert_with(|| {
                    let s = scale.as_ref().map(|s| s.0).unwrap_or([1.0; 3]);
                    Arc::new(parse_stl(bytes, s).expect("the embedded meshes are valid STL"))
                });
                let color = colors[&link.name][k].unwrap_or(DEFAULT_COLOR);
                primitives.push(ScenePrimitive {
                    pose: crate::urdf::pose_from_xyz_rpy(v.origin.xyz.0, v.origin.rpy.0),
                    geometry: SceneGeometry::Mesh {
                        mesh: mesh.clone(),
                        source: filename.clone(),
                    },
                    color,
                });
            }
            if !primitives.is_empty() {
                out.push(SceneEntity {
                    id: format!("robot/{}", link.name),
                    frame_id: link.name.clone(),
                    primitives,
                });
            }
        }
        out
    })
}

/// The floor: a 20 m × 20 m slab 1 cm thick whose top face is z = 0, in the `world` frame (the physics floor is
/// larger; this is what is drawn).
pub fn floor_entity() -> SceneEntity {
    SceneEntity {
        id: "floor".into(),
        frame_id: "world".into(),
        primitives: vec![ScenePrimitive {
            pose: Pose::from_translation(Vector::new(0.0, 0.0, -0.005)),
            geometry: SceneGeometry::Box {
                size: [20.0, 20.0, 0.01],
            },
            color: FLOOR_COLOR,
        }],
    }
}

/// A description shape as scene primitives (a capsule is a cylinder and two spheres).
fn primitives_of(shape: &Shape, pose: Pose, color: [f64; 4], link: &str) -> Vec<ScenePrimitive> {
    let one = |geometry| {
        vec![ScenePrimitive {
            pose,
            geometry,
            color,
        }]
    };
    match shape {
        Shape::Cuboid(h) => one(SceneGeometry::Box {
            size: [2.0 * h[0], 2.0 * h[1], 2.0 * h[2]],
        }),
        Shape::Sphere(r) => one(SceneGeometry::Sphere { radius: *r }),
        Shape::Cylinder(hh, r) => one(SceneGeometry::Cylinder {
            radius: *r,
            length: 2.0 * hh,
        }),
        Shape::Capsule(hh, r) => {
            let mut v = one(SceneGeometry::Cylinder {
                radius: *r,
                length: 2.0 * hh,
            });
            for z in [-*hh, *hh] {
                v.push(ScenePrimitive {
                    pose: pose * Pose::from_translation(Vector::new(0.0, 0.0, z)),
                    geometry: SceneGeometry::Sphere { radius: *r },
                    color,
                });
            }
            v
        }
        Shape::Mesh(m) => one(SceneGeometry::Mesh {
            mesh: m.clone(),
            source: format!("visual mesh of link `{link}`"),
        }),
    }
}

/// The colour of each `<visual>` of each link (in document order; `None` without a colour), resolving named
/// materials declared at the robot level. Text that does not parse gives no colours (the loader reports it).
fn urdf_visual_colors(urdf: &str) -> HashMap<String, Vec<Option<[f64; 4]>>> {
    let Ok(robot) = urdf_rs::read_from_string(urdf) else {
        return HashMap::new();
    };
    let named: HashMap<&str, [f64; 4]> = robot
        .materials
        .iter()
        .filter_map(|m| Some((m.name.as_str(), m.color.as_ref()?.rgba.0)))
        .collect();
    robot
        .links
        .iter()
        .map(|l| {
            let c = l
                .visual
                .iter()
                .map(|v| {
                    let m = v.material.as_ref()?;
                    m.color
                        .as_ref()
                        .map(|c| c.rgba.0)
                        .or_else(|| named.get(m.name.as_str()).copied())
                })
                .collect();
            (l.name.clone(), c)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_robot_has_one_cad_entity_per_link_with_the_real_robots_colours() {
        let scene = builtin_robot_entities();
        assert_eq!(scene.len(), 21);
        let mut triangles = 0;
        for e in scene {
            assert_eq!(e.id, format!("robot/{}", e.frame_id));
            assert_eq!(e.primitives.len(), 1);
            let SceneGeometry::Mesh { mesh, .. } = &e.primitives[0].geometry else {
                panic!("{}: not a mesh", e.id)
            };
            triangles += mesh.triangles.len();
            let c = e.primitives[0].color;
            assert!(c[0] < 0.35 && c[3] == 1.0, "{}: {c:?} is not dark", e.id);
        }
        // 223 094 triangles in the 20 files; Hip1.STL is drawn twice.
        assert_eq!(triangles, 223_094 + 360);
        let chest = scene.iter().find(|e| e.frame_id == "chest").unwrap();
        let SceneGeometry::Mesh { mesh, .. } = &chest.primitives[0].geometry else {
            panic!()
        };
        let (lo, hi) = mesh.bounding_box();
        assert!(((hi[1] - lo[1]) - 0.182).abs() < 1e-3, "chest in metres");
    }

    #[test]
    fn a_description_is_drawn_from_its_visuals_and_materials() {
        let urdf = r#"<robot name="r">
            <material name="red"><color rgba="1 0 0 1"/></material>
            <link name="a">
              <inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
              <visual><geometry><box size="1 2 3"/></geometry><material name="red"/></visual>
              <visual><origin xyz="0 0 1"/><geometry><capsule radius="0.1" length="0.4"/></geometry>
                <material name="blue"><color rgba="0 0 1 0.5"/></material></visual>
            </link>
            <link name="b">
              <inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
              <visual><geometry><sphere radius="0.2"/></geometry></visual>
            </link>
            <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
              <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        </robot>"#;
        let d = RobotDescription::from_str_with_base(urdf, "test", None).unwrap();
        let s = robot_entities(&d);
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].frame_id, "a");
        let p = &s[0].primitives;
        assert_eq!(p.len(), 4, "box + capsule as cylinder and two spheres");
        assert!(matches!(p[0].geometry, SceneGeometry::Box { size } if size == [1.0, 2.0, 3.0]));
        assert_eq!(p[0].color, [1.0, 0.0, 0.0, 1.0]);
        assert_eq!(p[1].color, [0.0, 0.0, 1.0, 0.5]);
        assert!((p[3].pose.translation.z - 1.2).abs() < 1e-12, "upper cap");
        assert_eq!(s[1].primitives[0].color, DEFAULT_COLOR);
    }
}
