//! The soccer field: its figures, the static bodies (walls, goal boxes) and the ball.
//!
//! The figures are chosen for a 0.64 m robot that walks at about 0.3 m/s (see [`FieldSpec`]'s
//! default): a field it crosses in 20 s, goals about 2.5 robot heights wide, a ball a little
//! smaller than its foot is long. World frame: the field's centre at the origin, x along the
//! length (robot 0 attacks the +x goal, robot 1 the −x goal), z up, the ground at z = 0.

use rapier3d::prelude::*;

use crate::robot::SCENE_GROUP;

/// The field's figures, m and kg.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldSpec {
    /// Inside length between the end lines (x), m.
    pub length: f64,
    /// Inside width between the side walls (y), m.
    pub width: f64,
    /// Goal mouth width, m.
    pub goal_width: f64,
    /// Goal depth behind the end line, m.
    pub goal_depth: f64,
    /// Wall height, m (low: they keep the ball in, not the robots).
    pub wall_height: f64,
    /// Ball radius, m.
    pub ball_radius: f64,
    /// Ball mass, kg.
    pub ball_mass: f64,
    /// Ball linear and angular damping, 1/s: rapier has no rolling resistance, so damping
    /// stands in for it (a ball set rolling at 1 m/s stops after 2.0 m, `tests/field.rs`).
    pub ball_linear_damping: f64,
    pub ball_angular_damping: f64,
    /// Ball restitution (bounces off walls and feet).
    pub ball_restitution: f64,
    /// Ball friction (grip on the ground: it rolls rather than slides).
    pub ball_friction: f64,
}

impl Default for FieldSpec {
    /// 6 m × 4 m inside low walls, goals 1.5 m × 0.6 m deep, a 0.07 m, 0.2 kg ball.
    ///
    /// Why: the robot is 0.64 m tall and walks 0.3 m/s (docs/sources.md §9), so 6 m is a 20 s run end
    /// to end — long enough for play, short enough that a 60 s trial has time to score. A 1.5 m
    /// goal is 7× the robot's stance width: scoring takes aim but not precision it lacks. The
    /// ball's 0.14 m diameter is below the robot's knee and about its foot's length (0.16 m), so
    /// a step kicks it; 0.2 kg is a light foam-core ball, the robot's 9.9 kg moves it easily.
    /// Linear damping 0.3 is the reference probe's (docs/sources.md §9); its angular 1.0 stopped a
    /// 1 m/s ball within 1.45 m, short for a 6 m field, so 0.5 here (2.0 m).
    fn default() -> Self {
        Self {
            length: 6.0,
            width: 4.0,
            goal_width: 1.5,
            goal_depth: 0.6,
            wall_height: 0.25,
            ball_radius: 0.07,
            ball_mass: 0.2,
            ball_linear_damping: 0.3,
            ball_angular_damping: 0.5,
            ball_restitution: 0.5,
            ball_friction: 0.5,
        }
    }
}

/// One of the two goals.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GoalSide {
    /// The goal at −x (robot 1 attacks it, robot 0 defends it).
    West,
    /// The goal at +x (robot 0 attacks it).
    East,
}

impl GoalSide {
    /// The goal robot `index` attacks: robot 0 the east goal, robot 1 the west.
    pub fn attacked_by(index: usize) -> Self {
        if index.is_multiple_of(2) {
            GoalSide::East
        } else {
            GoalSide::West
        }
    }

    /// The robot that scores by putting the ball in this goal.
    pub fn scorer(self) -> usize {
        match self {
            GoalSide::East => 0,
            GoalSide::West => 1,
        }
    }

    /// +1 for east, −1 for west.
    pub fn sign(self) -> f64 {
        match self {
            GoalSide::East => 1.0,
            GoalSide::West => -1.0,
        }
    }

    pub fn other(self) -> Self {
        match self {
            GoalSide::East => GoalSide::West,
            GoalSide::West => GoalSide::East,
        }
    }
}

/// The four corners, named by compass quadrant (north = +y, east = +x).
pub const CORNERS: [(&str, [f64; 2]); 4] = [
    ("north-east", [1.0, 1.0]),
    ("north-west", [-1.0, 1.0]),
    ("south-west", [-1.0, -1.0]),
    ("south-east", [1.0, -1.0]),
];

impl FieldSpec {
    /// Checks the figures make a field (positive, the goal narrower than the field, the ball
    /// smaller than the goal).
    pub fn validate(&self) -> Result<(), String> {
        let all = [
            ("length", self.length),
            ("width", self.width),
            ("goal_width", self.goal_width),
            ("goal_depth", self.goal_depth),
            ("wall_height", self.wall_height),
            ("ball_radius", self.ball_radius),
            ("ball_mass", self.ball_mass),
        ];
        if let Some((name, v)) = all.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
            return Err(format!("field {name} = {v} must be finite and > 0"));
        }
        if self.goal_width >= self.width {
            return Err(format!(
                "goal width {} must be below the field width {}",
                self.goal_width, self.width
            ));
        }
        if 2.0 * self.ball_radius >= self.goal_width.min(self.goal_depth) {
            return Err(format!(
                "ball diameter {} does not fit the goal",
                2.0 * self.ball_radius
            ));
        }
        Ok(())
    }

    /// Centre of a goal's mouth (on the end line), m.
    pub fn goal_centre(&self, side: GoalSide) -> [f64; 2] {
        [side.sign() * self.length / 2.0, 0.0]
    }

    /// The goal the ball is wholly inside (all of it past the end line, within the mouth), if any.
    pub fn goal_containing(&self, ball: [f64; 3]) -> Option<GoalSide> {
        let [x, y, _] = ball;
        let r = self.ball_radius;
        let inside_mouth = y.abs() + r <= self.goal_width / 2.0;
        let half = self.length / 2.0;
        if !inside_mouth {
            None
        } else if x - r >= half {
            Some(GoalSide::East)
        } else if x + r <= -half {
            Some(GoalSide::West)
        } else {
            None
        }
    }

    /// A point `inset` m inside corner `sign` (one of [`CORNERS`]' sign pairs).
    pub fn corner(&self, sign: [f64; 2], inset: f64) -> [f64; 2] {
        [
            sign[0] * (self.length / 2.0 - inset),
            sign[1] * (self.width / 2.0 - inset),
        ]
    }

    /// Distance from a ground point inside the field to the nearest wall line (side or end; the
    /// goal mouths are not told apart, so it is negative inside a goal), m.
    pub fn distance_to_walls(&self, xy: [f64; 2]) -> f64 {
        (self.length / 2.0 - xy[0].abs()).min(self.width / 2.0 - xy[1].abs())
    }

    /// Whether a ground point lies inside the walls, `margin` m in from them.
    pub fn contains(&self, xy: [f64; 2], margin: f64) -> bool {
        xy[0].abs() <= self.length / 2.0 - margin && xy[1].abs() <= self.width / 2.0 - margin
    }
}

/// Distance between two ground points, m.
pub fn ground_distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Wall thickness, m.
const WALL: f64 = 0.1;

/// Inserts the walls and goal boxes (fixed) and the ball (dynamic, at the centre); returns the
/// ball's body.
pub fn insert_field(
    spec: &FieldSpec,
    friction: f64,
    bodies: &mut RigidBodySet,
    colliders: &mut ColliderSet,
) -> RigidBodyHandle {
    let scene = InteractionGroups::new(SCENE_GROUP, Group::ALL, InteractionTestMode::And);
    let h = spec.wall_height / 2.0;
    let mut wall = |centre: [f64; 2], half: [f64; 2]| {
        let c = ColliderBuilder::cuboid(half[0] as Real, half[1] as Real, h as Real)
            .translation(Vector::new(centre[0] as Real, centre[1] as Real, h as Real))
            .friction(friction as Real)
            .restitution(0.3)
            .collision_groups(scene)
            .build();
        colliders.insert(c);
    };
    let (hl, hw, t) = (spec.length / 2.0, spec.width / 2.0, WALL / 2.0);
    // Side walls, full length plus the corners.
    for s in [-1.0, 1.0] {
        wall([0.0, s * (hw + t)], [hl + WALL, t]);
    }
    // End walls, each split around its goal mouth.
    let mouth = spec.goal_width / 2.0;
    let segment = (hw - mouth) / 2.0;
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            wall([sx * (hl + t), sy * (mouth + segment)], [t, segment]);
        }
        // The goal box: back wall and two side walls.
        let d = spec.goal_depth;
        wall([sx * (hl + d + t), 0.0], [t, mouth + WALL]);
        for sy in [-1.0, 1.0] {
            wall([sx * (hl + d / 2.0), sy * (mouth + t)], [d / 2.0, t]);
        }
    }

    let r = spec.ball_radius as Real;
    let ball = RigidBodyBuilder::dynamic()
        .translation(Vector::new(0.0, 0.0, r))
        .linear_damping(spec.ball_linear_damping as Real)
        .angular_damping(spec.ball_angular_damping as Real)
        .can_sleep(false)
        .build();
    let ball = bodies.insert(ball);
    let volume = 4.0 / 3.0 * std::f64::consts::PI * spec.ball_radius.powi(3);
    let collider = ColliderBuilder::ball(r)
        .density((spec.ball_mass / volume) as Real)
        .friction(spec.ball_friction as Real)
        .restitution(spec.ball_restitution as Real)
        .collision_groups(scene)
        .build();
    colliders.insert_with_parent(collider, ball, bodies);
    ball
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn goal_needs_the_whole_ball_past_the_line_inside_the_mouth() {
        let f = FieldSpec::default();
        let r = f.ball_radius;
        assert_eq!(f.goal_containing([3.0 + r, 0.0, r]), Some(GoalSide::East));
        assert_eq!(f.goal_containing([3.0 + r - 0.01, 0.0, r]), None);
        assert_eq!(f.goal_containing([-3.0 - r, 0.5, r]), Some(GoalSide::West));
        assert_eq!(f.goal_containing([-3.2, 0.75 - r + 0.01, r]), None);
        assert_eq!(f.goal_containing([0.0, 0.0, r]), None);
    }

    #[test]
    fn sides_and_corners() {
        let f = FieldSpec::default();
        assert_eq!(GoalSide::attacked_by(0), GoalSide::East);
        assert_eq!(GoalSide::attacked_by(1), GoalSide::West);
        assert_eq!(GoalSide::East.scorer(), 0);
        assert_eq!(f.goal_centre(GoalSide::West), [-3.0, 0.0]);
        assert_eq!(f.corner([1.0, -1.0], 0.3), [2.7, -1.7]);
        assert!(f.contains([2.7, -1.7], 0.2));
        assert!(!f.contains([2.9, 0.0], 0.2));
        assert!(f.validate().is_ok());
        let bad = FieldSpec {
            goal_width: 5.0,
            ..f
        };
        assert!(bad.validate().unwrap_err().contains("goal width"));
    }
}
