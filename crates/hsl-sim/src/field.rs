//! The world around the robot ([`SceneOptions`]): the ground, a flat floor ([`Ground::Floor`], the default) or a
//! RoboCup KidSize field of artificial turf ([`Ground::Field`], [`FieldOptions`]) with optional goals, and an
//! optional ball ([`BallOptions`], simulated by [`crate::ball`]).
//!
//! # Frame
//! The world frame is the field's: origin at the centre mark, x along the touchlines towards the goal the robot
//! faces at reset (the "opponent" goal at x = +length/2), y towards the left touchline, z up, the turf's surface at
//! z = 0. The robot starts on the centre mark facing +x, as it does on the floor.
//!
//! # Sources
//! - Field and goals ([`FieldDimensions::KID_SIZE`]): the RoboCup Humanoid League Laws of the Game, KidSize
//!   field (2019–2024 editions, as the "current rules"): 9 m × 6 m inside the lines (measured from the
//!   lines' outer edges), lines 5 cm, goal area 1 m × 3 m, penalty area 2 m × 5 m, penalty mark 1.5 m from the
//!   goal line, centre circle 1.5 m in diameter, border strip ≥ 1 m, goals 2.6 m wide, 1.2 m high, 0.6 m deep.
//!   The same numbers are in a team's field constants (`{900, 600, 60, 260, 100, 300, 150, 150, 100, 200,
//!   500}` cm in the rules' letter order A–K). The 2026 RoboCup Humanoid Soccer League rules
//!   (`RoboCup-HumanoidSoccerLeague/HSL-Rules`, `rules/environment.tex`, table "Field dimensions by field type")
//!   keep the S-Field ("former KidSize") at 9 × 6 m, lines 5 cm, centre circle 1.5 m, penalty mark 1.5 m, goal
//!   area 1 m deep, border ≥ 1 m, but shrink the goal to 1.8 m × 1.2 m × 0.5–1.0 m with a 3 m × 1 m goal area and
//!   a 4 m × 2 m penalty area, and require posts 8–12 cm thick: [`FieldDimensions::S_FIELD_2026`].
//! - Goal posts and crossbar: 10 cm square (the 2026 rules' 8–12 cm; the KidSize laws ask for the same range).
//! - Turf friction: an estimate, see [`TURF_FRICTION`].

use serde::{Deserialize, Serialize};

use crate::SimError;

/// Coulomb friction of the turf against the robot's soles and the ball: 0.8, an **estimate** in the middle of the
/// 0.6–1.0 translational traction coefficients that shoe–artificial-turf studies report, lowered towards the
/// soft-soled end because the robot's flat plastic soles have no studs. The Webots RoboCup virtual KidSize world
/// (2021) uses 0.5 for its "grass"; the robot's floor is 0.6 (`contact.friction`). The turf's collider uses rapier's
/// `Max` combine rule, so a contact pair's coefficient is `max(turf, other collider)`: 0.8 against the robot (0.6).
pub const TURF_FRICTION: f64 = 0.8;

/// The field's colour (turf green) [linear RGBA].
pub const TURF_COLOR: [f64; 4] = [0.10, 0.42, 0.12, 1.0];
/// The lines' and goals' colour [linear RGBA].
pub const LINE_COLOR: [f64; 4] = [0.95, 0.95, 0.95, 1.0];
/// The goal nets' colour [linear RGBA].
pub const NET_COLOR: [f64; 4] = [0.8, 0.8, 0.8, 0.35];

/// The dimensions of a RoboCup field [m]. Lengths along the touchline (x) are "length", along the goal line (y)
/// "width". Areas are measured from the outer edges of their lines, as the rules measure them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FieldDimensions {
    /// Field length, goal line to goal line [m].
    pub length: f64,
    /// Field width, touchline to touchline [m].
    pub width: f64,
    /// Line width [m].
    pub line_width: f64,
    /// Goal width, between the posts' inner faces [m].
    pub goal_width: f64,
    /// Goal height, turf to the crossbar's lower face [m].
    pub goal_height: f64,
    /// Goal depth behind the goal line [m].
    pub goal_depth: f64,
    /// Edge of the square goal posts and crossbar [m].
    pub goal_post: f64,
    /// Goal area length (from the goal line into the field) [m].
    pub goal_area_length: f64,
    /// Goal area width [m].
    pub goal_area_width: f64,
    /// Penalty area length [m].
    pub penalty_area_length: f64,
    /// Penalty area width [m].
    pub penalty_area_width: f64,
    /// Penalty mark distance from the goal line [m].
    pub penalty_mark_distance: f64,
    /// Penalty and centre mark size [m].
    pub mark_size: f64,
    /// Centre circle diameter (outer edge) [m].
    pub centre_circle_diameter: f64,
    /// Border strip beyond the lines [m] (turf drawn around the field).
    pub border_strip: f64,
}

impl FieldDimensions {
    /// The RoboCup Humanoid League KidSize field (Laws of the Game 2019–2024; see the module docs).
    pub const KID_SIZE: FieldDimensions = FieldDimensions {
        length: 9.0,
        width: 6.0,
        line_width: 0.05,
        goal_width: 2.6,
        goal_height: 1.2,
        goal_depth: 0.6,
        goal_post: 0.1,
        goal_area_length: 1.0,
        goal_area_width: 3.0,
        penalty_area_length: 2.0,
        penalty_area_width: 5.0,
        penalty_mark_distance: 1.5,
        mark_size: 0.1,
        centre_circle_diameter: 1.5,
        border_strip: 1.0,
    };

    /// The 2026 RoboCup Humanoid Soccer League S-Field ("former KidSize", Small division; see the module docs):
    /// the KidSize field with the smaller goal (1.8 m, depth 0.5–1.0 m: 0.6 m here) and areas.
    pub const S_FIELD_2026: FieldDimensions = FieldDimensions {
        goal_width: 1.8,
        goal_area_width: 3.0,
        penalty_area_width: 4.0,
        ..FieldDimensions::KID_SIZE
    };

    /// Half extents of the turf carpet (field plus border strip) [m].
    pub fn carpet_half_extents(&self) -> [f64; 2] {
        [
            self.length / 2.0 + self.border_strip,
            self.width / 2.0 + self.border_strip,
        ]
    }

    fn validate(&self) -> Result<(), SimError> {
        let d = self;
        let positive = [
            ("field length [m]", d.length),
            ("field width [m]", d.width),
            ("field line width [m]", d.line_width),
            ("goal width [m]", d.goal_width),
            ("goal height [m]", d.goal_height),
            ("goal depth [m]", d.goal_depth),
            ("goal post [m]", d.goal_post),
            ("goal area length [m]", d.goal_area_length),
            ("goal area width [m]", d.goal_area_width),
            ("penalty area length [m]", d.penalty_area_length),
            ("penalty area width [m]", d.penalty_area_width),
            ("penalty mark distance [m]", d.penalty_mark_distance),
            ("mark size [m]", d.mark_size),
            ("centre circle diameter [m]", d.centre_circle_diameter),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0 && value <= 100.0) {
                return Err(SimError::InvalidParameter {
                    name,
                    value,
                    reason: "positive, finite and at most 100 m",
                });
            }
        }
        if !(d.border_strip.is_finite() && (0.0..=20.0).contains(&d.border_strip)) {
            return Err(SimError::InvalidParameter {
                name: "border strip [m]",
                value: d.border_strip,
                reason: "0..=20 m",
            });
        }
        let inside = [
            ("goal width [m]", d.goal_width, d.width),
            ("goal area width [m]", d.goal_area_width, d.width),
            ("penalty area width [m]", d.penalty_area_width, d.width),
            (
                "penalty area length [m]",
                d.penalty_area_length,
                d.length / 2.0,
            ),
            (
                "goal area length [m]",
                d.goal_area_length,
                d.penalty_area_length,
            ),
            (
                "centre circle diameter [m]",
                d.centre_circle_diameter,
                d.width,
            ),
        ];
        for (name, value, bound) in inside {
            if value > bound {
                return Err(SimError::InvalidParameter {
                    name,
                    value,
                    reason: "within the field (the goal and areas narrower than the field, the goal area \
                             inside the penalty area, the centre circle inside the width)",
                });
            }
        }
        Ok(())
    }
}

/// A RoboCup field of artificial turf.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FieldOptions {
    /// The field's dimensions. Default [`FieldDimensions::KID_SIZE`].
    pub dimensions: FieldDimensions,
    /// Goals (posts, crossbar and nets as fixed colliders) at both ends. Default `false`.
    pub goals: bool,
    /// Coulomb friction of the turf (see [`TURF_FRICTION`]). Default 0.8.
    pub friction: f64,
}

impl Default for FieldOptions {
    fn default() -> Self {
        FieldOptions {
            dimensions: FieldDimensions::KID_SIZE,
            goals: false,
            friction: TURF_FRICTION,
        }
    }
}

/// What the robot stands on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum Ground {
    /// A flat, unbounded floor (the default): friction `contact.friction` (0.6), drawn as a grey 20 m slab.
    #[default]
    Floor,
    /// A RoboCup field of artificial turf, optionally with goals.
    Field(FieldOptions),
}

/// Rolling deceleration of a ball on the turf [m/s²]: 0.6, an **estimate** from the FIFA ball-roll test of
/// football turf. The test releases a size-5 ball down a 45° ramp from 1 m and asks for a roll of 4–10 m (the Penn
/// State Center for Sports Surface Research's ball-roll report, 2012; UNE-EN 12234 asks 5–12 m). A hollow ball
/// leaves the ramp at about `sqrt(2 g h / (1 + 2/3))` = 3.4 m/s, so the window is 0.6–1.5 m/s² of steady
/// deceleration; a KidSize carpet (short pile) plays fast, at the long-roll end: 0.6 m/s².
pub const TURF_ROLLING_DECELERATION: f64 = 0.6;

/// FIFA ball sizes: (size, radius [m], mass [kg]), as the Webots `RobocupSoccerBall` object gives them "according
/// to FIFA standards" (size 1: r 0.07 m, 0.205 kg, the ball of the RoboCup virtual KidSize world and the FIFA "mini
/// ball" of the 2026 rules' Small division; size 5: r 0.1125 m (circumference 0.707 m), 0.43 kg, FIFA's 0.68–0.70 m
/// and 0.41–0.45 kg).
pub const FIFA_BALLS: [(u8, f64, f64); 5] = [
    (1, 0.07, 0.205),
    (2, 0.085, 0.25),
    (3, 0.095, 0.31),
    (4, 0.1025, 0.37),
    (5, 0.1125, 0.43),
];

/// A ball: a hollow sphere (inertia ⅔ m r²), a rapier dynamic body that collides with the ground, the goals and
/// the robot's bodies.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BallOptions {
    /// Where it rests at reset, on the ground: x, y [m] (world = field frame).
    pub position: [f64; 2],
    /// Radius [m]. Default 0.07 (FIFA size 1, see [`FIFA_BALLS`]).
    pub radius: f64,
    /// Mass [kg]. Default 0.205.
    pub mass: f64,
    /// Steady deceleration of the ball rolling on the ground [m/s²] (see [`crate::ball`]). Default
    /// [`TURF_ROLLING_DECELERATION`], on the floor too.
    pub rolling_deceleration: f64,
    /// The ball's Coulomb friction (combined by average with the robot's bodies; the turf's `Max` rule gives the
    /// turf's against it). Default 0.6.
    pub friction: f64,
}

impl Default for BallOptions {
    fn default() -> Self {
        BallOptions::fifa_size(1, [0.0, 0.0]).expect("size 1 exists")
    }
}

impl BallOptions {
    /// The FIFA ball of `size` (1..=5, [`FIFA_BALLS`]) resting at `position` (x, y [m]); another size is
    /// [`SimError::InvalidParameter`].
    pub fn fifa_size(size: u8, position: [f64; 2]) -> Result<BallOptions, SimError> {
        let &(_, radius, mass) =
            FIFA_BALLS
                .iter()
                .find(|b| b.0 == size)
                .ok_or(SimError::InvalidParameter {
                    name: "ball size",
                    value: f64::from(size),
                    reason: "a FIFA ball size 1..=5",
                })?;
        Ok(BallOptions {
            position,
            radius,
            mass,
            rolling_deceleration: TURF_ROLLING_DECELERATION,
            friction: 0.6,
        })
    }

    /// The moment of inertia about any axis through the centre: a hollow sphere's ⅔ m r² [kg m²].
    pub fn inertia(&self) -> f64 {
        2.0 / 3.0 * self.mass * self.radius * self.radius
    }
}

/// The scene: the ground and an optional ball. The default is the flat floor without a ball.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SceneOptions {
    /// The ground. Default [`Ground::Floor`].
    pub ground: Ground,
    /// A ball, `None` (the default) for none.
    pub ball: Option<BallOptions>,
}

/// Half extent of the physics floor and of the turf's collider (a square) [m].
pub const GROUND_HALF_EXTENT: f64 = 50.0;

impl SceneOptions {
    /// The KidSize field (with goals if `goals`) and, if `ball` is `Some((x, y))`, a FIFA size-1 ball resting there.
    pub fn field(goals: bool, ball: Option<[f64; 2]>) -> SceneOptions {
        SceneOptions {
            ground: Ground::Field(FieldOptions {
                goals,
                ..FieldOptions::default()
            }),
            ball: ball.map(|p| BallOptions {
                position: p,
                ..BallOptions::default()
            }),
        }
    }

    /// The field, if the ground is one.
    pub fn field_options(&self) -> Option<&FieldOptions> {
        match &self.ground {
            Ground::Field(f) => Some(f),
            Ground::Floor => None,
        }
    }

    /// Checks the ranges: field dimensions, friction, the ball's size, mass, deceleration and that it starts on the
    /// ground (inside the carpet on a field).
    pub fn validate(&self) -> Result<(), SimError> {
        let p = crate::error::check_parameter;
        let mut half = [GROUND_HALF_EXTENT; 2];
        if let Ground::Field(f) = &self.ground {
            f.dimensions.validate()?;
            p(
                "turf friction",
                f.friction,
                f.friction.is_finite() && (0.0..=10.0).contains(&f.friction),
                "0..=10",
            )?;
            half = f.dimensions.carpet_half_extents();
        }
        if let Some(b) = &self.ball {
            p(
                "ball radius [m]",
                b.radius,
                b.radius.is_finite() && b.radius >= 0.01 && b.radius <= 1.0,
                "0.01..=1 m",
            )?;
            p(
                "ball mass [kg]",
                b.mass,
                b.mass.is_finite() && b.mass >= 0.001 && b.mass <= 100.0,
                "0.001..=100 kg",
            )?;
            p(
                "ball rolling deceleration [m/s^2]",
                b.rolling_deceleration,
                b.rolling_deceleration.is_finite()
                    && (0.0..=100.0).contains(&b.rolling_deceleration),
                "0..=100 m/s^2",
            )?;
            p(
                "ball friction",
                b.friction,
                b.friction.is_finite() && (0.0..=10.0).contains(&b.friction),
                "0..=10",
            )?;
            let names = ["ball x [m]", "ball y [m]"];
            for k in 0..2 {
                let v = b.position[k];
                if !v.is_finite() {
                    return Err(SimError::NotFinite {
                        what: format!("{} of the ball's start position", names[k]),
                        value: v,
                    });
                }
                p(
                    names[k],
                    v,
                    v.abs() <= half[k],
                    "on the ground: inside the field and its border strip (|x| <= length/2 + border, \
                     |y| <= width/2 + border), or within 50 m on the floor",
                )?;
            }
        }
        Ok(())
    }
}

/// One part of a goal: a box in the world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoalPart {
    /// What it is: `"post"`, `"crossbar"` or `"net"`.
    pub kind: &'static str,
    /// Centre [m], world frame.
    pub centre: [f64; 3],
    /// Edge lengths along x, y, z [m].
    pub size: [f64; 3],
}

/// Thickness of the goal nets' collider walls [m].
const NET_THICKNESS: f64 = 0.02;

/// The boxes of both goals: per goal two posts (their back faces on the goal line's outer edge, as FIFA places
/// them, inner faces `goal_width` apart, `goal_height + goal_post` tall), the crossbar on them (its lower face at
/// `goal_height`), and the net as three thin walls (back, two sides) and a roof over `goal_depth`.
pub fn goal_parts(d: &FieldDimensions) -> Vec<GoalPart> {
    let p = d.goal_post;
    let (hw, hh) = (d.goal_width / 2.0, d.goal_height);
    let mut out = Vec::new();
    for s in [1.0, -1.0] {
        let x_line = s * d.length / 2.0;
        let x_post = x_line - s * p / 2.0;
        for y in [hw + p / 2.0, -hw - p / 2.0] {
            out.push(GoalPart {
                kind: "post",
                centre: [x_post, y, (hh + p) / 2.0],
                size: [p, p, hh + p],
            });
        }
        out.push(GoalPart {
            kind: "crossbar",
            centre: [x_post, 0.0, hh + p / 2.0],
            size: [p, d.goal_width + 2.0 * p, p],
        });
        let x_mid = x_line + s * d.goal_depth / 2.0;
        out.push(GoalPart {
            kind: "net",
            centre: [
                x_line + s * (d.goal_depth + NET_THICKNESS / 2.0),
                0.0,
                hh / 2.0,
            ],
            size: [NET_THICKNESS, d.goal_width + 2.0 * p, hh],
        });
        for y in [hw + p / 2.0, -hw - p / 2.0] {
            out.push(GoalPart {
                kind: "net",
                centre: [x_mid, y, hh / 2.0],
                size: [d.goal_depth, NET_THICKNESS, hh],
            });
        }
        out.push(GoalPart {
            kind: "net",
            centre: [x_mid, 0.0, hh + NET_THICKNESS / 2.0],
            size: [d.goal_depth, d.goal_width + 2.0 * p, NET_THICKNESS],
        });
    }
    out
}

/// Inserts both goals' parts ([`goal_parts`]) as fixed colliders on the ground's body `ground` (in the floor's
/// collision group: the robot and the ball meet them).
pub(crate) fn insert_goals(
    physics: &mut rapier3d_f64::prelude::PhysicsWorld,
    f: &FieldOptions,
    ground: rapier3d_f64::prelude::RigidBodyHandle,
) -> Vec<rapier3d_f64::prelude::ColliderHandle> {
    use rapier3d_f64::prelude::*;
    // The ground body sits at z = -0.5: the parts' world centres relative to it.
    let ground_z = physics.bodies[ground].translation().z;
    goal_parts(&f.dimensions)
        .iter()
        .map(|g| {
            let col = ColliderBuilder::cuboid(g.size[0] / 2.0, g.size[1] / 2.0, g.size[2] / 2.0)
                .translation(Vector::new(
                    g.centre[0],
                    g.centre[1],
                    g.centre[2] - ground_z,
                ))
                .friction(0.5)
                .restitution(0.0)
                .collision_groups(crate::world::environment_groups())
                .build();
            physics
                .colliders
                .insert_with_parent(col, ground, &mut physics.bodies)
        })
        .collect()
}

/// The field's markings as flat boxes in the world frame: (centre x, y [m], length along x, width along y [m],
/// rotation about z [rad]). Lines are drawn only (they do not collide). The centre circle is 48 chords.
pub fn line_segments(d: &FieldDimensions) -> Vec<([f64; 2], [f64; 2], f64)> {
    let w = d.line_width;
    let (hl, hwid) = (d.length / 2.0, d.width / 2.0);
    let mut out: Vec<([f64; 2], [f64; 2], f64)> = Vec::new();
    // Touchlines and goal lines: their outer edges on the field's boundary.
    for s in [1.0, -1.0] {
        out.push(([0.0, s * (hwid - w / 2.0)], [d.length, w], 0.0));
        out.push(([s * (hl - w / 2.0), 0.0], [w, d.width], 0.0));
    }
    // Halfway line.
    out.push(([0.0, 0.0], [w, d.width], 0.0));
    // Goal and penalty areas: two lines at right angles to the goal line and one parallel to it.
    for (len, wid) in [
        (d.goal_area_length, d.goal_area_width),
        (d.penalty_area_length, d.penalty_area_width),
    ] {
        for s in [1.0, -1.0] {
            let x_front = s * (hl - len + w / 2.0);
            out.push(([x_front, 0.0], [w, wid], 0.0));
            for y in [wid / 2.0 - w / 2.0, -wid / 2.0 + w / 2.0] {
                out.push(([s * (hl - len / 2.0), y], [len, w], 0.0));
            }
        }
    }
    // Penalty marks (a cross of two bars) and the centre mark.
    for x in [
        hl - d.penalty_mark_distance,
        -(hl - d.penalty_mark_distance),
        0.0,
    ] {
        out.push(([x, 0.0], [d.mark_size, w], 0.0));
        out.push(([x, 0.0], [w, d.mark_size], 0.0));
    }
    // Centre circle: chords at the line's mid radius.
    let n = 48;
    let r = d.centre_circle_diameter / 2.0 - w / 2.0;
    let chord = 2.0 * r * (std::f64::consts::PI / n as f64).sin() * 1.02;
    for k in 0..n {
        let a = (k as f64 + 0.5) * std::f64::consts::TAU / n as f64;
        out.push(([r * a.cos(), r * a.sin()], [w, chord], a));
    }
    out
}
