//! Layouts of a [`Table`]: one line per scenario × method, one column per metric, so a
//! scenario's methods sit under each other and compare at a glance (the paper's and
//! RiskBench's tables put methods in rows too). Percentages with one decimal; `—` where a
//! metric is undefined for that scenario (e.g. FA where the ego stops for an object). The
//! causal contrast (`dP risk`, `dP other`: mean ΔP(go) for removing a risk object and a
//! non-risk object) is in P(go) units with a sign, three decimals.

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
            // An oracle-state baseline is marked where it is named, so nobody reads it as a peer.
            let name = if method.oracle_state {
                format!("{} (oracle state)", method.method)
            } else {
                method.method.clone()
            };
            lines.push(line(
                scenario.as_str(),
                &name,
                table.clips.get(scenario).copied().unwrap_or(0),
                m,
            ));
        }
    }
    lines
}

fn line(scenario: &str, method: &str, clips: usize, m: &Metrics) -> Vec<String> {
    vec![
        scenario.to_owned(),
        method.to_owned(),
        clips.to_string(),
        m.counts.samples.to_string(),
        percent(m.coverage),
        percent(m.acc_50),
        percent(m.acc_75),
        percent(m.macc),
        percent(m.f1),
        percent(m.false_alarm),
        percent(m.faithfulness),
        percent(m.go_stop_accuracy),
        delta(m.d_risk),
        delta(m.d_nonrisk),
    ]
}

fn caption(table: &Table) -> String {
    format!(
        "data set {:?}, {} split, T = {}, threshold {}; metrics in %",
        table.dataset,
        crate::db::enum_text(&table.split).unwrap_or_default(),
        table.window_len,
        table.threshold
    )
}

/// An aligned plain-text table (text columns left-aligned, numbers right-aligned).
pub fn text(table: &Table) -> String {
    let lines = cells(table);
    let columns = lines.first().map_or(0, Vec::len);
    let widths: Vec<usize> = (0..columns)
        .map(|c| {
            lines
                .iter()
                .map(|l| l[c].chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut out = format!("{}\n", caption(table));
    for (i, cells) in lines.iter().enumerate() {
        let row: Vec<String> = cells
            .iter()
            .enumerate()
            .map(|(c, cell)| {
                let pad = widths[c] - cell.chars().count();
                if c < 2 {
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
    if table.methods.is_empty() {
        out.push_str(
            "(no methods: no inference results are stored and no baselines are built in)\n",
        );
    }
    out
}

/// A GitHub-flavoured markdown table with a caption line.
pub fn markdown(table: &Table) -> String {
    let lines = cells(table);
    let mut out = format!("{}\n\n", caption(table));
    for (i, cells) in lines.iter().enumerate() {
        let escaped: Vec<String> = cells.iter().map(|c| c.replace('|', "\\|")).collect();
        out.push_str(&format!("| {} |\n", escaped.join(" | ")));
        if i == 0 {
            let rule: Vec<&str> = (0..cells.len())
                .map(|c| if c < 2 { ":---" } else { "---:" })
                .collect();
            out.push_str(&format!("| {} |\n", rule.join(" | ")));
        }
    }
    out
}
