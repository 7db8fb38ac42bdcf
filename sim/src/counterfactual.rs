//! Counterfactual ground truth: the ego re-simulated with agents removed. Because non-ego
//! agents are scripted independently of everything else, "the world without agent k" is just
//! the same agent list minus k. An agent that never produced a planner constraint in the
//! factual run cannot change it (the acceleration is a minimum over constraints), so its
//! counterfactual is the factual run itself — exact, and it saves most of the re-simulation.

use causeway_core::Behaviour;

use crate::agents::Agent;
use crate::ego::{self, EgoParams, EgoRun};
use crate::world::World;

/// The per-frame view of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameSeries {
    pub behaviour: Vec<Behaviour>,
    pub speed: Vec<f64>,
}

impl FrameSeries {
    pub fn from_run(run: &EgoRun, frame_steps: &[usize]) -> Self {
        let mut behaviour = Vec::with_capacity(frame_steps.len());
        let mut speed = Vec::with_capacity(frame_steps.len());
        for &k in frame_steps {
            let s = run.steps.get(k).or(run.steps.last());
            behaviour.push(if s.is_some_and(|s| s.reacting) {
                Behaviour::Stop
            } else {
                Behaviour::Go
            });
            speed.push(s.map_or(0.0, |s| s.speed));
        }
        Self { behaviour, speed }
    }

    /// Any `stop` among the frames `start..=end`.
    pub fn stops_within(&self, start: u32, end: u32) -> bool {
        self.behaviour
            .iter()
            .enumerate()
            .any(|(i, b)| (start as usize..=end as usize).contains(&i) && *b == Behaviour::Stop)
    }
}

#[derive(Debug)]
pub struct Resimulator<'a> {
    pub world: &'a World,
    pub agents: &'a [Agent],
    pub params: &'a EgoParams,
    pub dt: f64,
    pub steps: usize,
    pub factual: &'a EgoRun,
}

impl Resimulator<'_> {
    /// The ego run without the agents in `removed` (indices).
    pub fn without(&self, removed: &[usize]) -> EgoRun {
        if removed
            .iter()
            .all(|&i| !self.factual.influencers.get(i).copied().unwrap_or(false))
        {
            return self.factual.clone();
        }
        let mut mask = vec![false; self.agents.len()];
        for &i in removed {
            if let Some(m) = mask.get_mut(i) {
                *m = true;
            }
        }
        ego::simulate(
            self.world,
            self.agents,
            &mask,
            self.params,
            self.dt,
            self.steps,
        )
    }
}
