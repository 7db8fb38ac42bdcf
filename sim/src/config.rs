//! The simulator configuration: one TOML file, every field optional (missing fields take the
//! defaults of [`SimConfig::default`]). [`DEFAULT_CONFIG_TOML`] is the documented default that
//! `causeway simulate --print-config` prints; a test keeps it equal to `SimConfig::default()`,
//! so the comments can never drift from the values. A shifted test set (another camera, darker
//! scenes, denser traffic) is a copy of that file with a few numbers changed.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Context;
use causeway_core::Scenario;
use serde::{Deserialize, Serialize};

/// Everything that shapes a simulated data set except the seed and the clip count.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    pub clip: ClipConfig,
    pub scenario_mix: ScenarioMix,
    pub variants: VariantConfig,
    pub camera: CameraConfig,
    pub lighting: LightingConfig,
    pub traffic: TrafficConfig,
    pub appearance: AppearanceConfig,
    pub ego: EgoConfig,
    pub detections: DetectionsConfig,
    /// Domain randomisation: per-clip draws of the camera, the sensor noise and the traffic
    /// density from ranges ([`RandomiseConfig`]). Left out of the serialised config while no
    /// range is set, so every data set made without it keeps a byte-identical
    /// `generator.config`.
    #[serde(skip_serializing_if = "RandomiseConfig::is_off")]
    pub randomise: RandomiseConfig,
    /// Which benchmark generation the scenario builders draw ([`Generation`]). Left out of
    /// the serialised config while it is the default (v2), so a v2 data set's
    /// `generator.config` stays byte-identical to the one made before v3 existed.
    #[serde(skip_serializing_if = "Generation::is_v2")]
    pub generation: Generation,
}

/// Domain randomisation (issue 28 item 4): each range set here replaces, clip by clip, the
/// single value of the section it names with a uniform draw from `[min, max]`. A model trained
/// on such a set has seen many cameras and many streets, which real footage brings (other
/// lenses, mounts, sensors, towns). The draws come from their own random stream
/// ([`SimConfig::for_clip`]), so a range of `[x, x]` makes exactly the clips that setting `x`
/// makes (tested); a clip's scene is then drawn as any clip of that configuration is.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RandomiseConfig {
    /// `camera.hfov_deg` range, degrees.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hfov_deg: Option<[f64; 2]>,
    /// `camera.height_m` range, metres.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub camera_height_m: Option<[f64; 2]>,
    /// `camera.pitch_deg` range, degrees.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pitch_deg: Option<[f64; 2]>,
    /// A factor on both ends of `lighting.brightness_min..max` (0.8 darker, 1.2 brighter).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub brightness_scale: Option<[f64; 2]>,
    /// `lighting.noise` range (0–255 amplitude).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise: Option<[f64; 2]>,
    /// `traffic.density` range.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub density: Option<[f64; 2]>,
}

/// (field name, the range if set, the bounds it must lie in).
type NamedRange = (&'static str, Option<[f64; 2]>, (f64, f64));

impl RandomiseConfig {
    /// No range is set: every clip uses the configuration as written.
    pub fn is_off(&self) -> bool {
        *self == RandomiseConfig::default()
    }

    /// Does it vary the camera (so no single calibration describes the data set)?
    pub fn varies_camera(&self) -> bool {
        self.hfov_deg.is_some() || self.camera_height_m.is_some() || self.pitch_deg.is_some()
    }

    /// Each range with its field name and the bounds [`SimConfig::check`] holds it to.
    fn ranges(&self) -> [NamedRange; 6] {
        [
            ("hfov_deg", self.hfov_deg, (30.0, 120.0)),
            ("camera_height_m", self.camera_height_m, (0.5, 3.0)),
            ("pitch_deg", self.pitch_deg, (-10.0, 15.0)),
            ("brightness_scale", self.brightness_scale, (0.2, 2.0)),
            ("noise", self.noise, (0.0, 40.0)),
            ("density", self.density, (0.0, 4.0)),
        ]
    }
}

/// A benchmark generation: the rules by which scenes are drawn. The generator version in
/// `dataset.json` ends in `+v2` or `+v3` accordingly (docs/scenarios.md says what each adds).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Generation {
    /// The perceptive planner with reactive agents (the embedded default benchmark).
    #[default]
    V2,
    /// v2 plus scenes where box geometry does not give the cause away: same-role twins in
    /// the cause's place told apart by pixels (turn signals, facing), one brake-lamp rule for
    /// every vehicle with a driver, nearer and larger distractors at junctions.
    V3,
}

impl Generation {
    pub fn is_v2(&self) -> bool {
        *self == Generation::V2
    }

    /// `v2` / `v3`: the build-metadata tag of the generator version.
    pub fn as_str(self) -> &'static str {
        match self {
            Generation::V2 => "v2",
            Generation::V3 => "v3",
        }
    }

    /// Parses `v2` / `v3` (the `causeway simulate --generator` value).
    pub fn parse(text: &str) -> anyhow::Result<Self> {
        match text {
            "v2" => Ok(Generation::V2),
            "v3" => Ok(Generation::V3),
            other => anyhow::bail!("unknown generator {other:?}: expected v2 or v3"),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ClipConfig {
    pub fps: f64,
    pub frames: u32,
    /// Planner time step target, seconds; the real step divides the frame interval exactly.
    pub sim_dt_s: f64,
    /// Length of the simulated episode the clip is cut from, seconds.
    pub episode_s: f64,
    /// Earliest and latest frame index at which the go→stop change may happen.
    pub onset_frame_min: u32,
    pub onset_frame_max: u32,
}

/// Relative weights; clip counts per scenario are the largest-remainder split of `--clips`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScenarioMix {
    pub crossing_vehicle: f64,
    pub crossing_pedestrian: f64,
    pub parked_vehicle: f64,
    pub congestion: f64,
    pub go: f64,
    pub stop_no_object: f64,
    pub multi_cause: f64,
}

/// How often each variant of a scenario occurs (docs/scenarios.md describes each one).
/// `pedestrian_*` are relative weights within crossing_pedestrian; the others are shares
/// (probabilities) within their scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VariantConfig {
    pub pedestrian_waiting: f64,
    pub pedestrian_behind_van: f64,
    pub pedestrian_crossing: f64,
    pub pedestrian_chain: f64,
    pub crossing_cyclist: f64,
    pub yielding_car: f64,
    pub cyclist_ahead: f64,
    pub lead_joins_queue: f64,
    pub queue_at_red_light: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraConfig {
    pub width: u32,
    pub height: u32,
    pub hfov_deg: f64,
    pub height_m: f64,
    pub pitch_deg: f64,
    pub forward_m: f64,
    pub jpeg_quality: u8,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LightingConfig {
    pub brightness_min: f64,
    pub brightness_max: f64,
    /// Largest warm (+) / cool (−) colour shift, as a fraction of each channel.
    pub tint_max: f64,
    /// Sun elevation range, degrees above the horizon (low sun = long contrasty shading).
    pub sun_elevation_min_deg: f64,
    pub sun_elevation_max_deg: f64,
    /// Per-pixel sensor noise amplitude (0–255 scale).
    pub noise: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrafficConfig {
    /// Multiplies every distractor count below.
    pub density: f64,
    pub sidewalk_pedestrians: [u32; 2],
    pub oncoming_vehicles: [u32; 2],
    pub parked_cars: [u32; 2],
    pub waiting_cross_cars: [u32; 2],
    pub trees: [u32; 2],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AppearanceConfig {
    /// Fleet colour shares: name → weight. Names: white, black, grey, silver, blue, red,
    /// green, beige, yellow.
    pub vehicle_colours: BTreeMap<String, f64>,
    /// Share of distractor vehicles that are vans/SUVs and buses/trucks.
    pub large_vehicle_share: f64,
    pub bus_share: f64,
    /// Share of pedestrians that are children.
    pub child_share: f64,
    pub asphalt_grey: [u8; 2],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EgoConfig {
    pub speed_mps: [f64; 2],
    pub max_accel: f64,
    pub comfortable_decel: f64,
    /// Range of the deceleration a driver stops with at a point (drawn per clip), m/s².
    pub stop_decel_mps2: [f64; 2],
    pub time_gap_s: [f64; 2],
    pub min_gap_m: f64,
    /// Time-to-conflict horizon for yielding, seconds.
    pub yield_horizon_s: f64,
    /// A constraint that takes at least this much off the free-road acceleration is a reaction.
    pub reaction_threshold: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DetectionsConfig {
    pub miss_rate: f64,
    /// Box jitter, standard deviation as a fraction of box size.
    pub jitter: f64,
    pub false_positives_per_frame: f64,
}

impl Default for ClipConfig {
    fn default() -> Self {
        Self {
            fps: 3.0,
            frames: 30,
            sim_dt_s: 0.05,
            episode_s: 24.0,
            onset_frame_min: 3,
            onset_frame_max: 6,
        }
    }
}

impl Default for ScenarioMix {
    fn default() -> Self {
        Self {
            crossing_vehicle: 1.0,
            crossing_pedestrian: 1.0,
            parked_vehicle: 1.0,
            congestion: 1.0,
            go: 1.0,
            stop_no_object: 0.5,
            multi_cause: 0.5,
        }
    }
}

impl Default for VariantConfig {
    fn default() -> Self {
        Self {
            pedestrian_waiting: 0.35,
            pedestrian_behind_van: 0.2,
            pedestrian_crossing: 0.25,
            pedestrian_chain: 0.2,
            crossing_cyclist: 0.25,
            yielding_car: 0.7,
            cyclist_ahead: 0.2,
            lead_joins_queue: 0.55,
            queue_at_red_light: 0.6,
        }
    }
}

impl Default for CameraConfig {
    fn default() -> Self {
        Self {
            width: 320,
            height: 180,
            hfov_deg: 75.0,
            height_m: 1.4,
            pitch_deg: 2.0,
            forward_m: 1.6,
            jpeg_quality: 90,
        }
    }
}

impl Default for LightingConfig {
    fn default() -> Self {
        Self {
            brightness_min: 0.6,
            brightness_max: 1.1,
            tint_max: 0.12,
            sun_elevation_min_deg: 10.0,
            sun_elevation_max_deg: 60.0,
            noise: 3.0,
        }
    }
}

impl Default for TrafficConfig {
    fn default() -> Self {
        Self {
            density: 1.0,
            sidewalk_pedestrians: [2, 6],
            oncoming_vehicles: [1, 3],
            parked_cars: [2, 6],
            waiting_cross_cars: [0, 2],
            trees: [4, 10],
        }
    }
}

impl Default for AppearanceConfig {
    fn default() -> Self {
        let shares = [
            ("white", 0.25),
            ("black", 0.19),
            ("grey", 0.17),
            ("silver", 0.10),
            ("blue", 0.10),
            ("red", 0.10),
            ("green", 0.03),
            ("beige", 0.04),
            ("yellow", 0.02),
        ];
        Self {
            vehicle_colours: shares.iter().map(|(n, w)| (n.to_string(), *w)).collect(),
            large_vehicle_share: 0.25,
            bus_share: 0.08,
            child_share: 0.12,
            asphalt_grey: [60, 110],
        }
    }
}

impl Default for EgoConfig {
    fn default() -> Self {
        Self {
            speed_mps: [8.0, 13.0],
            max_accel: 1.5,
            comfortable_decel: 2.0,
            stop_decel_mps2: [2.2, 3.2],
            time_gap_s: [1.0, 1.8],
            min_gap_m: 2.0,
            yield_horizon_s: 3.0,
            reaction_threshold: 0.4,
        }
    }
}

impl Default for DetectionsConfig {
    fn default() -> Self {
        Self {
            miss_rate: 0.08,
            jitter: 0.05,
            false_positives_per_frame: 0.3,
        }
    }
}

impl ScenarioMix {
    pub fn weight(&self, scenario: Scenario) -> f64 {
        match scenario {
            Scenario::CrossingVehicle => self.crossing_vehicle,
            Scenario::CrossingPedestrian => self.crossing_pedestrian,
            Scenario::ParkedVehicle => self.parked_vehicle,
            Scenario::Congestion => self.congestion,
            Scenario::Go => self.go,
            Scenario::StopNoObject => self.stop_no_object,
            Scenario::MultiCause => self.multi_cause,
            // Not a scene: the simulator never builds footage.
            Scenario::Footage => 0.0,
        }
    }
}

impl SimConfig {
    /// Parses a TOML configuration and checks that its values make sense.
    pub fn from_toml(text: &str) -> anyhow::Result<Self> {
        let config: SimConfig = toml::from_str(text).context("invalid simulator configuration")?;
        config.check()?;
        Ok(config)
    }

    pub fn from_file(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{}: cannot read config", path.display()))?;
        Self::from_toml(&text).with_context(|| format!("{}", path.display()))
    }

    /// The configuration as JSON, for `dataset.json`'s `generator.config`.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }

    /// The configuration clip `index` of a data set of `seed` is made with: this one, or under
    /// domain randomisation ([`RandomiseConfig`]) a copy with each randomised value drawn for
    /// the clip. The draws use their own stream of [`crate::clip::clip_rng`] (purpose 3), in a
    /// fixed order, so the same clip always gets the same camera and the scene's own random
    /// stream is not consumed. The copy has no ranges left: deriving it again returns it.
    pub fn for_clip(&self, seed: u64, index: usize) -> std::borrow::Cow<'_, SimConfig> {
        use rand::Rng as _;
        if self.randomise.is_off() {
            return std::borrow::Cow::Borrowed(self);
        }
        let mut rng = crate::clip::clip_rng(seed, index, 3);
        let r = &self.randomise;
        let mut cfg = self.clone();
        // Each range is drawn whether or not it is set, so setting one range never moves the
        // draws of another.
        let mut draw = |range: Option<[f64; 2]>| {
            let u: f64 = rng.random();
            range.map(|[lo, hi]| lo + u * (hi - lo))
        };
        if let Some(v) = draw(r.hfov_deg) {
            cfg.camera.hfov_deg = v;
        }
        if let Some(v) = draw(r.camera_height_m) {
            cfg.camera.height_m = v;
        }
        if let Some(v) = draw(r.pitch_deg) {
            cfg.camera.pitch_deg = v;
        }
        if let Some(v) = draw(r.brightness_scale) {
            cfg.lighting.brightness_min = self.lighting.brightness_min * v;
            cfg.lighting.brightness_max = self.lighting.brightness_max * v;
        }
        if let Some(v) = draw(r.noise) {
            cfg.lighting.noise = v;
        }
        if let Some(v) = draw(r.density) {
            cfg.traffic.density = v;
        }
        // The clip's configuration is one camera, one noise, one density: no ranges left, so
        // deriving it again changes nothing.
        cfg.randomise = RandomiseConfig::default();
        std::borrow::Cow::Owned(cfg)
    }

    /// Rejects values the simulator cannot honour, naming the field.
    pub fn check(&self) -> anyhow::Result<()> {
        for (name, range, (lo, hi)) in self.randomise.ranges() {
            if let Some([a, b]) = range {
                anyhow::ensure!(
                    a.is_finite() && b.is_finite() && a <= b && lo <= a && b <= hi,
                    "randomise.{name} must be [min, max] with min ≤ max, within [{lo}, {hi}]; got [{a}, {b}]"
                );
            }
        }
        let c = &self.clip;
        anyhow::ensure!(
            c.fps > 0.0 && c.fps <= 60.0,
            "clip.fps must be in (0, 60], got {}",
            c.fps
        );
        anyhow::ensure!(
            (6..=120).contains(&c.frames),
            "clip.frames must be in 6..=120, got {}",
            c.frames
        );
        anyhow::ensure!(
            c.sim_dt_s > 0.0 && c.sim_dt_s <= 0.2,
            "clip.sim_dt_s must be in (0, 0.2], got {}",
            c.sim_dt_s
        );
        anyhow::ensure!(
            c.onset_frame_min >= 1 && c.onset_frame_min <= c.onset_frame_max,
            "clip.onset_frame_min must be ≥ 1 and ≤ clip.onset_frame_max"
        );
        anyhow::ensure!(
            c.onset_frame_max + 3 <= c.frames,
            "clip.onset_frame_max + 3 must be ≤ clip.frames (three stop frames after the change)"
        );
        let clip_len = f64::from(c.frames) / c.fps;
        anyhow::ensure!(
            c.episode_s >= clip_len + 2.0 && c.episode_s <= 120.0,
            "clip.episode_s must be at least the clip length + 2 s ({:.1} s) and ≤ 120",
            clip_len + 2.0
        );
        let weights: Vec<f64> = Scenario::SIMULATED
            .iter()
            .map(|s| self.scenario_mix.weight(*s))
            .collect();
        anyhow::ensure!(
            weights.iter().all(|w| w.is_finite() && *w >= 0.0) && weights.iter().sum::<f64>() > 0.0,
            "scenario_mix weights must be finite, ≥ 0 and not all 0"
        );
        let v = &self.variants;
        let pedestrian = [
            v.pedestrian_waiting,
            v.pedestrian_behind_van,
            v.pedestrian_crossing,
            v.pedestrian_chain,
        ];
        anyhow::ensure!(
            pedestrian.iter().all(|w| w.is_finite() && *w >= 0.0)
                && pedestrian.iter().sum::<f64>() > 0.0,
            "variants.pedestrian_* weights must be finite, ≥ 0 and not all 0"
        );
        for (name, share) in [
            ("crossing_cyclist", v.crossing_cyclist),
            ("yielding_car", v.yielding_car),
            ("cyclist_ahead", v.cyclist_ahead),
            ("lead_joins_queue", v.lead_joins_queue),
            ("queue_at_red_light", v.queue_at_red_light),
        ] {
            anyhow::ensure!(
                (0.0..=1.0).contains(&share),
                "variants.{name} is a share and must be in [0, 1], got {share}"
            );
        }
        let cam = &self.camera;
        anyhow::ensure!(
            (16..=4096).contains(&cam.width) && (16..=4096).contains(&cam.height),
            "camera.width and camera.height must be in 16..=4096"
        );
        anyhow::ensure!(
            cam.hfov_deg >= 20.0 && cam.hfov_deg <= 140.0,
            "camera.hfov_deg must be in [20, 140], got {}",
            cam.hfov_deg
        );
        anyhow::ensure!(
            cam.height_m >= 0.5 && cam.height_m <= 4.0,
            "camera.height_m must be in [0.5, 4], got {}",
            cam.height_m
        );
        anyhow::ensure!(
            cam.pitch_deg.abs() <= 20.0,
            "camera.pitch_deg must be in [-20, 20], got {}",
            cam.pitch_deg
        );
        anyhow::ensure!(
            (1..=100).contains(&cam.jpeg_quality),
            "camera.jpeg_quality must be in 1..=100"
        );
        let l = &self.lighting;
        anyhow::ensure!(
            l.brightness_min > 0.0
                && l.brightness_min <= l.brightness_max
                && l.brightness_max <= 2.0,
            "lighting.brightness_min/max must satisfy 0 < min ≤ max ≤ 2"
        );
        anyhow::ensure!(
            (0.0..=0.5).contains(&l.tint_max),
            "lighting.tint_max must be in [0, 0.5]"
        );
        anyhow::ensure!(
            l.sun_elevation_min_deg <= l.sun_elevation_max_deg
                && l.sun_elevation_min_deg >= 0.0
                && l.sun_elevation_max_deg <= 90.0,
            "lighting.sun_elevation_min/max_deg must satisfy 0 ≤ min ≤ max ≤ 90"
        );
        anyhow::ensure!(
            (0.0..=40.0).contains(&l.noise),
            "lighting.noise must be in [0, 40]"
        );
        let t = &self.traffic;
        anyhow::ensure!(
            t.density >= 0.0 && t.density <= 5.0,
            "traffic.density must be in [0, 5]"
        );
        for (name, r) in [
            ("sidewalk_pedestrians", t.sidewalk_pedestrians),
            ("oncoming_vehicles", t.oncoming_vehicles),
            ("parked_cars", t.parked_cars),
            ("waiting_cross_cars", t.waiting_cross_cars),
            ("trees", t.trees),
        ] {
            anyhow::ensure!(
                r[0] <= r[1] && r[1] <= 40,
                "traffic.{name} must be [min, max] with min ≤ max ≤ 40"
            );
        }
        let a = &self.appearance;
        anyhow::ensure!(
            !a.vehicle_colours.is_empty()
                && a.vehicle_colours
                    .values()
                    .all(|w| w.is_finite() && *w >= 0.0)
                && a.vehicle_colours.values().sum::<f64>() > 0.0,
            "appearance.vehicle_colours needs at least one positive weight"
        );
        for name in a.vehicle_colours.keys() {
            anyhow::ensure!(
                crate::appearance::named_colour(name).is_some(),
                "appearance.vehicle_colours: unknown colour {name:?}"
            );
        }
        for (name, v) in [
            ("large_vehicle_share", a.large_vehicle_share),
            ("bus_share", a.bus_share),
            ("child_share", a.child_share),
        ] {
            anyhow::ensure!(
                (0.0..=1.0).contains(&v),
                "appearance.{name} must be in [0, 1]"
            );
        }
        anyhow::ensure!(
            a.asphalt_grey[0] <= a.asphalt_grey[1],
            "appearance.asphalt_grey must be [min, max]"
        );
        let e = &self.ego;
        anyhow::ensure!(
            e.speed_mps[0] >= 4.0 && e.speed_mps[0] <= e.speed_mps[1] && e.speed_mps[1] <= 20.0,
            "ego.speed_mps must be [min, max] within [4, 20]"
        );
        anyhow::ensure!(
            e.max_accel > 0.2 && e.max_accel <= 5.0,
            "ego.max_accel must be in (0.2, 5]"
        );
        anyhow::ensure!(
            e.comfortable_decel > 0.5 && e.comfortable_decel <= 8.0,
            "ego.comfortable_decel must be in (0.5, 8]"
        );
        anyhow::ensure!(
            e.stop_decel_mps2[0] >= 1.0
                && e.stop_decel_mps2[0] <= e.stop_decel_mps2[1]
                && e.stop_decel_mps2[1] <= 6.0,
            "ego.stop_decel_mps2 must be [min, max] within [1, 6]"
        );
        anyhow::ensure!(
            e.time_gap_s[0] > 0.0 && e.time_gap_s[0] <= e.time_gap_s[1] && e.time_gap_s[1] <= 5.0,
            "ego.time_gap_s must be [min, max] within (0, 5]"
        );
        anyhow::ensure!(
            e.min_gap_m >= 0.5 && e.min_gap_m <= 10.0,
            "ego.min_gap_m must be in [0.5, 10]"
        );
        anyhow::ensure!(
            e.yield_horizon_s >= 1.0 && e.yield_horizon_s <= 8.0,
            "ego.yield_horizon_s must be in [1, 8]"
        );
        anyhow::ensure!(
            e.reaction_threshold > 0.0 && e.reaction_threshold <= 3.0,
            "ego.reaction_threshold must be in (0, 3]"
        );
        let d = &self.detections;
        anyhow::ensure!(
            (0.0..=1.0).contains(&d.miss_rate),
            "detections.miss_rate must be in [0, 1]"
        );
        anyhow::ensure!(
            (0.0..=1.0).contains(&d.jitter),
            "detections.jitter must be in [0, 1]"
        );
        anyhow::ensure!(
            (0.0..=20.0).contains(&d.false_positives_per_frame),
            "detections.false_positives_per_frame must be in [0, 20]"
        );
        Ok(())
    }
}

/// The default configuration with comments; `SimConfig::from_toml(DEFAULT_CONFIG_TOML)` equals
/// `SimConfig::default()` (tested).
pub const DEFAULT_CONFIG_TOML: &str = r#"# causeway-sim configuration. Every field is optional; missing ones take these defaults.
# Copy this file and change a few numbers for a shifted test set (e.g. another camera,
# lighting.brightness_max = 0.7 for dusk, traffic.density = 2.0 for busy streets).

generation = "v2"      # benchmark generation: v2 (the embedded default benchmark) or v3, where
                       # box geometry does not give the cause away (docs/scenarios.md);
                       # `causeway simulate --generator v3` sets it too

[clip]
fps = 3.0              # frames per second (the paper samples HDD at 3 fps)
frames = 30            # frames per clip (30 at 3 fps = 10 s: room for a full stop and a restart)
sim_dt_s = 0.05        # planner step target; the real step divides 1/fps exactly
episode_s = 24.0       # length of the simulated episode each clip is cut from, seconds
onset_frame_min = 3    # the go→stop change happens at a frame in [min, max], so stop clips
onset_frame_max = 6    # have go frames before it and ≥ 3 stop frames after it

[scenario_mix]         # relative weights of the scenarios (0 disables one)
crossing_vehicle = 1.0     # a car from the right crosses an uncontrolled junction, the ego
                           # yields; often a car from the left on a collision course gives way
crossing_pedestrian = 1.0  # a pedestrian waiting at a zebra kerb (crosses once the ego stopped),
                           # stepping out from behind a van, or crossing; see docs/scenarios.md
parked_vehicle = 1.0       # a car double-parked in the ego lane, the ego slows and deviates
congestion = 1.0           # the lead vehicle brakes (brake lights) and stops, often in a queue
go = 1.0                   # no interaction, only distractors (incl. cars that give way)
stop_no_object = 0.5       # red light or stop sign (often queued behind a lead at the light)
multi_cause = 0.5          # pedestrians crossing one after another: only removing the whole
                           # group frees the ego, and the group is minimal

[variants]             # how often each variant of a scenario occurs (docs/scenarios.md)
pedestrian_waiting = 0.35     # crossing_pedestrian, relative weights: waiting at a zebra kerb,
pedestrian_behind_van = 0.2   # stepping out from behind a parked van,
pedestrian_crossing = 0.25    # already crossing,
pedestrian_chain = 0.2        # crossing in front of a lead car, which stops; the ego stops behind it
crossing_cyclist = 0.25       # crossing_vehicle: share with a cyclist from the right as the cause
yielding_car = 0.7            # crossing_vehicle: share with a car from the left that gives way
cyclist_ahead = 0.2           # congestion: share following a slow cyclist instead of a braking lead
lead_joins_queue = 0.55       # congestion: share of stopping leads that join a standing queue
queue_at_red_light = 0.6      # stop_no_object: share of red-from-start lights with a lead queued

[camera]               # pinhole dash camera on the ego
width = 320            # image size, pixels
height = 180
hfov_deg = 75.0        # horizontal field of view, degrees (60–100 for dash cams); at 75° and
                       # 320 px a 1.2 m child at 20 m is 12.5 px tall, a lit 0.3 m lamp at 30 m 2 px
height_m = 1.4         # optical centre above the road, metres
pitch_deg = 2.0        # downward pitch, degrees
forward_m = 1.6        # ahead of the ego's rear axle, metres
jpeg_quality = 90      # JPEG quality of the frames (fixed, so output is deterministic)

[lighting]
brightness_min = 0.6   # global brightness range (0.5 dusk … 1.1 bright day)
brightness_max = 1.1
tint_max = 0.12        # largest warm/cool colour shift per channel
sun_elevation_min_deg = 10.0  # sun elevation range; low sun = strong face shading
sun_elevation_max_deg = 60.0
noise = 3.0            # sensor noise amplitude (0–255)

[traffic]              # distractor counts, [min, max] per clip, scaled by density
density = 1.0
sidewalk_pedestrians = [2, 6]
oncoming_vehicles = [1, 3]
parked_cars = [2, 6]         # at the curb, in the parking strip
waiting_cross_cars = [0, 2]  # standing on the cross street at intersections
trees = [4, 10]

[appearance]
large_vehicle_share = 0.25  # share of distractor vehicles that are vans/SUVs
bus_share = 0.08            # share that are buses/box trucks
child_share = 0.12          # share of pedestrians that are children
asphalt_grey = [60, 110]    # road grey level range (8-bit)

[appearance.vehicle_colours]  # fleet colour shares (weights)
beige = 0.04
black = 0.19
blue = 0.1
green = 0.03
grey = 0.17
red = 0.1
silver = 0.1
white = 0.25
yellow = 0.02

[ego]                  # the reactive ego planner (IDM car following + yielding)
speed_mps = [8.0, 13.0]    # desired cruising speed range, m/s
max_accel = 1.5            # IDM maximum acceleration, m/s²
comfortable_decel = 2.0    # IDM comfortable deceleration, m/s²
stop_decel_mps2 = [2.2, 3.2]  # a driver carries on until stopping at a point needs this much
                              # (drawn per clip), then brakes; also IDM's braking term
time_gap_s = [1.0, 1.8]    # IDM desired time gap range, s
min_gap_m = 2.0            # IDM minimum gap, m
yield_horizon_s = 3.0      # yield to agents perceived (constant velocity) to enter the path within this time
reaction_threshold = 0.4   # a constraint taking ≥ this off the free acceleration (m/s²) = stop

# [randomise]          # domain randomisation: per clip, draw these from [min, max] instead
                       # of the single values above (sim/configs/domain-randomised.toml)
# hfov_deg = [60.0, 95.0]
# camera_height_m = [1.1, 1.7]
# pitch_deg = [0.0, 4.5]
# brightness_scale = [0.75, 1.1]   # a factor on lighting.brightness_min and _max
# noise = [1.0, 8.0]
# density = [0.7, 2.2]

[detections]           # --detections: noisy detector output without track ids
miss_rate = 0.08       # base probability of missing a box (higher when small or occluded)
jitter = 0.05          # box jitter, std as a fraction of box size
false_positives_per_frame = 0.3
"#;
