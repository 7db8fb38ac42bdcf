//! Hand-built clips for the baselines' tests: an ego driving along +x from the origin at a
//! constant speed, 12 frames at 3 fps, and agents moving at constant velocity, each visible
//! (with a box) in the frames given.

use std::ops::Range;

use causeway_core::{
    Behaviour, BevAgent, Category, Cause, Clip, ClipId, EgoState, Frame, ImageSize, Scenario,
    Track, TrackBox, TrackId, WindowRef,
};

pub const FPS: f64 = 3.0;
pub const FRAMES: u32 = 12;
/// The image the test boxes are drawn in (boxes reach y = 192 for the nearest objects).
pub const IMAGE: ImageSize = ImageSize {
    width: 320,
    height: 240,
};

pub fn window(end_frame: u32) -> WindowRef {
    WindowRef { end_frame, len: 3 }
}

#[derive(Debug, Clone)]
pub struct TestAgent {
    /// The agent's state at frame 0.
    pub start: BevAgent,
    pub bbox: [f32; 4],
    pub visible: Range<u32>,
}

fn vehicle(id: u32, x_m: f64, y_m: f64, heading_rad: f64, speed_mps: f64) -> TestAgent {
    // Nearer objects stand lower in the image (a flat road), as a camera would see them.
    let y2 = (96.0 + 600.0 / x_m.abs().max(1.0)).min(192.0) as f32;
    TestAgent {
        start: BevAgent {
            id: TrackId(id),
            category: Category::Vehicle,
            x_m,
            y_m,
            heading_rad,
            speed_mps,
            length_m: 4.5,
            width_m: 1.8,
            height_m: 1.5,
        },
        bbox: [100.0, y2 - 20.0, 140.0, y2],
        visible: 0..FRAMES,
    }
}

/// A parked vehicle at `(x, y)`, parallel to the road.
pub fn parked(id: u32, x_m: f64, y_m: f64) -> TestAgent {
    vehicle(id, x_m, y_m, 0.0, 0.0)
}

/// A vehicle at `(x, y)` at frame 0, moving at `speed` along `heading`.
pub fn moving(id: u32, x_m: f64, y_m: f64, heading_rad: f64, speed_mps: f64) -> TestAgent {
    vehicle(id, x_m, y_m, heading_rad, speed_mps)
}

/// A pedestrian at `(x, y)` at frame 0, walking at `speed` along `heading`.
pub fn pedestrian(id: u32, x_m: f64, y_m: f64, heading_rad: f64, speed_mps: f64) -> TestAgent {
    let mut a = vehicle(id, x_m, y_m, heading_rad, speed_mps);
    a.start.category = Category::Pedestrian;
    a.start.length_m = 0.35;
    a.start.width_m = 0.5;
    a.start.height_m = 1.7;
    a
}

impl TestAgent {
    pub fn visible(mut self, frames: Range<u32>) -> Self {
        self.visible = frames;
        self
    }

    pub fn bbox(mut self, bbox: [f32; 4]) -> Self {
        self.bbox = bbox;
        self
    }

    fn at(&self, t: f64) -> BevAgent {
        let mut a = self.start;
        a.x_m += a.speed_mps * t * a.heading_rad.cos();
        a.y_m += a.speed_mps * t * a.heading_rad.sin();
        a
    }
}

#[derive(Debug)]
pub struct ClipBuilder {
    id: ClipId,
    ego_speed: f64,
    agents: Vec<TestAgent>,
    bev: bool,
}

impl ClipBuilder {
    pub fn new(id: &str) -> Self {
        Self {
            id: ClipId::parse(id).expect("valid test id"),
            ego_speed: 10.0,
            agents: Vec::new(),
            bev: true,
        }
    }

    pub fn ego_speed(mut self, speed: f64) -> Self {
        self.ego_speed = speed;
        self
    }

    pub fn agent(mut self, agent: TestAgent) -> Self {
        self.agents.push(agent);
        self
    }

    /// Leave every frame's bird's-eye view out, as real-world data does.
    pub fn without_bev(mut self) -> Self {
        self.bev = false;
        self
    }

    pub fn build(self) -> Clip {
        let frames = (0..FRAMES)
            .map(|i| {
                let t = f64::from(i) / FPS;
                Frame {
                    index: i,
                    timestamp_s: t,
                    image: format!("frames/{i:06}.jpg"),
                    ego: Some(EgoState {
                        speed_mps: self.ego_speed,
                        yaw_rate_rps: 0.0,
                        x_m: self.ego_speed * t,
                        y_m: 0.0,
                        heading_rad: 0.0,
                    }),
                    behaviour: Some(Behaviour::Go),
                    bev: if self.bev {
                        self.agents.iter().map(|a| a.at(t)).collect()
                    } else {
                        Vec::new()
                    },
                }
            })
            .collect();
        let tracks = self
            .agents
            .iter()
            .filter(|a| !a.visible.is_empty())
            .map(|a| Track {
                id: a.start.id,
                category: a.start.category,
                boxes: a
                    .visible
                    .clone()
                    .map(|frame| TrackBox {
                        frame,
                        bbox: a.bbox,
                        visibility: 1.0,
                        score: None,
                    })
                    .collect(),
            })
            .collect();
        Clip {
            id: self.id,
            scenario: Scenario::Go,
            cause: Some(Cause::None),
            labelled_window: None,
            risk_objects: vec![],
            frames,
            tracks,
            counterfactuals: vec![],
            ground_truth: None,
        }
    }
}
