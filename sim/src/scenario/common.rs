//! The shared builder: road and building layout, agent sampling, distractors, lighting.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use causeway_core::{Scenario, TrackId};
use rand::Rng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use crate::agents::{Agent, Kind, Motion, Role, SpeedPhase};
use crate::appearance::{self, Rgb};
use crate::config::SimConfig;
use crate::ego::{EGO_FRONT, EGO_WIDTH, EgoParams};
use crate::render::Lighting;
use crate::scenario::{Intent, Spec};
use crate::world::{
    Building, CROSSWALK_DEPTH, Control, Crosswalk, Intersection, RoadLayout, Tree, World,
};

/// Approaches of the cross street, by the direction a vehicle on it travels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Approach {
    /// From the south (ego's right), driving +y in the lane x = xi + lane_w/2.
    Northbound,
    /// From the north (ego's left), driving −y in the lane x = xi − lane_w/2.
    Southbound,
}

/// Which distractors a scenario wants and where they must not go.
#[derive(Debug, Clone, Default)]
pub(crate) struct Distractors {
    /// x ranges where no car may park on the ego's side.
    pub no_parking: Vec<(f64, f64)>,
    /// Approaches on which no car waits.
    pub busy_approaches: Vec<Approach>,
    /// Oncoming vehicles must not be within these (x range, time range) windows.
    pub oncoming_keep_clear: Option<((f64, f64), (f64, f64))>,
}

pub(crate) struct Builder<'a> {
    pub cfg: &'a SimConfig,
    pub rng: &'a mut ChaCha8Rng,
    pub dt: f64,
    pub steps: usize,
    pub road: RoadLayout,
    pub ego: EgoParams,
    pub agents: Vec<Agent>,
    pub roles: Vec<Role>,
    pub world: Option<World>,
    pub intent: Intent,
}

impl<'a> Builder<'a> {
    pub fn new(cfg: &'a SimConfig, rng: &'a mut ChaCha8Rng, dt: f64, steps: usize) -> Self {
        let road = RoadLayout {
            lane_w: rng.random_range(3.0..=3.7),
            parking_w: rng.random_range(2.0..=2.5),
            sidewalk_w: rng.random_range(1.8..=3.0),
        };
        let e = &cfg.ego;
        let v0 = rng.random_range(e.speed_mps[0]..=e.speed_mps[1]);
        let ego = EgoParams {
            desired_speed: v0,
            initial_speed: v0,
            max_accel: e.max_accel,
            comfortable_decel: e.comfortable_decel,
            stop_decel: rng.random_range(e.stop_decel_mps2[0]..=e.stop_decel_mps2[1]),
            time_gap: rng.random_range(e.time_gap_s[0]..=e.time_gap_s[1]),
            min_gap: e.min_gap_m,
            yield_horizon_s: e.yield_horizon_s,
            reaction_threshold: e.reaction_threshold,
        };
        Self {
            cfg,
            rng,
            dt,
            steps,
            road,
            ego,
            agents: Vec::new(),
            roles: Vec::new(),
            world: None,
            intent: Intent::Go,
        }
    }

    /// Is this a benchmark v3 scene? v2 scenes draw exactly what they drew before v3 (the
    /// same random numbers in the same order), so the embedded default stays byte-identical.
    pub fn v3(&self) -> bool {
        self.cfg.generation == crate::config::Generation::V3
    }

    /// Marks vehicle `idx` as parked (no driver): under v3 its brake lamps stay dark.
    pub fn park(&mut self, idx: usize) {
        if self.v3() {
            self.agents[idx].lamps = crate::agents::Lamps::Parked;
        }
    }

    pub fn v0(&self) -> f64 {
        self.ego.desired_speed
    }

    /// Where the ego's front would be at `t` driving freely.
    pub fn arrival(&self, t: f64) -> f64 {
        EGO_FRONT + self.v0() * t
    }

    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        if hi <= lo {
            lo
        } else {
            self.rng.random_range(lo..hi)
        }
    }

    pub fn rng_range(&mut self, lo: usize, hi: usize) -> usize {
        self.rng.random_range(lo..=hi)
    }

    pub fn chance(&mut self, p: f64) -> bool {
        self.rng.random::<f64>() < p
    }

    /// The y band of the ego's swept path in its lane.
    pub fn ego_band(&self) -> (f64, f64) {
        let half = EGO_WIDTH / 2.0 + 0.3;
        (self.road.ego_lane_y() - half, self.road.ego_lane_y() + half)
    }

    pub fn distractor_vehicle_kind(&mut self) -> Kind {
        let a = &self.cfg.appearance;
        let (bus, large) = (a.bus_share, a.large_vehicle_share);
        let x: f64 = self.rng.random();
        if x < bus {
            Kind::Bus
        } else if x < bus + large {
            Kind::Suv
        } else {
            Kind::Car
        }
    }

    pub fn add_vehicle(&mut self, kind: Kind, motion: Motion, role: Role) -> usize {
        let (length, width, height) = match kind {
            Kind::Bus => (self.uniform(8.0, 12.0), 2.5, self.uniform(3.0, 3.5)),
            Kind::Suv => (
                self.uniform(4.6, 5.2),
                self.uniform(1.85, 2.0),
                self.uniform(1.65, 1.9),
            ),
            _ => (
                self.uniform(4.2, 4.9),
                self.uniform(1.7, 1.9),
                self.uniform(1.4, 1.6),
            ),
        };
        let colour = if kind == Kind::Bus && self.chance(0.5) {
            appearance::jitter(self.rng, [0.85, 0.85, 0.82], 0.05)
        } else {
            appearance::vehicle_colour(self.rng, &self.cfg.appearance)
        };
        self.push_agent(
            kind,
            role,
            motion,
            (length, width, height),
            colour,
            [0.1, 0.1, 0.1],
            [0.0; 3],
        )
    }

    pub fn add_pedestrian(&mut self, child: Option<bool>, motion: Motion, role: Role) -> usize {
        let child = child.unwrap_or_else(|| self.chance(self.cfg.appearance.child_share));
        let (kind, width, height) = if child {
            (
                Kind::Child,
                self.uniform(0.33, 0.4),
                self.uniform(1.2, 1.35),
            )
        } else {
            (
                Kind::Adult,
                self.uniform(0.42, 0.58),
                self.uniform(1.55, 1.92),
            )
        };
        let top = appearance::clothing_colour(self.rng);
        let bottom = appearance::clothing_colour(self.rng);
        let skin = appearance::skin_colour(self.rng);
        self.push_agent(kind, role, motion, (0.35, width, height), top, bottom, skin)
    }

    /// A cyclist (rider and bicycle, 1.8 × 0.6 × 1.7 m).
    pub fn add_cyclist(&mut self, motion: Motion, role: Role) -> usize {
        let top = appearance::clothing_colour(self.rng);
        let frame = appearance::vehicle_colour(self.rng, &self.cfg.appearance);
        let skin = appearance::skin_colour(self.rng);
        let length = self.uniform(1.7, 1.9);
        let height = self.uniform(1.6, 1.8);
        self.push_agent(
            Kind::Cyclist,
            role,
            motion,
            (length, 0.6, height),
            top,
            frame,
            skin,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn push_agent(
        &mut self,
        kind: Kind,
        role: Role,
        motion: Motion,
        (length, width, height): (f64, f64, f64),
        colour: Rgb,
        colour2: Rgb,
        skin: Rgb,
    ) -> usize {
        let gait_phase = self.uniform(0.0, TAU);
        self.agents.push(Agent {
            id: TrackId(0),
            kind,
            role,
            length,
            width,
            height,
            colour,
            colour2,
            skin,
            gait_phase,
            hazard_lights: false,
            lamps: if self.v3() {
                crate::agents::Lamps::Driver
            } else {
                crate::agents::Lamps::AfterDriving
            },
            turn_signal: false,
            facing_cue: self.v3() && kind.is_pedestrian(),
            trajectory: motion.sample(self.dt, self.steps),
            reaction: crate::agents::Reaction::Scripted,
        });
        self.roles.push(role);
        self.agents.len() - 1
    }

    /// A pedestrian walking at `speed` from `(x, y)` along `heading` from time `start_s`
    /// (standing before), for at most `travel` metres.
    pub fn walker(
        &self,
        x: f64,
        y: f64,
        heading: f64,
        speed: f64,
        start_s: f64,
        travel: f64,
    ) -> Motion {
        if start_s <= 0.0 {
            // Set off before t = 0: at t = 0 the walker is already `ahead` metres down the
            // path (and may have arrived).
            let ahead = (-start_s * speed).min(travel);
            Motion {
                x: x + heading.cos() * ahead,
                y: y + heading.sin() * ahead,
                heading,
                speed: if ahead < travel { speed } else { 0.0 },
                phases: Vec::new(),
                max_travel_m: Some(travel - ahead),
            }
        } else {
            Motion {
                x,
                y,
                heading,
                speed: 0.0,
                phases: vec![SpeedPhase {
                    at_s: start_s,
                    target: speed,
                    accel: 1.5,
                }],
                max_travel_m: Some(travel),
            }
        }
    }

    /// Lays out the world: road, optional intersection, crosswalks, buildings and trees.
    pub fn make_world(
        &mut self,
        intersection: Option<Intersection>,
        midblock: Option<Crosswalk>,
    ) -> World {
        let road = self.road;
        let hr = road.half_road();
        let mut crosswalks = Vec::new();
        if let Some(i) = intersection {
            crosswalks.extend(World::intersection_crosswalks(&road, i.x));
        }
        crosswalks.extend(midblock);
        let grey = self.uniform(
            f64::from(self.cfg.appearance.asphalt_grey[0]),
            f64::from(self.cfg.appearance.asphalt_grey[1]) + 1e-9,
        ) as f32
            / 255.0;
        let asphalt = [grey * 0.98, grey, grey * 1.03];
        let sw_grey = (grey + self.uniform(0.16, 0.26) as f32).min(0.85);
        let sidewalk = [sw_grey, sw_grey * 0.98, sw_grey * 0.95];
        let verge = if self.chance(0.5) {
            appearance::jitter(self.rng, [0.36, 0.40, 0.30], 0.04)
        } else {
            appearance::jitter(self.rng, [0.50, 0.48, 0.45], 0.04)
        };
        let road_x = (-60.0, 330.0);

        let mut buildings = Vec::new();
        let corner_gap = self.uniform(3.0, 12.0);
        let outer = road.sidewalk_outer();
        let blocked = |x0: f64, x1: f64| -> bool {
            intersection.is_some_and(|i| {
                x1 > i.x - hr - road.sidewalk_w - corner_gap
                    && x0 < i.x + hr + road.sidewalk_w + corner_gap
            })
        };
        for side in [1.0, -1.0] {
            let mut x = road_x.0 + self.uniform(0.0, 10.0);
            while x < road_x.1 {
                let width = self.uniform(8.0, 26.0);
                let (x0, x1) = (x, x + width);
                x = x1
                    + if self.chance(0.3) {
                        self.uniform(2.0, 8.0)
                    } else {
                        0.0
                    };
                if blocked(x0, x1) {
                    continue;
                }
                let setback = if self.chance(0.7) {
                    self.uniform(0.0, 1.0)
                } else {
                    self.uniform(2.0, 6.0)
                };
                let depth = self.uniform(10.0, 22.0);
                let (y0, y1) = if side > 0.0 {
                    (outer + setback, outer + setback + depth)
                } else {
                    (-outer - setback - depth, -outer - setback)
                };
                buildings.push(self.building(x0, x1, y0, y1));
            }
        }
        if let Some(i) = intersection {
            for (sx, sy) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                let setback = self.uniform(0.0, 2.0);
                let depth = self.uniform(10.0, 20.0);
                let (x0, x1) = if sx > 0.0 {
                    (i.x + outer + setback, i.x + outer + setback + depth)
                } else {
                    (i.x - outer - setback - depth, i.x - outer - setback)
                };
                let mut y = outer + corner_gap;
                while y < 150.0 {
                    let len = self.uniform(8.0, 24.0);
                    let (a, b) = (y, y + len);
                    y = b + if self.chance(0.3) {
                        self.uniform(2.0, 6.0)
                    } else {
                        0.0
                    };
                    let (y0, y1) = if sy > 0.0 { (a, b) } else { (-b, -a) };
                    buildings.push(self.building(x0, x1, y0, y1));
                }
            }
        }

        let tcfg = &self.cfg.traffic;
        let n_trees = self.count(tcfg.trees);
        let mut trees = Vec::new();
        for _ in 0..n_trees {
            let x = self.uniform(-10.0, 200.0);
            let side = if self.chance(0.5) { 1.0 } else { -1.0 };
            let on_crosswalk = crosswalks.iter().any(|c| x > c.x0 - 2.0 && x < c.x1 + 2.0);
            let in_junction =
                intersection.is_some_and(|i| (x - i.x).abs() < hr + road.sidewalk_w + 1.0);
            if on_crosswalk || in_junction {
                continue;
            }
            let canopy_r = self.uniform(1.2, 2.6);
            let colour = appearance::jitter(self.rng, [0.22, 0.36, 0.16], 0.06);
            trees.push(Tree {
                x,
                y: side * (hr + 0.7),
                trunk_h: self.uniform(2.2, 3.5),
                canopy_r,
                colour,
            });
        }
        World {
            road,
            intersection,
            crosswalks,
            buildings,
            trees,
            asphalt,
            sidewalk,
            verge,
            road_x,
        }
    }

    fn building(&mut self, x0: f64, x1: f64, y0: f64, y1: f64) -> Building {
        let floor_h = self.uniform(2.9, 3.6);
        let floors = self.rng.random_range(2..=8) as f64;
        let colour = appearance::facade_colour(self.rng);
        let window_colour = if self.chance(0.8) {
            appearance::jitter(self.rng, [0.16, 0.2, 0.26], 0.04)
        } else {
            appearance::jitter(self.rng, [0.55, 0.5, 0.35], 0.05)
        };
        Building {
            x0,
            x1,
            y0,
            y1,
            height: floors * floor_h + self.uniform(0.3, 1.5),
            colour,
            window_colour,
            floor_h,
        }
    }

    /// A distractor count drawn from `[min, max]` and scaled by the traffic density.
    pub fn count(&mut self, range: [u32; 2]) -> usize {
        let n = self.rng.random_range(range[0]..=range[1]) as f64 * self.cfg.traffic.density;
        let whole = n.floor();
        (whole + if self.chance(n - whole) { 1.0 } else { 0.0 }) as usize
    }

    /// Adds the usual distractors: sidewalk pedestrians, oncoming traffic, cars parked at the
    /// curb, cars waiting on the cross street.
    pub fn add_distractors(&mut self, world: &World, d: &Distractors) {
        let road = world.road;
        let hr = road.half_road();
        let t = self.cfg.traffic.clone();
        // Sidewalk pedestrians, walking or standing.
        for _ in 0..self.count(t.sidewalk_pedestrians) {
            let side = if self.chance(0.5) { 1.0 } else { -1.0 };
            let y = side * (hr + self.uniform(0.5, (road.sidewalk_w - 0.4).max(0.6)));
            let x = self.uniform(8.0, 120.0);
            if !world.sidewalk_continues_at(x) {
                continue;
            }
            let heading = if self.chance(0.5) { 0.0 } else { PI };
            let motion = if self.chance(0.3) {
                Motion::stationary(x, y, self.uniform(-PI, PI))
            } else {
                let v = self.uniform(1.0, 1.6);
                let mut m = Motion::constant(x, y, heading, v);
                // Stop at the cross street's curb instead of walking into it.
                if let Some(i) = world.intersection {
                    let to_curb = if heading == 0.0 {
                        i.x - hr - 0.6 - x
                    } else {
                        x - (i.x + hr + 0.6)
                    };
                    if to_curb > 0.0 {
                        m.max_travel_m = Some(to_curb);
                    }
                }
                m
            };
            self.add_pedestrian(None, motion, Role::Distractor);
        }
        // Pedestrians on the cross street's sidewalks, walking towards the corner and waiting.
        if let Some(i) = world.intersection {
            for _ in 0..self.count([0, 2]) {
                let sx = if self.chance(0.5) { 1.0 } else { -1.0 };
                let sy = if self.chance(0.5) { 1.0 } else { -1.0 };
                let x = i.x + sx * (hr + road.sidewalk_w / 2.0);
                let y0 = sy * self.uniform(hr + 3.0, 30.0);
                let heading = if sy > 0.0 { -FRAC_PI_2 } else { FRAC_PI_2 };
                // They stop short of the kerb (not "at the kerb"): waiting to cross the cross street.
                let travel = (y0.abs() - hr - 1.4).max(0.0);
                let v = self.uniform(1.0, 1.5);
                let mut m = Motion::constant(x, y0, heading, v);
                m.max_travel_m = Some(travel);
                self.add_pedestrian(None, m, Role::Distractor);
            }
        }
        // Pedestrians crossing the cross street on its crosswalks: they walk across the view
        // at the junction, looking like crossers, but never enter the ego's path.
        if let Some(i) = world.intersection {
            for _ in 0..self.count([0, 2]) {
                let sy = if self.chance(0.5) { 1.0 } else { -1.0 };
                let y = sy * (hr + self.uniform(0.8, CROSSWALK_DEPTH - 0.8));
                let from_west = self.chance(0.5);
                let (x, heading) = if from_west {
                    (i.x - hr - 0.6, 0.0)
                } else {
                    (i.x + hr + 0.6, PI)
                };
                let v = self.uniform(1.0, 1.5);
                let start = self.uniform(-3.0, 7.0);
                let m = self.walker(x, y, heading, v, start, 2.0 * hr + 1.2);
                self.add_pedestrian(None, m, Role::Distractor);
            }
        }
        // A cyclist waiting at a corner of the cross street, off the roadway.
        if let Some(i) = world.intersection
            && self.chance(0.3 * self.cfg.traffic.density.min(1.0))
        {
            let sx = if self.chance(0.5) { 1.0 } else { -1.0 };
            let sy = if self.chance(0.5) { 1.0 } else { -1.0 };
            let x = i.x + sx * (hr + road.sidewalk_w / 2.0);
            let y = sy * self.uniform(hr + 2.0, hr + 8.0);
            let heading = if sy > 0.0 { -FRAC_PI_2 } else { FRAC_PI_2 };
            self.add_cyclist(Motion::stationary(x, y, heading), Role::Distractor);
        }
        // Oncoming traffic.
        let oy = road.oncoming_lane_y();
        let mut placed: Vec<f64> = Vec::new();
        for _ in 0..self.count(t.oncoming_vehicles) {
            let v = self.uniform(7.0, 13.0);
            let x = self.uniform(30.0, 220.0);
            if placed.iter().any(|p| (p - x).abs() < 20.0) {
                continue;
            }
            if let Some(((cx0, cx1), (t0, t1))) = d.oncoming_keep_clear {
                // Position at time τ is x − vτ: skip if it is inside the window then.
                let mut conflict = false;
                let mut tau = t0;
                while tau <= t1 {
                    let px = x - v * tau;
                    if px > cx0 - 8.0 && px < cx1 + 8.0 {
                        conflict = true;
                    }
                    tau += 0.25;
                }
                if conflict {
                    continue;
                }
            }
            placed.push(x);
            let kind = self.distractor_vehicle_kind();
            let y = oy + self.uniform(-0.2, 0.2);
            self.add_vehicle(kind, Motion::constant(x, y, PI, v), Role::Distractor);
        }
        // Cars parked at the curb, on both sides.
        let mut parked: Vec<(f64, f64)> = Vec::new();
        for _ in 0..self.count(t.parked_cars) {
            let side = if self.chance(0.6) { -1.0 } else { 1.0 };
            let x = self.uniform(6.0, 140.0);
            let len = 5.5;
            let blocked_by_scene = world
                .crosswalks
                .iter()
                .any(|c| x + len > c.x0 - 3.0 && x - len < c.x1 + 3.0)
                || world
                    .intersection
                    .is_some_and(|i| (x - i.x).abs() < hr + CROSSWALK_DEPTH + 8.0)
                || (side < 0.0
                    && d.no_parking
                        .iter()
                        .any(|(a, b)| x + len > *a && x - len < *b))
                || parked
                    .iter()
                    .any(|(px, ps)| *ps == side && (px - x).abs() < 6.5);
            if blocked_by_scene {
                continue;
            }
            parked.push((x, side));
            let kind = if self.chance(0.8) {
                Kind::Car
            } else {
                Kind::Suv
            };
            let idx = self.add_vehicle(
                kind,
                Motion::stationary(x, 0.0, if side < 0.0 { 0.0 } else { PI }),
                Role::Distractor,
            );
            // Park against the curb now that the width is known.
            let w = self.agents[idx].width;
            let y = side * (hr - w / 2.0 - self.uniform(0.1, 0.3));
            let heading = if side < 0.0 { 0.0 } else { PI };
            self.agents[idx].trajectory =
                Motion::stationary(x, y, heading).sample(self.dt, self.steps);
            // Hazard lights must not give the double-parked cause away.
            self.agents[idx].hazard_lights = self.chance(0.15);
            self.park(idx);
        }
        // Cars waiting on the cross street, at most one per free approach.
        if let Some(i) = world.intersection {
            let mut used = d.busy_approaches.clone();
            for _ in 0..self.count(t.waiting_cross_cars) {
                let approach = if self.chance(0.5) {
                    Approach::Northbound
                } else {
                    Approach::Southbound
                };
                if used.contains(&approach) {
                    continue;
                }
                used.push(approach);
                let kind = self.distractor_vehicle_kind();
                let idx =
                    self.add_vehicle(kind, Motion::stationary(0.0, 0.0, 0.0), Role::Distractor);
                let l = self.agents[idx].length;
                let gap = hr + CROSSWALK_DEPTH + 1.0 + l / 2.0;
                let (x, y, h) = match approach {
                    Approach::Northbound => (i.x + road.lane_w / 2.0, -gap, FRAC_PI_2),
                    Approach::Southbound => (i.x - road.lane_w / 2.0, gap, -FRAC_PI_2),
                };
                self.agents[idx].trajectory =
                    Motion::stationary(x, y, h).sample(self.dt, self.steps);
            }
        }
    }

    /// A vehicle on the cross street driving `approach` whose front reaches `y_at` at time
    /// `t_at`, at constant `speed`.
    pub fn cross_vehicle(
        &mut self,
        xi: f64,
        approach: Approach,
        y_at: f64,
        t_at: f64,
        speed: f64,
        role: Role,
    ) -> usize {
        let kind = if role == Role::Cause {
            if self.chance(0.25) {
                Kind::Suv
            } else if self.chance(0.04) {
                Kind::Bus
            } else {
                Kind::Car
            }
        } else {
            self.distractor_vehicle_kind()
        };
        let idx = self.add_vehicle(kind, Motion::stationary(0.0, 0.0, 0.0), role);
        let l = self.agents[idx].length;
        let lane = self.road.lane_w / 2.0;
        let m = match approach {
            Approach::Northbound => {
                Motion::constant(xi + lane, y_at - l / 2.0 - speed * t_at, FRAC_PI_2, speed)
            }
            Approach::Southbound => {
                Motion::constant(xi - lane, y_at + l / 2.0 + speed * t_at, -FRAC_PI_2, speed)
            }
        };
        self.agents[idx].trajectory = m.sample(self.dt, self.steps);
        idx
    }

    pub fn intersection(&self, x: f64, control: Control) -> Intersection {
        Intersection { x, control }
    }

    /// Shuffles agents so track ids say nothing about roles, assigns ids 1.., samples
    /// lighting and returns the proposal.
    pub fn finish(mut self, scenario: Scenario) -> Spec {
        let n = self.agents.len();
        let mut order: Vec<usize> = (0..n).collect();
        order.shuffle(self.rng);
        let mut new_index = vec![0; n];
        for (new, &old) in order.iter().enumerate() {
            new_index[old] = new;
        }
        let mut agents: Vec<Agent> = order.iter().map(|&old| self.agents[old].clone()).collect();
        for (i, a) in agents.iter_mut().enumerate() {
            a.id = TrackId(i as u32 + 1);
            a.reaction = a.reaction.remapped(&new_index);
        }
        let intent = match self.intent.clone() {
            Intent::Object(i) => Intent::Object(new_index[i]),
            Intent::Group(g) => {
                let mut g: Vec<usize> = g.iter().map(|&i| new_index[i]).collect();
                g.sort_unstable();
                Intent::Group(g)
            }
            other => other,
        };
        let lighting = self.lighting();
        let world = self
            .world
            .take()
            .unwrap_or_else(|| self.make_world(None, None));
        Spec {
            scenario,
            world,
            agents,
            ego: self.ego,
            intent,
            lighting,
        }
    }

    fn lighting(&mut self) -> Lighting {
        let l = self.cfg.lighting.clone();
        let brightness = self.uniform(l.brightness_min, l.brightness_max + 1e-9) as f32;
        let w = self.uniform(-l.tint_max, l.tint_max + 1e-9) as f32;
        let tint = [1.0 + w, 1.0 + w * 0.2, 1.0 - w];
        let el = self
            .uniform(l.sun_elevation_min_deg, l.sun_elevation_max_deg + 1e-9)
            .to_radians();
        let az = self.uniform(0.0, TAU);
        let sun = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
        let dusk = ((1.0 - brightness) / 0.5).clamp(0.0, 1.0);
        let sky_top = appearance::mix([0.30, 0.50, 0.82], [0.22, 0.28, 0.48], dusk);
        let sky_horizon = appearance::mix([0.78, 0.84, 0.92], [0.92, 0.66, 0.48], dusk * 0.8);
        Lighting {
            brightness,
            tint,
            sun,
            sky_top,
            sky_horizon,
            noise: l.noise as f32,
            noise_seed: self.rng.random(),
        }
    }
}

/// Distractors in the same roles as causes, so that no position or category rule is the
/// answer (benchmark v2).
impl Builder<'_> {
    /// A pedestrian on the roadway who is not in the ego's way: standing or strolling in the
    /// parking strip on the ego's side between `x_lo` and `x_hi`, where the ego passes by.
    pub fn roadway_bystander(&mut self, world: &World, x_lo: f64, x_hi: f64) -> Option<usize> {
        let hr = world.road.half_road();
        let x = self.uniform(x_lo, x_hi);
        if world
            .crosswalks
            .iter()
            .any(|c| x > c.x0 - 1.5 && x < c.x1 + 1.5)
            || world
                .intersection
                .is_some_and(|i| (x - i.x).abs() < hr + CROSSWALK_DEPTH + 1.0)
        {
            return None;
        }
        let y = -hr + self.uniform(0.5, 1.1);
        let m = if self.chance(0.5) {
            Motion::stationary(x, y, self.uniform(-PI, PI))
        } else {
            let heading = if self.chance(0.5) { 0.0 } else { PI };
            let mut m = Motion::constant(x, y, heading, self.uniform(0.7, 1.2));
            m.max_travel_m = Some(self.uniform(4.0, 12.0));
            m
        };
        Some(self.add_pedestrian(None, m, Role::Distractor))
    }

    /// A pedestrian standing at the kerb of crosswalk `c` who does not mean to cross: facing
    /// along the sidewalk (waiting for someone), the same place as a waiting crosser.
    /// Under v3 the loiterer is drawn exactly as a waiting crosser is (an adult, the same
    /// stretch of kerb), so only the heading tells them apart.
    pub fn kerb_loiterer(&mut self, c: Crosswalk, right_side: bool) -> usize {
        let hr = self.road.half_road();
        let side = if right_side { -1.0 } else { 1.0 };
        let (inset, out) = if self.v3() {
            (0.5, (0.3, 0.7))
        } else {
            (0.3, (0.3, 0.8))
        };
        let x = self.uniform(c.x0 + inset, c.x1 - inset);
        let y = side * (hr + self.uniform(out.0, out.1));
        let heading = if self.chance(0.5) { 0.0 } else { PI } + self.uniform(-0.3, 0.3);
        let child = if self.v3() { Some(false) } else { None };
        self.add_pedestrian(child, Motion::stationary(x, y, heading), Role::Distractor)
    }

    /// A car from the ego's left on the cross street at `xi` (it must give way) on a
    /// constant-velocity collision course: at its current speed its front would enter the
    /// ego's lane at `t_course`. It brakes to its give-way line and waits for the ego.
    pub fn yielding_cross_car(&mut self, xi: f64, t_course: f64) -> usize {
        let kind = self.distractor_vehicle_kind();
        let idx = self.add_vehicle(kind, Motion::stationary(0.0, 0.0, 0.0), Role::Distractor);
        let (l, w) = (self.agents[idx].length, self.agents[idx].width);
        let hr = self.road.half_road();
        let (_, band_hi) = self.ego_band();
        let speed = self.uniform(7.0, 10.0);
        let decel = self.uniform(1.6, 2.4);
        let y_stop = hr + CROSSWALK_DEPTH + 1.0 + l / 2.0;
        let braking = speed * speed / (2.0 * decel);
        let y0 = (band_hi + l / 2.0 + speed * t_course).max(y_stop + braking + 3.0);
        let x = xi - self.road.lane_w / 2.0;
        self.agents[idx].trajectory =
            Motion::stationary(x, y0, -FRAC_PI_2).sample(self.dt, self.steps);
        self.agents[idx].reaction = crate::agents::Reaction::YieldToEgo {
            speed,
            decel,
            stop_travel: y0 - y_stop,
            clear_x: x + w / 2.0 + 1.0,
        };
        idx
    }
}
