//! Non-ego agents. Most follow a scripted trajectory that depends on nothing but its own
//! parameters; a few *react* ([`Reaction`]): a pedestrian waiting at a zebra who starts to
//! cross once the ego has stopped for them, a car without right of way that brakes to its
//! give-way line and goes once the ego has passed, and a lead car that stops for a walker
//! crossing in front of it (the chain scenario: the ego stops behind the lead, the walker is
//! the cause). Removing one agent therefore changes the rest of the world only through the
//! ego or through an agent that reacts to it — and the planner re-simulates every reactive
//! agent with the ego ([`crate::ego::simulate`]), which keeps the counterfactual "the same
//! world without agent k" exact. Scripted trajectories are sampled once on the planner's time
//! grid; reactive ones are realised by the planner run.

use causeway_core::{Category, TrackId};

use crate::appearance::Rgb;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Car,
    Suv,
    Bus,
    Adult,
    Child,
    Cyclist,
}

impl Kind {
    pub fn category(self) -> Category {
        match self {
            Kind::Car | Kind::Suv | Kind::Bus => Category::Vehicle,
            Kind::Adult | Kind::Child => Category::Pedestrian,
            Kind::Cyclist => Category::Cyclist,
        }
    }
    pub fn is_vehicle(self) -> bool {
        self.category() == Category::Vehicle
    }
    pub fn is_pedestrian(self) -> bool {
        self.category() == Category::Pedestrian
    }
}

/// How an agent responds to what it sees. Every reaction reads only *current* states (the
/// ego's, or one scripted agent's pose), never anyone's future.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reaction {
    /// Follows [`Agent::trajectory`] whatever the ego does.
    Scripted,
    /// Stands at its start pose (at a zebra's kerb, facing the road; or, in benchmark v3, a
    /// signalling car at a junction, with the ego's stop line as `zebra_x0`) and moves along
    /// its heading at `speed` for `travel` metres once the ego has stopped before the zebra
    /// (speed < 0.5 m/s, front behind `zebra_x0`), once the ego's rear has passed `zebra_x1`,
    /// or at `give_up_s` at the latest. `dwell_s` is how long the ego must have been
    /// waiting first (0 for a pedestrian; in v3 a signalling car waits out the traffic of its
    /// own street before it turns, so its pull-out comes after the labelled clip).
    CrossWhenEgoStops {
        speed: f64,
        travel: f64,
        zebra_x0: f64,
        zebra_x1: f64,
        give_up_s: f64,
        dwell_s: f64,
    },
    /// Drives along its heading at `speed`; brakes at `decel` to stand with its front
    /// `stop_travel` metres from its start (its give-way line) and waits there until the ego's
    /// rear has passed `clear_x` (the far side of the conflict area); then drives on,
    /// accelerating at 2 m/s².
    YieldToEgo {
        speed: f64,
        decel: f64,
        stop_travel: f64,
        clear_x: f64,
    },
    /// Drives along the ego's lane (heading 0, centred on `lane_y`) at `speed` and stops for
    /// agent `yield_to` (a walker) while that walker is on its lane or about to step onto it
    /// ahead of it: it brakes at up to `decel` to stand [`WALKER_STANDOFF_M`] short of the
    /// walker, waits while they are in the lane and drives on (2 m/s²) once they are clear.
    /// The walker must be scripted, so the lead reads its pose at the same step whatever the
    /// order of integration.
    StopForWalker {
        speed: f64,
        decel: f64,
        yield_to: usize,
        lane_y: f64,
    },
}

/// How far short of a crossing walker a [`Reaction::StopForWalker`] lead stands, metres.
pub const WALKER_STANDOFF_M: f64 = 3.0;
/// Half the lane a [`Reaction::StopForWalker`] lead keeps clear, metres (half a 3.5 m lane
/// plus a pedestrian margin).
const LEAD_HALF_BAND_M: f64 = 2.3;

impl Reaction {
    /// The agent this reaction watches besides the ego, if any.
    pub fn watches(&self) -> Option<usize> {
        match self {
            Reaction::StopForWalker { yield_to, .. } => Some(*yield_to),
            _ => None,
        }
    }

    /// The same reaction with its watched agent's index mapped by `map` (agents are shuffled
    /// after a scenario is built).
    pub fn remapped(self, map: &[usize]) -> Self {
        match self {
            Reaction::StopForWalker {
                speed,
                decel,
                yield_to,
                lane_y,
            } => Reaction::StopForWalker {
                speed,
                decel,
                yield_to: map[yield_to],
                lane_y,
            },
            other => other,
        }
    }
}

/// The mutable state of a reactive agent during a planner run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReactiveState {
    pub travelled: f64,
    pub speed: f64,
    pub released: bool,
    /// Seconds the ego has been waiting before the zebra or line ([`Reaction::CrossWhenEgoStops`]).
    pub waited_s: f64,
}

impl ReactiveState {
    pub fn start(reaction: &Reaction) -> Self {
        let speed = match reaction {
            Reaction::YieldToEgo { speed, .. } | Reaction::StopForWalker { speed, .. } => *speed,
            _ => 0.0,
        };
        Self {
            travelled: 0.0,
            speed,
            released: false,
            waited_s: 0.0,
        }
    }

    /// Advances agent `me` one step of `dt` given the ego's rear axle `ego_x`, speed and time
    /// `t`, and the other agents' current poses (`None` for a removed one). Returns `true`
    /// when the agent it watches ([`Reaction::watches`]) made it brake or wait.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        me: &Agent,
        ego_x: f64,
        ego_speed: f64,
        t: f64,
        dt: f64,
        others: &[Option<Pose>],
        widths: &[f64],
    ) -> bool {
        let ego_front = ego_x + crate::ego::EGO_FRONT;
        let ego_rear = ego_x - crate::ego::EGO_REAR;
        match me.reaction {
            Reaction::Scripted => false,
            Reaction::CrossWhenEgoStops {
                speed,
                travel,
                zebra_x0,
                zebra_x1,
                give_up_s,
                dwell_s,
            } => {
                let ego_waits =
                    ego_speed < 0.5 && ego_front < zebra_x0 + 0.3 && ego_front > zebra_x0 - 30.0;
                if ego_waits {
                    self.waited_s += dt;
                }
                // With `dwell_s` = 0 (pedestrians, v2) this is "the ego waits", as before round 2.
                let waited_enough = ego_waits && self.waited_s >= dwell_s;
                if waited_enough || ego_rear > zebra_x1 || t >= give_up_s {
                    self.released = true;
                }
                if self.released && self.travelled < travel {
                    self.speed = (self.speed + 1.5 * dt).min(speed);
                    self.travelled = (self.travelled + self.speed * dt).min(travel);
                } else {
                    self.speed = 0.0;
                }
                false
            }
            Reaction::YieldToEgo {
                speed,
                decel,
                stop_travel,
                clear_x,
            } => {
                if ego_rear > clear_x {
                    self.released = true;
                }
                let remaining = stop_travel - self.travelled;
                let v = self.speed;
                let target = if self.released || remaining < -0.5 {
                    speed
                } else if remaining <= v * v / (2.0 * decel) + v * dt {
                    0.0
                } else {
                    speed
                };
                let dv = if target < v {
                    // Brake exactly onto the line: the needed deceleration, capped.
                    let need = if remaining > 0.05 {
                        v * v / (2.0 * remaining)
                    } else {
                        decel * 2.0
                    };
                    -(need.min(decel * 1.5) * dt).min(v)
                } else {
                    (2.0 * dt).min(target - v)
                };
                self.speed = (v + dv).max(0.0);
                if !self.released && remaining <= 0.0 {
                    self.speed = 0.0;
                }
                let mut step = self.speed * dt;
                if !self.released {
                    step = step.min(remaining.max(0.0));
                }
                self.travelled += step;
                false
            }
            Reaction::StopForWalker {
                speed,
                decel,
                yield_to,
                lane_y,
            } => {
                let front = me.trajectory.at(0).x + self.travelled + me.length / 2.0;
                let v = self.speed;
                // The walker is in the way while on the lane (their body within the band), or
                // about to step onto it: within 1.5 m of it and walking towards it.
                let room = others.get(yield_to).copied().flatten().and_then(|q| {
                    let half = widths.get(yield_to).copied().unwrap_or(0.5) / 2.0;
                    let dy = q.y - lane_y;
                    let on_lane = dy.abs() - half < LEAD_HALF_BAND_M;
                    let towards = dy * q.heading.sin() < 0.0 && q.speed > 0.1;
                    let about_to = towards && dy.abs() - half < LEAD_HALF_BAND_M + 1.5;
                    let ahead = q.x - front;
                    ((on_lane || about_to) && ahead > -0.5 && ahead < 40.0)
                        .then_some(ahead - WALKER_STANDOFF_M)
                });
                // `released` marks "braking for the walker" here.
                let dv = match room {
                    Some(room) if room <= 0.3 || (v < 0.5 && room < 15.0) => -v,
                    Some(room) => {
                        // A driver holds speed until stopping needs half their braking,
                        // then brakes firmly (at least 60 % of it) to stand short of the
                        // walker.
                        let need = v * v / (2.0 * room);
                        if need >= 0.5 * decel || self.released {
                            self.released = true;
                            -(need.max(0.6 * decel).min(8.0) * dt).min(v)
                        } else {
                            (2.0 * dt).min(speed - v).max(0.0)
                        }
                    }
                    None => {
                        self.released = false;
                        (2.0 * dt).min(speed - v).max(0.0)
                    }
                };
                self.speed = (v + dv).max(0.0);
                self.travelled += self.speed * dt;
                room.is_some() && (dv < 0.0 || self.speed < 0.5)
            }
        }
    }

    /// The pose this state puts the agent in, from its start pose.
    pub fn pose(&self, start: Pose) -> Pose {
        let (c, s) = (start.heading.cos(), start.heading.sin());
        Pose {
            x: start.x + c * self.travelled,
            y: start.y + s * self.travelled,
            heading: start.heading,
            speed: self.speed,
        }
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
    /// Drives at `speed` and brakes at `decel` to stand still after exactly `stop_travel`
    /// metres (a queue's lead stopping at a line), then stays there.
    pub fn stop_after(
        x: f64,
        y: f64,
        heading: f64,
        speed: f64,
        stop_travel: f64,
        decel: f64,
    ) -> Self {
        let braking = speed * speed / (2.0 * decel);
        let at_s = ((stop_travel - braking) / speed.max(0.1)).max(0.0);
        Self {
            x,
            y,
            heading,
            speed,
            phases: vec![SpeedPhase {
                at_s,
                target: 0.0,
                accel: decel,
            }],
            max_travel_m: Some(stop_travel),
        }
    }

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

/// When a vehicle's brake lamps are lit. Benchmark v2 lit them only on a vehicle that
/// stands *after having driven*, so a queue's cars (standing from the start) were dark and the
/// congestion lead always lit: a lamp alone named the cause. v3 applies one rule to every
/// vehicle with a driver and keeps parked ones dark.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lamps {
    /// v2: lit while decelerating, or standing after having driven.
    AfterDriving,
    /// v3, a vehicle with a driver: lit while decelerating or standing (foot on the brake).
    Driver,
    /// v3, a parked vehicle (no driver): never lit.
    Parked,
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
    /// Which rule lights this vehicle's brake lamps ([`Lamps`]).
    pub lamps: Lamps,
    /// A turn signal lit on the vehicle's left-front corner and side (benchmark v3): its
    /// driver is about to pull out; the planner reads it as visible intent.
    pub turn_signal: bool,
    /// A pedestrian drawn with the cues of which way they face (benchmark v3): a backpack on
    /// the back and hair on the back of the head, so facing the road (seen side-on) and
    /// facing along the sidewalk (seen front or back) differ in more than a few pixels.
    pub facing_cue: bool,
    /// For a reactive agent, only its first pose (the start) is read by the planner; after
    /// the factual run [`crate::clip`] stores the realised trajectory here.
    pub trajectory: Trajectory,
    pub reaction: Reaction,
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
