//! The static world: one straight road along +x (the ego's), optionally one 4-way
//! intersection with a cross street along y, crosswalks, sidewalks, buildings, trees and a
//! traffic control. Everything is axis-aligned on purpose: the planner's path checks and
//! the renderer's occlusion tests stay simple and exact.
//!
//! Cross-section of the ego road (right-hand traffic, ego drives +x in the lane y ∈
//! [-lane_w, 0]): parking strip, ego lane | oncoming lane, parking strip; curbs at
//! `±half_road`; sidewalks beyond; buildings beyond a setback.

use crate::appearance::Rgb;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadLayout {
    pub lane_w: f64,
    pub parking_w: f64,
    pub sidewalk_w: f64,
}

impl RoadLayout {
    /// Centre line to curb.
    pub fn half_road(&self) -> f64 {
        self.lane_w + self.parking_w
    }
    /// The y of the ego lane's centre.
    pub fn ego_lane_y(&self) -> f64 {
        -self.lane_w / 2.0
    }
    pub fn oncoming_lane_y(&self) -> f64 {
        self.lane_w / 2.0
    }
    /// Outer edge of the sidewalk.
    pub fn sidewalk_outer(&self) -> f64 {
        self.half_road() + self.sidewalk_w
    }
}

/// The ego direction's signal at an intersection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightTiming {
    /// When the light turns yellow for the ego, seconds (`None`: green throughout; negative:
    /// already red at the start).
    pub yellow_at_s: Option<f64>,
    pub yellow_s: f64,
    /// When the light turns green again after red, seconds (`None`: it stays red).
    pub green_at_s: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LightState {
    Green,
    Yellow,
    Red,
}

impl LightTiming {
    pub fn state(&self, t: f64) -> LightState {
        match self.yellow_at_s {
            None => LightState::Green,
            Some(y) if t < y => LightState::Green,
            Some(y) if t < y + self.yellow_s => LightState::Yellow,
            Some(_) if self.green_at_s.is_some_and(|g| t >= g) => LightState::Green,
            Some(_) => LightState::Red,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Control {
    None,
    Light(LightTiming),
    StopSign,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intersection {
    /// x of the cross street's centre line.
    pub x: f64,
    pub control: Control,
}

/// A zebra crossing across the ego road, spanning `x0..x1` and the whole road width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crosswalk {
    pub x0: f64,
    pub x1: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Building {
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
    pub height: f64,
    pub colour: Rgb,
    pub window_colour: Rgb,
    pub floor_h: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tree {
    pub x: f64,
    pub y: f64,
    pub trunk_h: f64,
    pub canopy_r: f64,
    pub colour: Rgb,
}

#[derive(Debug, Clone, PartialEq)]
pub struct World {
    pub road: RoadLayout,
    pub intersection: Option<Intersection>,
    pub crosswalks: Vec<Crosswalk>,
    pub buildings: Vec<Building>,
    pub trees: Vec<Tree>,
    /// Road surface grey, sidewalk grey, ground (verge) colour.
    pub asphalt: Rgb,
    pub sidewalk: Rgb,
    pub verge: Rgb,
    /// Where the ego road's drawn surface starts and ends.
    pub road_x: (f64, f64),
}

/// Depth of the crosswalks at an intersection, metres.
pub const CROSSWALK_DEPTH: f64 = 3.5;
/// Gap between the stop line and the crosswalk.
pub const STOP_LINE_GAP: f64 = 1.5;

impl World {
    /// The ego's stop line for the intersection (the x its front must stay behind).
    pub fn stop_line_x(&self) -> Option<f64> {
        self.intersection
            .map(|i| i.x - self.road.half_road() - CROSSWALK_DEPTH - STOP_LINE_GAP)
    }

    pub fn control(&self) -> Control {
        self.intersection.map_or(Control::None, |i| i.control)
    }

    /// The two crosswalks on the ego road at an intersection (near then far side).
    pub fn intersection_crosswalks(road: &RoadLayout, x: f64) -> [Crosswalk; 2] {
        let hr = road.half_road();
        [
            Crosswalk {
                x0: x - hr - CROSSWALK_DEPTH,
                x1: x - hr,
            },
            Crosswalk {
                x0: x + hr,
                x1: x + hr + CROSSWALK_DEPTH,
            },
        ]
    }

    /// Is `x` on the ego road's sidewalk strip (not cut by the cross street)?
    pub fn sidewalk_continues_at(&self, x: f64) -> bool {
        match self.intersection {
            Some(i) => (x - i.x).abs() > self.road.half_road(),
            None => true,
        }
    }
}
