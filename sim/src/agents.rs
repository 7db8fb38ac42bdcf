//! Non-ego agents. Each follows a scripted trajectory that depends on nothing but its own
//! parameters — not on the ego, not on other agents — so removing one agent changes nothing
//! else in the world and the counterfactual "the same world without agent k" is well defined.
//! Trajectories are sampled once on the planner's time grid.

use causeway_core::{Category, TrackId};

use crate::appearance::Rgb;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Car,
    Suv,
    Bus,
    Adult,
    Child,
}

impl Kind {
    pub fn category(self) -> Category {
        match self {
            Kind::Car | Kind::Suv | Kind::Bus => Category::Vehicle,
            Kind::Adult | Kind::Child => Category::Pedestrian,
        }
    }
    pub fn is_vehicle(self) -> bool {
        self.category() == Category::Vehicle
    }
}

/// What the scenario builder meant an agent to be; used only to check the simulated labels
/// against the intent, never by the planner.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Cause,
    Distractor,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    pub speed: f64,
}

/// A phase of a speed profile: from `at_s` on, approach `target` at `accel` (m/s², > 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedPhase {
    pub at_s: f64,
    pub target: f64,
    pub accel: f64,
}

/// A straight-line motion: start pose, initial speed, speed phases and an optional travel
/// limit after which the agent stands still (a pedestrian who reached the far sidewalk).
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    pub speed: f64,
    pub phases: Vec<SpeedPhase>,
    pub max_travel_m: Option<f64>,
}

impl Motion {
    pub fn stationary(x: f64, y: f64, heading: f64) -> Self {
        Self {
            x,
            y,
            heading,
            speed: 0.0,
            phases: Vec::new(),
            max_travel_m: None,
        }
    }
    pub fn constant(x: f64, y: f64, heading: f64, speed: f64) -> Self {
        Self {
            x,
            y,
            heading,
            speed,
            phases: Vec::new(),
            max_travel_m: None,
        }
    }

    /// Samples the motion at `steps` instants `k·dt` (exact per-step integration).
    pub fn sample(&self, dt: f64, steps: usize) -> Trajectory {
        let (c, s) = (self.heading.cos(), self.heading.sin());
        let mut travelled = 0.0;
        let mut v = self.speed;
        let mut poses = Vec::with_capacity(steps);
        for k in 0..steps {
            let t = k as f64 * dt;
            let limit_reached = self.max_travel_m.is_some_and(|m| travelled >= m);
            let shown_speed = if limit_reached { 0.0 } else { v };
            poses.push(Pose {
                x: self.x + c * travelled,
                y: self.y + s * travelled,
                heading: self.heading,
                speed: shown_speed,
            });
            if let Some(phase) = self.phases.iter().rev().find(|p| t >= p.at_s) {
                let dv = (phase.target - v).clamp(-phase.accel * dt, phase.accel * dt);
                v = (v + dv).max(0.0);
            }
            if !limit_reached {
                travelled += v * dt;
                if let Some(m) = self.max_travel_m {
                    travelled = travelled.min(m);
                }
            }
        }
        Trajectory { poses }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub poses: Vec<Pose>,
}

impl Trajectory {
    /// The pose at step `k`, holding the last pose beyond the sampled range.
    pub fn at(&self, k: usize) -> Pose {
        let i = k.min(self.poses.len().saturating_sub(1));
        self.poses.get(i).copied().unwrap_or(Pose {
            x: 0.0,
            y: 0.0,
            heading: 0.0,
            speed: 0.0,
        })
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Agent {
    pub id: TrackId,
    pub kind: Kind,
    pub role: Role,
    pub length: f64,
    pub width: f64,
    pub height: f64,
    /// Body colour (vehicles) or upper clothing (pedestrians).
    pub colour: Rgb,
    /// Lower clothing (pedestrians) or trim (vehicles).
    pub colour2: Rgb,
    pub skin: Rgb,
    /// Per-agent walking phase offset, so a group does not move in lockstep.
    pub gait_phase: f64,
    pub hazard_lights: bool,
    pub trajectory: Trajectory,
}

impl Agent {
    pub fn category(&self) -> Category {
        self.kind.category()
    }

    /// The axis-aligned box around the agent's footprint at step `k`, inflated by `margin`:
    /// `(x_min, x_max, y_min, y_max)`.
    pub fn footprint_aabb(&self, k: usize, margin: f64) -> (f64, f64, f64, f64) {
        let p = self.trajectory.at(k);
        footprint_aabb(p, self.length, self.width, margin)
    }
}

pub fn footprint_aabb(p: Pose, length: f64, width: f64, margin: f64) -> (f64, f64, f64, f64) {
    let (c, s) = (p.heading.cos().abs(), p.heading.sin().abs());
    let hx = 0.5 * (length * c + width * s) + margin;
    let hy = 0.5 * (length * s + width * c) + margin;
    (p.x - hx, p.x + hx, p.y - hy, p.y + hy)
}
