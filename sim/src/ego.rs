//! The reactive ego planner: a driver who acts on what they *perceive* and on the rules of
//! the road, never on anyone's scripted future.
//!
//! Why it is shaped so (benchmark v2): a planner that reads the agents' scripted footprints
//! over a horizon is an oracle time-to-collision rule, and then a constant-velocity TTC
//! baseline simply rebuilds it. This planner instead
//! - **sees** only agents in its line of sight (a 2D ray test from the camera against other
//!   vehicles tall enough to hide them and against buildings) and remembers an agent it lost
//!   sight of for [`MEMORY_S`], extrapolating it at constant velocity;
//! - **predicts** an agent from its current perceived position and velocity (constant
//!   velocity over the yield horizon), plus *visible intent*: a pedestrian standing at a
//!   zebra's kerb facing the road is about to cross, a pedestrian on the sidewalk elsewhere
//!   is not, a vehicle that must give way and can still stop comfortably will, and (benchmark
//!   v3) a car waiting on the cross street with priority and its turn signal on is about to
//!   pull out, the same car without one is not;
//! - **knows right of way**: at an uncontrolled junction traffic from the right has
//!   priority (the ego yields to it; traffic from the left yields to the ego), a green light
//!   gives the ego priority over all cross traffic, a stop sign takes it away; red lights and
//!   stop signs stop the ego at its line;
//! - passes a stationary vehicle in its lane only when it looks double-parked (never seen
//!   moving, not queued behind another vehicle or at a junction), so a queue is waited in.
//!
//! Longitudinal control is the Intelligent Driver Model (Treiber): the acceleration is the
//! minimum over a free-road term and one IDM interaction term per constraint. Reactive agents
//! ([`crate::agents::Reaction`]) are integrated here, after the ego, from the ego's state and
//! the current poses of the agents they watch, so a re-simulation without some agent re-runs
//! them too and counterfactuals stay exact. An agent watched by a reactive agent that braked
//! for it counts as an influencer (it acts on the ego through that agent).
//!
//! The per-step behaviour label comes from the planner's own state, so it is exact. The ego
//! *starts* to react (`stop`) when a constraint makes it brake (deceleration ≥
//! `reaction_threshold`), holds it standing, or makes it deviate; it *stays* in `stop` while a
//! constraint still takes at least `reaction_threshold` off its free-road acceleration. Plain
//! car following at a steady speed is `go`. The planner records which agents ever produced a
//! constraint, blocked a pass or hid a relevant agent: removing an agent that did none of
//! these cannot change the ego's run, which makes most counterfactuals free.

use crate::agents::{Agent, Pose, Reaction, ReactiveState, Trajectory, footprint_aabb};
use crate::render::segment_hits_rect;
use crate::world::{CROSSWALK_DEPTH, Control, LightState, World};

/// Rear axle to front bumper and to rear bumper, metres; the ego's width.
pub const EGO_FRONT: f64 = 3.7;
pub const EGO_REAR: f64 = 0.9;
pub const EGO_WIDTH: f64 = 1.85;
/// The camera (the driver's eye) ahead of the rear axle, metres.
const EYE_FORWARD: f64 = 1.6;
/// Lateral safety margin of the swept path, metres (added to half the ego width).
const PATH_MARGIN: f64 = 0.3;
pub const PEDESTRIAN_MARGIN: f64 = 0.5;
/// Hardest braking the planner will use, m/s².
const MAX_BRAKE: f64 = 7.0;
const PASS_SPEED: f64 = 5.5;
const LATERAL_SPEED: f64 = 1.0;
/// Seconds the ego must stand at a stop sign before going on.
const STOP_SIGN_DWELL_S: f64 = 1.0;
/// The planner ignores traffic control beyond this distance.
const CONTROL_RANGE_M: f64 = 80.0;
/// Traffic control is heeded from the comfortable stopping distance plus this margin, metres.
const CONTROL_MARGIN_M: f64 = 15.0;
/// How long an agent that went out of sight is still accounted for, seconds.
pub const MEMORY_S: f64 = 2.0;
/// A vehicle that must give way is trusted to do so while it can stop at its line with at
/// most this deceleration, m/s².
pub const TRUSTED_YIELD_DECEL: f64 = 3.0;
/// How far beyond the curb a pedestrian may stand and still be "at the kerb", metres.
pub const KERB_REACH_M: f64 = 1.0;
/// Perception range ahead, metres.
const SIGHT_M: f64 = 120.0;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EgoParams {
    pub desired_speed: f64,
    pub initial_speed: f64,
    pub max_accel: f64,
    pub comfortable_decel: f64,
    /// The deceleration a driver brakes with to stop at a point (a line, a crossing, a
    /// waiting pedestrian): they hold speed until stopping needs this much, then brake.
    pub stop_decel: f64,
    pub time_gap: f64,
    pub min_gap: f64,
    pub yield_horizon_s: f64,
    pub reaction_threshold: f64,
}

/// What bound the ego's acceleration in a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Binding {
    Free,
    Agent(usize),
    Control,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EgoStep {
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    pub speed: f64,
    pub yaw_rate: f64,
    pub reacting: bool,
    pub binding: Binding,
}

#[derive(Debug, Clone, PartialEq)]
pub struct EgoRun {
    pub steps: Vec<EgoStep>,
    /// `influencers[i]`: agent `i` produced a constraint, blocked a pass or hid a relevant
    /// agent in some step.
    pub influencers: Vec<bool>,
    /// The realised trajectory of every reactive agent (`None` for scripted ones).
    pub realised: Vec<Option<Trajectory>>,
}

struct Constraint {
    accel: f64,
    binding: Binding,
}

/// IDM's interaction term behind a lead (braking term with the driver's stopping
/// deceleration, so closing in on a slower lead is not braked for 80 m early).
fn idm_interaction(p: &EgoParams, v: f64, gap: f64, dv: f64) -> f64 {
    let s_star = p.min_gap
        + (v * p.time_gap + v * dv / (2.0 * (p.max_accel * p.stop_decel).sqrt())).max(0.0);
    let gap = gap.max(0.1);
    p.max_accel * (s_star / gap).powi(2)
}

/// The acceleration to stop `room` metres ahead the way drivers do: carry on while stopping
/// needs less than `stop_decel`, then brake with what it needs; a driver already braking
/// keeps braking (with at least 60 % of `stop_decel`, so the stop does not drag on); once
/// (nearly) standing within 8 m of the point, stay standing.
fn stop_before(p: &EgoParams, v: f64, room: f64, a_free: f64, braking: bool) -> f64 {
    if room <= 0.1 || (v < 0.5 && room < 8.0) {
        return -MAX_BRAKE;
    }
    let need = v * v / (2.0 * room);
    if need >= p.stop_decel {
        -need
    } else if braking && v >= 0.5 {
        -need.max(0.6 * p.stop_decel)
    } else {
        a_free
    }
}

/// What the driver knows of an agent in a step.
#[derive(Debug, Clone, Copy)]
struct Perceived {
    pose: Pose,
}

/// The pose of a constant-velocity extrapolation `tau` seconds on.
fn extrapolate(p: Pose, tau: f64) -> Pose {
    Pose {
        x: p.x + p.heading.cos() * p.speed * tau,
        y: p.y + p.heading.sin() * p.speed * tau,
        ..p
    }
}

/// Does the line of sight from `eye` to agent `target` (at `p`) pass every blocker? Blockers
/// are other present vehicles at least 80 % as tall as the target and buildings. Rays go to
/// the centre and the two lateral extremes; the agent is seen when any ray is clear. When
/// it is not, every blocker of the centre ray is pushed to `hidden_by`.
#[allow(clippy::too_many_arguments)]
fn line_of_sight(
    eye: (f64, f64),
    target: usize,
    p: Pose,
    agents: &[Agent],
    poses: &[Pose],
    removed: &[bool],
    world: &World,
    hidden_by: &mut Vec<usize>,
) -> bool {
    let a = &agents[target];
    let (dx, dy) = (p.x - eye.0, p.y - eye.1);
    let d = dx.hypot(dy).max(1e-6);
    let (nx, ny) = (-dy / d, dx / d);
    let half = 0.5 * a.width.max(a.length.min(2.0));
    let rays = [
        (p.x, p.y),
        (p.x + nx * half, p.y + ny * half),
        (p.x - nx * half, p.y - ny * half),
    ];
    let mut clear = [true; 3];
    let mut blockers = Vec::new();
    for (j, b) in agents.iter().enumerate() {
        if j == target || removed[j] || !b.kind.is_vehicle() || b.height < 0.8 * a.height {
            continue;
        }
        let q = poses[j];
        if (q.x - eye.0) * dx + (q.y - eye.1) * dy <= 0.0 {
            continue; // behind the eye
        }
        let rect = footprint_aabb(q, b.length, b.width, -0.05);
        for (r, c) in rays.iter().zip(clear.iter_mut()) {
            if segment_hits_rect(eye, *r, rect) {
                *c = false;
                if r == &rays[0] {
                    blockers.push(j);
                }
            }
        }
    }
    let (lo, hi) = (eye.0.min(p.x), eye.0.max(p.x));
    for bld in &world.buildings {
        if bld.x1 < lo || bld.x0 > hi {
            continue;
        }
        let rect = (bld.x0, bld.x1, bld.y0, bld.y1);
        for (r, c) in rays.iter().zip(clear.iter_mut()) {
            if *c && segment_hits_rect(eye, *r, rect) {
                *c = false;
            }
        }
    }
    let seen = clear.iter().any(|c| *c);
    if !seen {
        hidden_by.extend(blockers);
    }
    seen
}

/// Simulates the ego for `steps` steps of `dt` among `agents`, ignoring those with
/// `removed[i]`.
pub fn simulate(
    world: &World,
    agents: &[Agent],
    removed: &[bool],
    p: &EgoParams,
    dt: f64,
    steps: usize,
) -> EgoRun {
    let road = world.road;
    let hr = road.half_road();
    let lane_y = road.ego_lane_y();
    let half_path = EGO_WIDTH / 2.0 + PATH_MARGIN;
    let horizon_steps = (p.yield_horizon_s / dt).round() as usize;
    let probe_every = ((0.2 / dt).round() as usize).max(1);
    let memory_steps = (MEMORY_S / dt).round() as usize;
    let stop_line = world.stop_line_x();
    let n = agents.len();

    let mut x = 0.0;
    let mut d: f64 = 0.0; // lateral offset from the lane centre
    let mut v = p.initial_speed;
    let mut heading: f64 = 0.0;
    let mut stood_at_sign_s = 0.0;
    let mut sign_done = false;
    let mut was_reacting = false;
    let mut influencers = vec![false; n];
    let mut memory: Vec<Option<(usize, Pose)>> = vec![None; n];
    let mut seen_moving = vec![false; n];
    let mut reactive: Vec<Option<ReactiveState>> = agents
        .iter()
        .map(|a| match a.reaction {
            Reaction::Scripted => None,
            r => Some(ReactiveState::start(&r)),
        })
        .collect();
    let mut realised: Vec<Option<Vec<Pose>>> = reactive
        .iter()
        .map(|r| r.map(|_| Vec::with_capacity(steps)))
        .collect();
    let mut out = Vec::with_capacity(steps);
    let mut hidden_by = Vec::new();
    let widths: Vec<f64> = agents.iter().map(|a| a.width).collect();
    let any_watcher = agents.iter().any(|a| a.reaction.watches().is_some());

    for k in 0..steps {
        let t = k as f64 * dt;
        let front = x + EGO_FRONT;
        let rear = x - EGO_REAR;
        let eye = (x + EYE_FORWARD * heading.cos(), lane_y + d);
        let poses: Vec<Pose> = agents
            .iter()
            .zip(&reactive)
            .map(|(a, r)| match r {
                Some(state) => state.pose(a.trajectory.at(0)),
                None => a.trajectory.at(k),
            })
            .collect();
        for (i, r) in realised.iter_mut().enumerate() {
            if let Some(list) = r {
                list.push(poses[i]);
            }
        }
        let light = match world.control() {
            Control::Light(timing) => Some(timing.state(t)),
            _ => None,
        };

        // Perception: what the driver knows of each agent now.
        let mut perceived: Vec<Option<Perceived>> = vec![None; n];
        for i in 0..n {
            if removed[i] {
                continue;
            }
            let a = &agents[i];
            let q = poses[i];
            let (x0, x1, _, _) = footprint_aabb(q, a.length, a.width, 0.0);
            if x1 < eye.0 || x0 > front + SIGHT_M {
                continue;
            }
            hidden_by.clear();
            if line_of_sight(eye, i, q, agents, &poses, removed, world, &mut hidden_by) {
                memory[i] = Some((k, q));
                if q.speed > 0.05 {
                    seen_moving[i] = true;
                }
                perceived[i] = Some(Perceived { pose: q });
            } else {
                let relevant = !a.kind.is_vehicle()
                    || q.speed > 0.05
                    || !matches!(a.reaction, Reaction::Scripted)
                    || seen_moving[i];
                let in_band = {
                    let (_, _, y0, y1) = footprint_aabb(q, a.length, a.width, 0.0);
                    y1 > lane_y - half_path - 1.0 && y0 < lane_y + half_path + road.lane_w
                };
                if relevant || in_band {
                    for &j in &hidden_by {
                        influencers[j] = true;
                    }
                }
                if let Some((k_seen, q_seen)) = memory[i]
                    && k - k_seen <= memory_steps
                {
                    perceived[i] = Some(Perceived {
                        pose: extrapolate(q_seen, (k - k_seen) as f64 * dt),
                    });
                }
            }
        }

        let a_free = p.max_accel * (1.0 - (v / p.desired_speed).powi(4));
        let mut constraints: Vec<Constraint> = Vec::new();
        let mut deviating_for: Option<usize> = None;
        let mut d_target = 0.0;
        let mut ignored_until_near = vec![false; n];

        // Pass 1: a stationary vehicle blocking the lane that looks double-parked → deviate
        // if the adjacent lane is clear.
        let deviation_range = (3.0 * v).max(25.0);
        for i in 0..n {
            let Some(per) = perceived[i] else { continue };
            let a = &agents[i];
            if !a.kind.is_vehicle() || per.pose.speed > 0.01 || seen_moving[i] {
                continue;
            }
            let (x0, x1, y0, y1) = footprint_aabb(per.pose, a.length, a.width, 0.0);
            let in_lane = y1 > lane_y - half_path && y0 < lane_y + half_path;
            if !in_lane || x1 < rear - 1.0 || x0 > front + SIGHT_M {
                continue;
            }
            let near_junction = stop_line.is_some_and(|sl| x1 > sl - 30.0 && x0 < sl + 2.0 * hr);
            let queued = (0..n).any(|j| {
                j != i
                    && perceived[j].is_some_and(|q| {
                        let b = &agents[j];
                        let (bx0, bx1, by0, by1) = footprint_aabb(q.pose, b.length, b.width, 0.0);
                        b.kind.is_vehicle()
                            && by1 > lane_y - half_path
                            && by0 < lane_y + half_path
                            && ((bx0 > x1 && bx0 < x1 + 12.0) || (bx1 < x0 && bx1 > x0 - 12.0))
                    })
            });
            if near_junction || queued {
                continue; // waiting in a queue: a leader, handled below
            }
            influencers[i] = true;
            let need = y1 + PATH_MARGIN + EGO_WIDTH / 2.0 + 0.2 - lane_y;
            if need > road.lane_w * 1.1 {
                continue; // too wide to pass: it stays a plain obstacle
            }
            if x0 > front + deviation_range {
                ignored_until_near[i] = true;
                continue;
            }
            let band = (lane_y + need - half_path, lane_y + need + half_path);
            let pass_time = ((x1 + 8.0 - front).max(0.0) / PASS_SPEED.min(v.max(2.0))) + 1.0;
            let pass_steps = (pass_time / dt).round() as usize;
            let mut clear = true;
            'others: for j in 0..n {
                let Some(q) = perceived[j] else { continue };
                if j == i {
                    continue;
                }
                let b = &agents[j];
                for tau in (0..=pass_steps).step_by(probe_every) {
                    let fut = extrapolate(q.pose, tau as f64 * dt);
                    let (bx0, bx1, by0, by1) = footprint_aabb(fut, b.length, b.width, 0.3);
                    if by1 > band.0 && by0 < band.1 && bx1 > x0 - 15.0 && bx0 < x1 + 15.0 {
                        influencers[j] = true;
                        clear = false;
                        break 'others;
                    }
                }
            }
            if clear && need > d_target {
                d_target = need;
                deviating_for = Some(i);
            }
        }

        // Pass 2: leaders and crossing conflicts, from perceived states.
        let (band_lo, band_hi) = (
            lane_y + d.min(d_target) - half_path,
            lane_y + d.max(d_target) + half_path,
        );
        let reach = front + (v * p.yield_horizon_s).max(5.0) + 12.0;
        for i in 0..n {
            let Some(per) = perceived[i] else { continue };
            if Some(i) == deviating_for || ignored_until_near[i] {
                continue;
            }
            let a = &agents[i];
            let q = per.pose;
            let margin = if a.kind.is_pedestrian() {
                PEDESTRIAN_MARGIN
            } else {
                0.0
            };
            let (x0, x1, y0, y1) = footprint_aabb(q, a.length, a.width, margin);
            let along = q.heading.cos() > 0.85;
            let overlaps_now = y1 > band_lo && y0 < band_hi;
            if !a.kind.is_pedestrian() && along && overlaps_now && x0 > front - 0.5 {
                influencers[i] = true;
                let gap = x0 - front;
                let dv = v - q.speed * q.heading.cos();
                // Behind a standing lead the driver stops as at a line; behind a moving one
                // they follow (IDM).
                let accel = if q.speed < 0.3 {
                    stop_before(p, v, gap - p.min_gap, a_free, was_reacting)
                } else {
                    a_free - idm_interaction(p, v, gap, dv)
                };
                constraints.push(Constraint {
                    accel,
                    binding: Binding::Agent(i),
                });
                continue;
            }
            if x1 < front - 0.5 && !along {
                continue; // beside or behind the ego's front, not moving forward
            }
            // Visible intent of a pedestrian off the roadway: only one standing at a zebra's
            // kerb, facing the road, is about to cross; the ego stops before the zebra.
            if a.kind.is_pedestrian() && q.y.abs() >= hr {
                let facing_road = -q.y.signum() * q.heading.sin() > 0.7;
                let at_kerb = q.y.abs() - hr <= KERB_REACH_M;
                let zebra = world
                    .crosswalks
                    .iter()
                    .find(|c| q.x > c.x0 - 0.3 && q.x < c.x1 + 0.3 && c.x0 > front - 0.5);
                if let Some(c) = zebra
                    && facing_road
                    && at_kerb
                    && c.x0 < reach + 20.0
                {
                    influencers[i] = true;
                    constraints.push(Constraint {
                        accel: stop_before(p, v, c.x0 - 1.5 - front, a_free, was_reacting),
                        binding: Binding::Agent(i),
                    });
                }
                continue;
            }
            // Visible intent of a waiting vehicle (benchmark v3): one on the cross street with
            // its turn signal on, nose towards the ego's road, on the approach that has
            // priority (from the right), is about to pull out; the ego stops at its line and
            // stays there until the car has crossed its path. The same car without a signal
            // is expected to stay put.
            if a.kind.is_vehicle()
                && a.turn_signal
                && q.y - a.length / 2.0 < band_hi
                && let (Some(junction), Some(sl)) = (world.intersection, stop_line)
                && junction.control == Control::None
                && (q.x - junction.x).abs() < hr + 0.5
                && q.y < 0.0
                && q.heading.sin() > 0.7
            {
                if sl - front > -0.5 && sl < reach + 20.0 {
                    influencers[i] = true;
                    constraints.push(Constraint {
                        accel: stop_before(p, v, sl - 0.5 - front, a_free, was_reacting),
                        binding: Binding::Agent(i),
                    });
                }
                continue;
            }
            // A vehicle that must give way is trusted to, while it can still stop.
            if a.kind.is_vehicle() && gives_way(world, q, light) {
                let to_line = q.y.abs() - a.length / 2.0 - (hr + CROSSWALK_DEPTH + 0.5);
                let before_line = to_line > -1.0;
                let can_stop = q.speed < 0.3
                    || q.speed * q.speed / (2.0 * to_line.max(0.1)) <= TRUSTED_YIELD_DECEL;
                if before_line && can_stop {
                    continue;
                }
            }
            let mut conflict: Option<f64> = None;
            for tau in (0..=horizon_steps).step_by(probe_every) {
                let fut = extrapolate(q, tau as f64 * dt);
                let (cx0, cx1, cy0, cy1) = footprint_aabb(fut, a.length, a.width, margin);
                if cy1 > band_lo && cy0 < band_hi && cx1 > front && cx0 < reach {
                    let at = cx0.max(front);
                    conflict = Some(conflict.map_or(at, |c: f64| c.min(at)));
                }
                if q.speed < 0.05 {
                    break;
                }
            }
            if let Some(cx) = conflict {
                influencers[i] = true;
                constraints.push(Constraint {
                    accel: stop_before(p, v, cx - front - p.min_gap, a_free, was_reacting),
                    binding: Binding::Agent(i),
                });
            }
        }

        // Traffic control at the stop line.
        if let Some(sl) = stop_line {
            let dist = sl - front;
            let heed = (v * v / (2.0 * p.comfortable_decel) + v * p.time_gap + CONTROL_MARGIN_M)
                .min(CONTROL_RANGE_M);
            if dist > -0.5 && dist < heed {
                let must_stop = match (world.control(), light) {
                    (Control::Light(_), Some(LightState::Yellow)) => dist > v * v / (2.0 * 4.0),
                    (Control::Light(_), Some(LightState::Red)) => true,
                    (Control::StopSign, _) => !sign_done,
                    _ => false,
                };
                if must_stop {
                    constraints.push(Constraint {
                        accel: stop_before(p, v, dist - 0.5, a_free, was_reacting),
                        binding: Binding::Control,
                    });
                }
                let at_sign = matches!(world.control(), Control::StopSign) && !sign_done;
                if at_sign && v < 0.2 && dist < 4.0 {
                    stood_at_sign_s += dt;
                    if stood_at_sign_s >= STOP_SIGN_DWELL_S {
                        sign_done = true;
                    }
                }
            }
        }

        let mut accel = a_free;
        let mut binding = Binding::Free;
        for c in &constraints {
            if c.accel < accel {
                accel = c.accel;
                binding = c.binding;
            }
        }
        if let Some(i) = deviating_for {
            let pass_accel = (PASS_SPEED - v).clamp(-p.comfortable_decel, p.max_accel);
            if pass_accel < accel {
                accel = pass_accel;
                binding = Binding::Agent(i);
            }
        }
        let accel = accel.clamp(-MAX_BRAKE, p.max_accel);
        let held = v < 0.3 && binding != Binding::Free && accel < a_free - 0.05;
        let deviating = deviating_for.is_some() || d.abs() > 0.15;
        let constrained = binding != Binding::Free;
        let starts = constrained && accel <= -p.reaction_threshold;
        let continues = was_reacting && constrained && accel <= a_free - p.reaction_threshold;
        let reacting = starts || continues || held || deviating;
        was_reacting = reacting;
        let binding = if binding == Binding::Free && deviating {
            deviating_for.map_or(Binding::Free, Binding::Agent)
        } else {
            binding
        };

        out.push(EgoStep {
            x,
            y: lane_y + d,
            heading,
            speed: v,
            yaw_rate: 0.0,
            reacting,
            binding,
        });

        // Integrate the ego, then the agents that react to it.
        let lateral_limit = (LATERAL_SPEED).min(0.3 * v);
        let d_dot = ((d_target - d) * 1.2).clamp(-lateral_limit, lateral_limit);
        let new_heading = if v > 0.3 { d_dot.atan2(v) } else { heading };
        let yaw_rate = (new_heading - heading) / dt;
        if let Some(last) = out.last_mut() {
            last.yaw_rate = yaw_rate;
        }
        heading = new_heading;
        let new_v = (v + accel * dt).max(0.0);
        x += 0.5 * (v + new_v) * dt;
        d += d_dot * dt;
        v = new_v;
        // What a reactive agent sees of the others: their poses at this step (the ones
        // it watches are scripted, so the order of integration does not matter). Built only
        // when some agent watches another: this loop runs for every counterfactual.
        let others: Vec<Option<Pose>> = if any_watcher {
            poses
                .iter()
                .zip(removed)
                .map(|(q, gone)| (!gone).then_some(*q))
                .collect()
        } else {
            Vec::new()
        };
        for (i, (a, r)) in agents.iter().zip(reactive.iter_mut()).enumerate() {
            if let Some(state) = r
                && state.step(a, x, v, t + dt, dt, &others, &widths)
                && let Some(j) = a.reaction.watches()
                && !removed[i]
            {
                // The watched agent acts on the ego through this one: removing it can change
                // the ego's run, so its counterfactual must be simulated.
                influencers[j] = true;
            }
        }
    }
    EgoRun {
        steps: out,
        influencers,
        realised: realised
            .into_iter()
            .map(|r| r.map(|poses| Trajectory { poses }))
            .collect(),
    }
}

/// Must a vehicle at `q` on the cross street give way to the ego? At an uncontrolled
/// junction traffic from the ego's left does (priority to the right); at a green light all
/// cross traffic does.
fn gives_way(world: &World, q: Pose, light: Option<LightState>) -> bool {
    let Some(i) = world.intersection else {
        return false;
    };
    let on_cross_street = (q.x - i.x).abs() < world.road.lane_w + 0.5;
    let towards_ego_road = q.y * q.heading.sin() < 0.0 && q.heading.sin().abs() > 0.7;
    if !on_cross_street || !towards_ego_road {
        return false;
    }
    match (i.control, light) {
        (Control::None, _) => q.y > 0.0,
        (Control::Light(_), Some(LightState::Green)) => true,
        _ => false,
    }
}
