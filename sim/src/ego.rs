//! The reactive ego planner. Longitudinal control is the Intelligent Driver Model (Treiber):
//! the acceleration is the minimum over a free-road term and one IDM interaction term per
//! constraint (a lead vehicle; a virtual standing obstacle where an agent will occupy the
//! ego's path within the yield horizon; the stop line at a red light or an unfinished stop
//! sign). A static vehicle blocking the lane is passed by deviating laterally when the
//! adjacent lane is clear, at reduced speed.
//!
//! The per-step behaviour label comes from the planner's own state, so it is exact. The ego
//! *starts* to react (`stop`) when a constraint makes it brake (deceleration ≥
//! `reaction_threshold`), holds it standing, or makes it deviate; it *stays* in `stop` while a
//! constraint still takes at least `reaction_threshold` off its free-road acceleration (so the
//! gentle end of a braking manoeuvre is not mislabelled `go`). Plain car following at a steady
//! speed is `go`. The
//! planner also records which agents ever produced a constraint: removing an agent that never
//! did cannot change the ego's run, which makes most counterfactuals free.

use crate::agents::Agent;
use crate::world::{Control, LightState, World};

/// Rear axle to front bumper and to rear bumper, metres; the ego's width.
pub const EGO_FRONT: f64 = 3.7;
pub const EGO_REAR: f64 = 0.9;
pub const EGO_WIDTH: f64 = 1.85;
/// Lateral safety margin of the swept path, metres (added to half the ego width).
const PATH_MARGIN: f64 = 0.3;
const PEDESTRIAN_MARGIN: f64 = 0.5;
/// Hardest braking the planner will use, m/s².
const MAX_BRAKE: f64 = 7.0;
const PASS_SPEED: f64 = 5.5;
const LATERAL_SPEED: f64 = 1.0;
/// Seconds the ego must stand at a stop sign before going on.
const STOP_SIGN_DWELL_S: f64 = 1.0;
/// The planner ignores traffic control beyond this distance.
const CONTROL_RANGE_M: f64 = 80.0;
/// Traffic control is heeded from the comfortable stopping distance plus this margin, metres
/// (a driver brakes for a red light when it is time to, not 80 m early).
const CONTROL_MARGIN_M: f64 = 15.0;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EgoParams {
    pub desired_speed: f64,
    pub initial_speed: f64,
    pub max_accel: f64,
    pub comfortable_decel: f64,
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
    /// `influencers[i]`: agent `i` produced a constraint in some step.
    pub influencers: Vec<bool>,
}

struct Constraint {
    accel: f64,
    binding: Binding,
}

fn idm_interaction(p: &EgoParams, v: f64, gap: f64, dv: f64) -> f64 {
    let s_star = p.min_gap
        + (v * p.time_gap + v * dv / (2.0 * (p.max_accel * p.comfortable_decel).sqrt())).max(0.0);
    let gap = gap.max(0.1);
    p.max_accel * (s_star / gap).powi(2)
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
    let lane_y = road.ego_lane_y();
    let half_path = EGO_WIDTH / 2.0 + PATH_MARGIN;
    let horizon_steps = (p.yield_horizon_s / dt).round() as usize;
    let probe_every = ((0.2 / dt).round() as usize).max(1);
    let stop_line = world.stop_line_x();

    let mut x = 0.0;
    let mut d: f64 = 0.0; // lateral offset from the lane centre
    let mut v = p.initial_speed;
    let mut heading = 0.0;
    let mut stood_at_sign_s = 0.0;
    let mut sign_done = false;
    let mut was_reacting = false;
    let mut influencers = vec![false; agents.len()];
    let mut out = Vec::with_capacity(steps);

    for k in 0..steps {
        let t = k as f64 * dt;
        let front = x + EGO_FRONT;
        let rear = x - EGO_REAR;
        let a_free = p.max_accel * (1.0 - (v / p.desired_speed).powi(4));
        let mut constraints: Vec<Constraint> = Vec::new();
        let mut deviating_for: Option<usize> = None;
        let mut d_target = 0.0;
        let mut ignored_until_near = vec![false; agents.len()];

        // Pass 1: static vehicles blocking the lane → deviate if the adjacent lane is clear.
        let deviation_range = (3.0 * v).max(25.0);
        for (i, a) in agents.iter().enumerate() {
            if removed[i] || !a.kind.is_vehicle() {
                continue;
            }
            let now = a.trajectory.at(k);
            let later = a.trajectory.at(k + horizon_steps);
            if now.speed > 0.01 || later.speed > 0.01 {
                continue;
            }
            let (x0, x1, y0, y1) = a.footprint_aabb(k, 0.0);
            let in_lane = y1 > lane_y - half_path && y0 < lane_y + half_path;
            if !in_lane || x1 < rear - 1.0 || x0 > front + 120.0 {
                continue;
            }
            influencers[i] = true;
            let need = y1 + PATH_MARGIN + EGO_WIDTH / 2.0 + 0.2 - lane_y;
            if need > road.lane_w * 1.1 {
                continue; // too wide to pass: it stays a plain obstacle
            }
            if x0 > front + deviation_range {
                // Passable and still far: the driver carries on and deviates when closer.
                ignored_until_near[i] = true;
                continue;
            }
            let band = (lane_y + need - half_path, lane_y + need + half_path);
            let pass_time = ((x1 + 8.0 - front).max(0.0) / PASS_SPEED.min(v.max(2.0))) + 1.0;
            let pass_steps = (pass_time / dt).round() as usize;
            let mut clear = true;
            'others: for (j, b) in agents.iter().enumerate() {
                if j == i || removed[j] {
                    continue;
                }
                for tau in (0..=pass_steps).step_by(probe_every) {
                    let (bx0, bx1, by0, by1) = b.footprint_aabb(k + tau, 0.3);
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

        // Pass 2: leaders, crossing conflicts.
        let (band_lo, band_hi) = (
            lane_y + d.min(d_target) - half_path,
            lane_y + d.max(d_target) + half_path,
        );
        let reach = front + (v * p.yield_horizon_s).max(5.0) + 12.0;
        for (i, a) in agents.iter().enumerate() {
            if removed[i] || Some(i) == deviating_for || ignored_until_near[i] {
                continue;
            }
            let margin = if a.kind.is_vehicle() {
                0.0
            } else {
                PEDESTRIAN_MARGIN
            };
            let now = a.trajectory.at(k);
            let (x0, x1, y0, y1) = a.footprint_aabb(k, margin);
            let along = now.heading.cos() > 0.85;
            let overlaps_now = y1 > band_lo && y0 < band_hi;
            if a.kind.is_vehicle() && along && overlaps_now && x0 > front - 0.5 {
                if x0 < front + 120.0 {
                    influencers[i] = true;
                    let gap = x0 - front;
                    let dv = v - now.speed * now.heading.cos();
                    let accel = a_free - idm_interaction(p, v, gap, dv);
                    constraints.push(Constraint {
                        accel,
                        binding: Binding::Agent(i),
                    });
                }
                continue;
            }
            if x1 < front - 0.5 && !along {
                // Behind the ego's front and not moving forward: it cannot enter the path
                // ahead (scripted motions are straight lines).
                continue;
            }
            let mut conflict: Option<f64> = None;
            for tau in (0..=horizon_steps).step_by(probe_every) {
                let (cx0, cx1, cy0, cy1) = a.footprint_aabb(k + tau, margin);
                if cy1 > band_lo && cy0 < band_hi && cx1 > front && cx0 < reach {
                    let at = cx0.max(front);
                    conflict = Some(conflict.map_or(at, |c: f64| c.min(at)));
                }
            }
            if let Some(cx) = conflict {
                influencers[i] = true;
                let gap = cx - front;
                let accel = a_free - idm_interaction(p, v, gap, v);
                constraints.push(Constraint {
                    accel,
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
                let must_stop = match world.control() {
                    Control::None => false,
                    Control::Light(timing) => match timing.state(t) {
                        LightState::Green => false,
                        LightState::Yellow => dist > v * v / (2.0 * 4.0),
                        LightState::Red => true,
                    },
                    Control::StopSign => !sign_done,
                };
                if must_stop {
                    let gap = dist + p.min_gap - 0.5;
                    constraints.push(Constraint {
                        accel: a_free - idm_interaction(p, v, gap, v),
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

        // Integrate.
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
    }
    EgoRun {
        steps: out,
        influencers,
    }
}
