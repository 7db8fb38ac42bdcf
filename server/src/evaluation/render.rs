//! Layouts of a [`Table`]: one line per scenario × method, one column per metric, so a
//! scenario's methods sit under each other and compare at a glance (the paper's and
//! RiskBench's tables put methods in rows too). Percentages with one decimal; `—` where a
//! metric is undefined for that scenario (e.g. FA where the ego stops for an object). The
//! causal contrast (`dP risk`, `dP other`: mean ΔP(go) for removing a risk object and a
//! non-risk object) is in P(go) units with a sign, three decimals. Every value is followed by
//! its clip-bootstrap 95 % interval, `55.0 [41.2–68.9]` (cells are at least two spaces apart,
//! so a line splits into its cells on double spaces); `clips` is the number of clips behind the line. `coverage` is
//! the share of samples where the method named an object (the rest are abstentions, which Acc
//! still ranks by the method's fallback scores). A learned method's name carries its
//! supervision in short ("(simulator-supervised)", "(weakly supervised)"; issue 28) wherever it
//! is printed, and a block under the table says each one in full: a number is read beside what
//! its model was taught with. The JSON keeps `method` as it was and adds `supervision`.

use causeway_core::metrics::Metrics;

use super::Table;

/// Column headers, in order.
pub const COLUMNS: [&str; 11] = [
    "scenario", "method", "clips", "samples", "coverage", "Acc@0.5", "Acc@0.75", "mAcc", "F1",
    "FA", "faithful",
];
const GO_STOP: &str = "go/stop";
const CONTRAST: [&str; 2] = ["dP risk", "dP other"];

fn percent(value: Option<f64>) -> String {
    value.map_or_else(|| "—".to_owned(), |v| format!("{:.1}", v * 100.0))
}

fn delta(value: Option<f64>) -> String {
    value.map_or_else(|| "—".to_owned(), |v| format!("{v:+.3}"))
}

/// A percentage with its interval, `55.0 [41.2–68.9]`.
fn percent_ci(value: Option<f64>, ci: Option<[f64; 2]>) -> String {
    match (value, ci) {
        (Some(_), Some([lo, hi])) => {
            format!("{} [{:.1}–{:.1}]", percent(value), lo * 100.0, hi * 100.0)
        }
        _ => percent(value),
    }
}

/// A signed P(go) change with its interval.
fn delta_ci(value: Option<f64>, ci: Option<[f64; 2]>) -> String {
    match (value, ci) {
        (Some(_), Some([lo, hi])) => {
            format!("{} [{lo:+.3}–{hi:+.3}]", delta(value))
        }
        _ => delta(value),
    }
}

/// The cells of every line, header first.
pub fn cells(table: &Table) -> Vec<Vec<String>> {
    let mut header: Vec<String> = COLUMNS.iter().map(|s| (*s).to_owned()).collect();
    header.push(GO_STOP.to_owned());
    header.extend(CONTRAST.iter().map(|s| (*s).to_owned()));
    let mut lines = vec![header];
    for scenario in &table.scenarios {
        for method in &table.methods {
            let Some(m) = method.scenarios.get(scenario) else {
                continue;
            };
            lines.push(line(scenario.as_str(), &display_name(method), m));
        }
    }
    lines
}

/// A method as the tables name it: an oracle-state baseline is marked, so nobody reads it as a
/// peer; a learned method says what it was trained with, so nobody reads a simulator-supervised
/// number as the paper's weakly supervised setting.
pub fn display_name(method: &super::MethodRow) -> String {
    if method.oracle_state {
        format!("{} (oracle state)", method.method)
    } else if is_learned(method) {
        format!("{} ({})", method.method, method.supervision.short())
    } else {
        method.method.clone()
    }
}

/// A row of a trained model (intervention or attention), as opposed to a rule baseline.
fn is_learned(method: &super::MethodRow) -> bool {
    method.kind != super::MethodKind::Baseline
}

/// What each learned method was trained with, in full, one line each; then the rules.
fn supervision_lines(table: &Table) -> Vec<String> {
    let mut lines: Vec<String> = table
        .methods
        .iter()
        .filter(|m| is_learned(m))
        .map(|m| format!("{}: {}", m.method, m.supervision))
        .collect();
    if table.methods.iter().any(|m| !is_learned(m)) {
        lines.push(format!(
            "the other rows: {}",
            causeway_core::supervision::Supervision::Rule
        ));
    }
    lines
}

fn line(scenario: &str, method: &str, m: &Metrics) -> Vec<String> {
    let ci = &m.ci95;
    vec![
        scenario.to_owned(),
        method.to_owned(),
        m.clips.to_string(),
        m.counts.samples.to_string(),
        percent_ci(m.coverage, ci.coverage),
        percent_ci(m.acc_50, ci.acc_50),
        percent_ci(m.acc_75, ci.acc_75),
        percent_ci(m.macc, ci.macc),
        percent_ci(m.f1, ci.f1),
        percent_ci(m.false_alarm, ci.false_alarm),
        percent_ci(m.faithfulness, ci.faithfulness),
        percent_ci(m.go_stop_accuracy, ci.go_stop_accuracy),
        delta_ci(m.d_risk, ci.d_risk),
        delta_ci(m.d_nonrisk, ci.d_nonrisk),
    ]
}

/// Go/stop accuracy of every method that has one, side by side per scenario: the driving
/// model beside the frames-only ego-motion rule it must beat.
pub fn go_stop_cells(table: &Table) -> Option<Vec<Vec<String>>> {
    let methods: Vec<&super::MethodRow> = table
        .methods
        .iter()
        .filter(|m| m.scenarios.values().any(|s| s.go_stop_accuracy.is_some()))
        .collect();
    if methods.is_empty() {
        return None;
    }
    let mut header = vec!["scenario".to_owned()];
    header.extend(methods.iter().map(|m| display_name(m)));
    let mut lines = vec![header];
    for scenario in &table.scenarios {
        let mut line = vec![scenario.as_str().to_owned()];
        for method in &methods {
            let m = method.scenarios.get(scenario);
            line.push(percent_ci(
                m.and_then(|m| m.go_stop_accuracy),
                m.and_then(|m| m.ci95.go_stop_accuracy),
            ));
        }
        lines.push(line);
    }
    Some(lines)
}

/// Each method's flag rule, one line each (docs/metrics.md: one rule, per-method thresholds).
fn flag_rules(table: &Table) -> Vec<String> {
    table
        .methods
        .iter()
        .filter(|m| !m.flag_rule.is_empty())
        .map(|m| format!("{}: {}", m.method, m.flag_rule))
        .collect()
}

fn caption(table: &Table) -> String {
    format!(
        "data set {:?}, {} split, T = {}, threshold {}; metrics in %, each with its 95 % interval from {} clip-bootstrap resamples (seed {})",
        table.dataset,
        crate::db::enum_text(&table.split).unwrap_or_default(),
        table.window_len,
        table.threshold,
        super::bootstrap::RESAMPLES,
        super::bootstrap::SEED
    )
}

/// An aligned plain-text table (text columns left-aligned, numbers right-aligned), then the
/// tracking metrics when a tracker made the data set's tracks.
pub fn text(table: &Table) -> String {
    let mut out = format!("{}\n", caption(table));
    out.push_str(&aligned(&cells(table), 2));
    if table.methods.is_empty() {
        out.push_str(
            "(no methods: no inference results are stored and no baselines are built in)\n",
        );
    }
    for note in &table.notes {
        out.push_str(&format!("({note})\n"));
    }
    if let Some(lines) = go_stop_cells(table) {
        out.push_str("\ngo/stop accuracy, % (the ego-motion rule reads the frames only)\n");
        out.push_str(&aligned(&lines, 1));
    }
    let trained = supervision_lines(table);
    if !trained.is_empty() {
        out.push_str(
            "\nwhat each method was trained with (its supervision; docs/model-contract.md):\n",
        );
        for line in trained {
            out.push_str(&format!("  {line}\n"));
        }
    }
    let rules = flag_rules(table);
    if !rules.is_empty() {
        out.push_str("\nwhen each method names an object (its flag rule; docs/metrics.md):\n");
        for rule in rules {
            out.push_str(&format!("  {rule}\n"));
        }
    }
    if let Some(lines) = tracking_cells(table) {
        out.push_str(&format!("\n{}\n", tracking_caption(table)));
        out.push_str(&aligned(&lines, 1));
    }
    out
}

fn tracking_caption(table: &Table) -> String {
    let Some(t) = &table.tracking else {
        return String::new();
    };
    let source = match t.provenance.detections {
        causeway_core::DetectionSource::Detections => "the data set's detections".to_owned(),
        causeway_core::DetectionSource::Detector => format!(
            "detector {}",
            t.provenance.detector.as_deref().unwrap_or("(unnamed)")
        ),
    };
    format!(
        "tracking: {} over {source}, against the ground truth of {:?} (ground-truth boxes under {} px high ignored); metrics in %",
        t.provenance.tracker,
        t.provenance.source_dataset,
        t.options.min_gt_height.unwrap_or(0.0)
    )
}

/// The tracking metrics' lines, header first: one per scenario, then `all`.
pub fn tracking_cells(table: &Table) -> Option<Vec<Vec<String>>> {
    let t = table.tracking.as_ref()?;
    let header = [
        "scenario", "HOTA", "DetA", "AssA", "LocA", "MOTA", "IDF1", "IDSW", "FP", "FN", "GT boxes",
    ];
    let mut lines = vec![header.iter().map(|s| (*s).to_owned()).collect::<Vec<_>>()];
    let rows = t
        .scenarios
        .iter()
        .map(|(s, m)| (s.as_str(), m))
        .chain([("all", &t.all)]);
    for (name, m) in rows {
        lines.push(vec![
            name.to_owned(),
            percent(m.hota),
            percent(m.deta),
            percent(m.assa),
            percent(m.loca),
            percent(m.mota),
            percent(m.idf1),
            m.id_switches.to_string(),
            m.fp.to_string(),
            m.fn_.to_string(),
            m.gt_dets.to_string(),
        ]);
    }
    Some(lines)
}

/// Tables of the same clips with tracks from different sources (ground truth, a tracker on
/// noisy detections, a tracker on a detector), side by side: one line per data set, the first
/// intervention method's Acc@0.5 / Acc@0.75 / mAcc in each of the paper's four scenarios, and
/// the tracking metrics over all clips.
pub fn comparison_cells(tables: &[Table]) -> Vec<Vec<String>> {
    use causeway_core::Scenario;
    let mut header = vec![
        "data set".to_owned(),
        "tracks".to_owned(),
        "method".to_owned(),
    ];
    for s in Scenario::BENCHMARK {
        for m in ["Acc@0.5", "Acc@0.75", "mAcc"] {
            header.push(format!("{} {m}", short_scenario(s)));
        }
    }
    header.extend(["HOTA", "MOTA", "IDF1"].map(str::to_owned));
    let mut lines = vec![header];
    for table in tables {
        let source = match &table.tracking {
            None => "ground truth".to_owned(),
            Some(t) => match t.provenance.detections {
                causeway_core::DetectionSource::Detections => "tracker on detections".to_owned(),
                causeway_core::DetectionSource::Detector => format!(
                    "tracker on {}",
                    t.provenance.detector.as_deref().unwrap_or("a detector")
                ),
            },
        };
        let method = table
            .methods
            .iter()
            .find(|m| m.kind == super::MethodKind::Intervention);
        let mut line = vec![
            table.dataset.clone(),
            source,
            method.map_or_else(|| "—".to_owned(), display_name),
        ];
        for s in Scenario::BENCHMARK {
            let m = method.and_then(|m| m.scenarios.get(&s));
            line.push(percent(m.and_then(|m| m.acc_50)));
            line.push(percent(m.and_then(|m| m.acc_75)));
            line.push(percent(m.and_then(|m| m.macc)));
        }
        let all = table.tracking.as_ref().map(|t| &t.all);
        line.push(percent(all.and_then(|a| a.hota)));
        line.push(percent(all.and_then(|a| a.mota)));
        line.push(percent(all.and_then(|a| a.idf1)));
        lines.push(line);
    }
    lines
}

/// [`comparison_cells`] as aligned text with its caption.
pub fn comparison_text(tables: &[Table]) -> String {
    let split = tables
        .first()
        .and_then(|t| crate::db::enum_text(&t.split).ok())
        .unwrap_or_default();
    format!(
        "the same clips, tracks from each source side by side ({split} split; CV crossing vehicle, CP crossing pedestrian, PV parked vehicle, C congestion; metrics in %)\n{}",
        aligned(&comparison_cells(tables), 3)
    )
}

fn short_scenario(s: causeway_core::Scenario) -> &'static str {
    use causeway_core::Scenario;
    match s {
        Scenario::CrossingVehicle => "CV",
        Scenario::CrossingPedestrian => "CP",
        Scenario::ParkedVehicle => "PV",
        Scenario::Congestion => "C",
        other => other.as_str(),
    }
}

/// Lines of cells as aligned text: the first `text_columns` left-aligned, the rest right.
fn aligned(lines: &[Vec<String>], text_columns: usize) -> String {
    let columns = lines.first().map_or(0, Vec::len);
    let widths: Vec<usize> = (0..columns)
        .map(|c| {
            lines
                .iter()
                .map(|l| l.get(c).map_or(0, |cell| cell.chars().count()))
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut out = String::new();
    for (i, cells) in lines.iter().enumerate() {
        let row: Vec<String> = cells
            .iter()
            .enumerate()
            .map(|(c, cell)| {
                let pad = widths
                    .get(c)
                    .copied()
                    .unwrap_or(0)
                    .saturating_sub(cell.chars().count());
                if c < text_columns {
                    format!("{cell}{}", " ".repeat(pad))
                } else {
                    format!("{}{cell}", " ".repeat(pad))
                }
            })
            .collect();
        out.push_str(row.join("  ").trim_end());
        out.push('\n');
        if i == 0 {
            out.push_str(
                &widths
                    .iter()
                    .map(|w| "-".repeat(*w))
                    .collect::<Vec<_>>()
                    .join("  "),
            );
            out.push('\n');
        }
    }
    out
}

/// A GitHub-flavoured markdown table with a caption line (and the tracking metrics when a
/// tracker made the data set's tracks).
pub fn markdown(table: &Table) -> String {
    let mut out = format!("{}\n\n", caption(table));
    out.push_str(&markdown_lines(&cells(table), 2));
    for note in &table.notes {
        out.push_str(&format!("\n({note})\n"));
    }
    if let Some(lines) = go_stop_cells(table) {
        out.push_str("\ngo/stop accuracy, % (the ego-motion rule reads the frames only)\n\n");
        out.push_str(&markdown_lines(&lines, 1));
    }
    let trained = supervision_lines(table);
    if !trained.is_empty() {
        out.push_str(
            "\nWhat each method was trained with (its supervision; docs/model-contract.md):\n\n",
        );
        for line in trained {
            out.push_str(&format!("- {line}\n"));
        }
    }
    let rules = flag_rules(table);
    if !rules.is_empty() {
        out.push_str("\nWhen each method names an object (its flag rule; docs/metrics.md):\n\n");
        for rule in rules {
            out.push_str(&format!("- {rule}\n"));
        }
    }
    if let Some(lines) = tracking_cells(table) {
        out.push_str(&format!("\n{}\n\n", tracking_caption(table)));
        out.push_str(&markdown_lines(&lines, 1));
    }
    out
}

/// [`comparison_cells`] as markdown.
pub fn comparison_markdown(tables: &[Table]) -> String {
    markdown_lines(&comparison_cells(tables), 3)
}

fn markdown_lines(lines: &[Vec<String>], text_columns: usize) -> String {
    let mut out = String::new();
    for (i, cells) in lines.iter().enumerate() {
        let escaped: Vec<String> = cells.iter().map(|c| c.replace('|', "\\|")).collect();
        out.push_str(&format!("| {} |\n", escaped.join(" | ")));
        if i == 0 {
            let rule: Vec<&str> = (0..cells.len())
                .map(|c| if c < text_columns { ":---" } else { "---:" })
                .collect();
            out.push_str(&format!("| {} |\n", rule.join(" | ")));
        }
    }
    out
}
