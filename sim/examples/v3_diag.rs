//! Diagnostics for benchmark v3's crossing-vehicle scenes: which variant each accepted clip
//! is, how many proposals it took, and where the cause's box sits in the stop windows.
use causeway_core::Scenario;
use causeway_sim::clip::label_clip;
use causeway_sim::{Generation, SimConfig};

fn main() {
    let cfg = SimConfig {
        generation: Generation::V3,
        ..SimConfig::default()
    };
    let scenario = match std::env::args().nth(1).as_deref() {
        Some("cp") => Scenario::CrossingPedestrian,
        _ => Scenario::CrossingVehicle,
    };
    if let Some(one) = std::env::args().nth(2) {
        let i: usize = one.parse().expect("clip index");
        let (clip, acc, _) = label_clip(&cfg, 3302, i, scenario).expect("clip");
        for f in 0..clip.frames.len() as u32 {
            let mut line = format!(
                "f{f:02} {:?} v={:.1}:",
                clip.frames[f as usize].behaviour,
                clip.frames[f as usize].ego.map_or(0.0, |e| e.speed_mps)
            );
            for t in &clip.tracks {
                if let Some(b) = t.boxes.iter().find(|b| b.frame == f) {
                    let a = acc
                        .spec
                        .agents
                        .iter()
                        .find(|a| a.id == t.id)
                        .expect("agent");
                    let tag = if clip.risk_objects.contains(&t.id) {
                        "*"
                    } else {
                        ""
                    };
                    line += &format!(
                        " {tag}{:?}{}[{:.0},{:.0},{:.0},{:.0}]",
                        a.kind,
                        if a.turn_signal { "s" } else { "" },
                        b.bbox[0],
                        b.bbox[1],
                        b.bbox[2],
                        b.bbox[3]
                    );
                }
            }
            println!("{line}");
        }
        return;
    }
    for i in 0..40 {
        let (clip, acc, attempts) = label_clip(&cfg, 3302, i, scenario).expect("clip");
        let risk = clip.risk_objects.first().copied();
        let cause = acc.spec.agents.iter().find(|a| Some(a.id) == risk);
        let w = clip.labelled_window;
        let boxes: Vec<String> = clip
            .tracks
            .iter()
            .filter(|t| Some(t.id) == risk)
            .flat_map(|t| {
                t.boxes
                    .iter()
                    .filter(|b| w.is_some_and(|w| w.contains(b.frame)))
                    .map(|b| {
                        format!(
                            "{}:{:.0},{:.0},{:.0}",
                            b.frame, b.bbox[0], b.bbox[2], b.bbox[3]
                        )
                    })
                    .collect::<Vec<_>>()
            })
            .collect();
        let chain = acc
            .spec
            .agents
            .iter()
            .any(|a| a.reaction.watches().is_some());
        println!(
            "clip {i}: attempts {attempts}, chain {chain}, signal {:?}, kind {:?}, window {:?}, cause boxes {}",
            cause.map(|a| a.turn_signal),
            cause.map(|a| a.kind),
            w.map(|w| (w.start, w.end)),
            boxes.join(" ")
        );
    }
}
