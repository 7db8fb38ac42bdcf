//! Review labels through the service: checked against the clip (every track id must be one of
//! its tracks; the cause and the risk objects must agree), saved with the version check, undone
//! as a new version, and exported.

use causeway_core::api::{ExportRow, LabelCause, LabelChange, LabelSaved, LabelState, LabelUpdate};

use super::{Error, Result, Service};
use crate::db::{self, ClipKey, reviews::Saved};

/// The longest comment kept.
pub const MAX_COMMENT_CHARS: usize = 4000;

/// Export layouts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportFormat {
    Json,
    Csv,
    /// RiskBench's ground-truth layout: `{scenario_id: [track ids]}`.
    RiskBench,
}

impl ExportFormat {
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "json" => Some(Self::Json),
            "csv" => Some(Self::Csv),
            "riskbench" => Some(Self::RiskBench),
            _ => None,
        }
    }
}

/// A label's window must be frames of the clip; a stop needs one (the reviewer's, else the
/// data set's), and "nothing made the driver stop" has none.
fn check_window(update: &LabelUpdate, clip: &causeway_core::Clip) -> Result<()> {
    if let Some(w) = update.window {
        let frames = clip.frames.len() as u64;
        if w.start > w.end {
            return Err(Error::bad(
                "window",
                format!("start {} is after end {}", w.start, w.end),
            ));
        }
        if u64::from(w.end) >= frames {
            return Err(Error::bad(
                "window.end",
                format!(
                    "frame {} is past the clip's last frame {}",
                    w.end,
                    frames.saturating_sub(1)
                ),
            ));
        }
    }
    match (update.cause, update.window.or(clip.labelled_window)) {
        (LabelCause::None, _) if update.window.is_some() => Err(Error::bad(
            "window",
            "cause \"none\" means the driver did not stop; send no window",
        )),
        (cause, None) if cause != LabelCause::None => Err(Error::bad(
            "window",
            format!(
                "clip {} has no labelled window; a label with cause {:?} marks where the driver stops",
                clip.id,
                cause.as_str()
            ),
        )),
        _ => Ok(()),
    }
}

impl Service {
    /// `PUT /api/clips/{id}/label`.
    pub async fn save_label(
        &self,
        key: ClipKey,
        update: &LabelUpdate,
        reviewer: &str,
    ) -> Result<LabelSaved> {
        let (dataset, index) = self.clip(key).await?;
        let clip = &dataset.clips[index].clip;
        for (i, track) in update.risk_objects.iter().enumerate() {
            if !clip.tracks.iter().any(|t| t.id == *track) {
                return Err(Error::bad(
                    format!("risk_objects[{i}]"),
                    format!("clip {} has no track {}", clip.id, track.0),
                ));
            }
        }
        match (update.cause, update.risk_objects.is_empty()) {
            (LabelCause::Object, true) => {
                return Err(Error::bad(
                    "risk_objects",
                    "cause \"object\" needs at least one risk object",
                ));
            }
            (cause, false) if cause != LabelCause::Object => {
                return Err(Error::bad(
                    "risk_objects",
                    format!(
                        "cause {:?} means no object made the driver stop; send no risk objects",
                        cause.as_str()
                    ),
                ));
            }
            _ => {}
        }
        check_window(update, clip)?;
        if update.comment.chars().count() > MAX_COMMENT_CHARS {
            return Err(Error::bad(
                "comment",
                format!("longer than {MAX_COMMENT_CHARS} characters"),
            ));
        }
        if let Some((at, c)) = update
            .comment
            .chars()
            .enumerate()
            .find(|&(_, c)| c.is_control() && c != '\n' && c != '\t')
        {
            return Err(Error::bad(
                "comment",
                format!(
                    "character {at} is the control character U+{:04X}; only newline and tab are allowed",
                    u32::from(c)
                ),
            ));
        }
        let state = LabelState {
            risk_objects: update.risk_objects.clone(),
            cause: update.cause,
            window: update.window,
            ambiguous: update.ambiguous,
            comment: update.comment.clone(),
        };
        // Issue 26: the clip's blind second reviewer saves the second label, not the truth.
        if let Some(saved) = self
            .save_if_second_label(&dataset.name, &clip.id, &state, update.version, reviewer)
            .await?
        {
            return Ok(saved);
        }
        let saved = db::reviews::save_label(
            self.db().pool(),
            &dataset.name,
            &clip.id,
            &state,
            update.version,
            reviewer,
        )
        .await?;
        answer(saved)
    }

    /// `POST /api/clips/{id}/label/undo`.
    pub async fn undo_label(
        &self,
        key: ClipKey,
        version: u32,
        reviewer: &str,
    ) -> Result<LabelSaved> {
        let (dataset, index) = self.clip(key).await?;
        let clip = &dataset.clips[index].clip;
        // Issue 26: a blind second label has no undo, and the truth is not the second reviewer's.
        if self
            .second_reviewer_of(&dataset.name, &clip.id, reviewer)
            .await?
            .is_some()
        {
            return Err(Error::bad(
                "version",
                format!(
                    "your label of clip {} is its blind second label, which has no undo: change it and save instead",
                    clip.id
                ),
            ));
        }
        match db::reviews::undo(self.db().pool(), &dataset.name, &clip.id, version, reviewer)
            .await?
        {
            // Labels are never deleted, so a conflict with no label means there never was one.
            Saved::Conflict(None) => Err(Error::NotFound(format!(
                "clip {} has no label yet: there is nothing to undo",
                clip.id
            ))),
            Saved::NothingToUndo(_) => Err(Error::bad(
                "version",
                format!(
                    "version {version} is the first label of clip {}: there is nothing before it to restore",
                    clip.id
                ),
            )),
            other => answer(other),
        }
    }

    /// `GET /api/clips/{id}/label/history`.
    pub async fn label_history(&self, key: ClipKey) -> Result<Vec<LabelChange>> {
        let (dataset, index) = self.clip(key).await?;
        let clip = &dataset.clips[index].clip;
        Ok(db::reviews::history(self.db().pool(), &dataset.name, &clip.id).await?)
    }

    /// Every clip with its data set ground truth and label (only labelled ones with
    /// `reviewed_only`).
    /// The rows a caller may see: a blind second reviewer's own label in place of the first
    /// ([`super::label_view`]).
    pub async fn export_rows(
        &self,
        reviewed_only: bool,
        view: &super::label_view::LabelView,
    ) -> Result<Vec<ExportRow>> {
        let labels: std::collections::HashMap<_, _> = view
            .apply(db::reviews::all_labels(self.db().pool(), None).await?, None)
            .into_iter()
            .map(|(d, c, l)| ((d, c), l))
            .collect();
        let mut rows = Vec::new();
        for dataset in self.all_datasets().await? {
            for loaded in &dataset.clips {
                let label = labels
                    .get(&(dataset.name.clone(), loaded.clip.id.clone()))
                    .cloned();
                if reviewed_only && label.is_none() {
                    continue;
                }
                rows.push(ExportRow {
                    dataset: dataset.name.clone(),
                    clip: loaded.clip.id.clone(),
                    scenario: loaded.clip.scenario,
                    dataset_risk_objects: loaded.clip.risk_objects.clone(),
                    label,
                });
            }
        }
        Ok(rows)
    }

    /// The export as (content type, body).
    pub async fn export(
        &self,
        format: ExportFormat,
        reviewed_only: bool,
        view: &super::label_view::LabelView,
    ) -> Result<(&'static str, String)> {
        let rows = self.export_rows(reviewed_only, view).await?;
        let body = match format {
            ExportFormat::Json => {
                serde_json::to_string_pretty(&rows).map_err(anyhow::Error::from)?
            }
            ExportFormat::RiskBench => {
                // RiskBench keys ground truth by scenario id; ours is `<data set>/<clip id>`
                // when several data sets are imported, else the clip id.
                let several = rows.iter().any(|r| r.dataset != rows[0].dataset);
                let map: serde_json::Map<String, serde_json::Value> = rows
                    .iter()
                    .map(|r| {
                        let id = if several {
                            format!("{}/{}", r.dataset, r.clip)
                        } else {
                            r.clip.to_string()
                        };
                        let tracks = r
                            .label
                            .as_ref()
                            .map_or(&r.dataset_risk_objects, |l| &l.state.risk_objects);
                        (
                            id,
                            serde_json::json!(tracks.iter().map(|t| t.0).collect::<Vec<_>>()),
                        )
                    })
                    .collect();
                serde_json::to_string_pretty(&map).map_err(anyhow::Error::from)?
            }
            ExportFormat::Csv => {
                let mut out = String::from(
                    "dataset,clip,scenario,dataset_risk_objects,risk_objects,cause,ambiguous,comment,version,reviewer,updated_at\n",
                );
                let ids = |v: &[causeway_core::TrackId]| {
                    v.iter()
                        .map(|t| t.0.to_string())
                        .collect::<Vec<_>>()
                        .join(" ")
                };
                for r in &rows {
                    let (risk, cause, ambiguous, comment, version, reviewer, at) = match &r.label {
                        Some(l) => (
                            ids(&l.state.risk_objects),
                            l.state.cause.as_str().to_owned(),
                            l.state.ambiguous.to_string(),
                            l.state.comment.clone(),
                            l.version.to_string(),
                            l.reviewer.clone(),
                            l.updated_at.clone(),
                        ),
                        None => Default::default(),
                    };
                    let fields = [
                        r.dataset.clone(),
                        r.clip.to_string(),
                        r.scenario.as_str().to_owned(),
                        ids(&r.dataset_risk_objects),
                        risk,
                        cause,
                        ambiguous,
                        comment,
                        version,
                        reviewer,
                        at,
                    ];
                    out.push_str(
                        &fields
                            .iter()
                            .map(|f| csv_field(f))
                            .collect::<Vec<_>>()
                            .join(","),
                    );
                    out.push('\n');
                }
                out
            }
        };
        let content_type = match format {
            ExportFormat::Csv => "text/csv; charset=utf-8",
            _ => "application/json",
        };
        Ok((content_type, body))
    }
}

fn answer(saved: Saved) -> Result<LabelSaved> {
    match saved {
        Saved::Saved(label) => Ok(LabelSaved {
            version: label.version,
            label,
        }),
        Saved::Conflict(current) => Err(Error::Conflict { current }),
        Saved::NothingToUndo(label) => Ok(LabelSaved {
            version: label.version,
            label,
        }),
    }
}

/// One CSV field (RFC 4180): quoted when it holds a comma, quote or line break; a leading
/// `=`, `+`, `-` or `@` is prefixed with `'` so a spreadsheet does not run it as a formula.
fn csv_field(value: &str) -> String {
    let value = if value.starts_with(['=', '+', '-', '@']) {
        format!("'{value}")
    } else {
        value.to_owned()
    };
    if value.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", value.replace('"', "\"\""))
    } else {
        value
    }
}
