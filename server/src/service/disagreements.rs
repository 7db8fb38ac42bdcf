//! The disagreement queue, adjudication, inter-reviewer agreement and double labelling
//! (issue 26 item 3).
//!
//! Why it is shaped so:
//! * **One ground truth.** The clip's label in `review_labels` is what the metrics read
//!   ([`super::metrics`]); a blind second label is kept beside it
//!   ([`db::adjudication`]) and never read as ground truth. An adjudication writes the chosen
//!   label as a new version of that same label, so the evaluation table and every verdict
//!   follow it with no second path.
//! * **Which clips get a second label** is a pure function of the clip's key and the admin's
//!   share ([`is_assigned`]): the same on every server and after a restart, and raising the
//!   share only adds clips. Nothing is stored per clip until someone labels it.
//! * **Blindness is decided per caller** ([`Service::second_reviewer_of`]): on an assigned
//!   clip with a first label by someone else, not adjudicated, whose second label is absent or
//!   their own, the caller is the second reviewer. They get their own second label in place
//!   of the clip's label (the clip view, the history, the save), so the first is never sent to
//!   them until theirs is saved; the queue shows both only once both exist.
//! * **The model's side** of the first list is the clip list's own judgement (the same
//!   verdict, margin and P(go) the grid shows), so the queue cannot disagree with the grid.

use std::collections::{HashMap, HashSet};

use causeway_core::ClipId;
use causeway_core::agreement::{
    self, AdjudicateRequest, Adjudication, AdjudicationPick, AgreementResponse, DisagreementQueue,
    DoubleLabelSettings, DoubleLabelStatus, ModelDisagreement, ModelDisagreementKind,
    ReviewerDisagreement,
};
use causeway_core::api::{
    ClipDetail, ClipRef, LabelCause, LabelSaved, LabelState, LabelUpdate, ReviewLabel, Verdict,
};
use sha2::{Digest, Sha256};

use super::clips::ClipQuery;
use super::{Error, Result, Service};
use crate::db::{self, ClipKey, adjudication::Adjudicated, reviews::Saved};

/// Where a clip's key falls in [0, 1): the first 8 bytes of
/// sha256("causeway double label\0" + data set + "\0" + clip id), over 2^64.
pub fn assignment_point(dataset: &str, clip: &ClipId) -> f64 {
    let digest = Sha256::digest(format!(
        "causeway double label\0{dataset}\0{}",
        clip.as_str()
    ));
    let mut first = [0u8; 8];
    first.copy_from_slice(&digest[..8]);
    // u64 → f64 rounds to 53 bits, which is far finer than any share an admin types.
    u64::from_be_bytes(first) as f64 / 18_446_744_073_709_551_616.0
}

/// Is the clip one of the share chosen for a second, blind label?
pub fn is_assigned(dataset: &str, clip: &ClipId, share: f64) -> bool {
    share > 0.0 && assignment_point(dataset, clip) < share
}

/// The caller's part on a clip that may be doubly labelled.
#[derive(Debug, Clone, PartialEq)]
pub struct SecondReviewer {
    /// Their second label, when saved.
    pub own: Option<ReviewLabel>,
}

/// The one rule of blindness (see the module header), for the clip view's per-clip path
/// ([`Service::second_reviewer_of`]) and the bulk path every list and table reads through
/// ([`super::label_view`]): `caller` is the clip's blind second reviewer when the clip is
/// assigned, someone else labelled it first, it is not adjudicated, and its second label is
/// absent or the caller's own.
pub fn blind_second(
    caller: &str,
    assigned: bool,
    first_reviewer: Option<&str>,
    adjudicated: bool,
    second: Option<&ReviewLabel>,
) -> Option<SecondReviewer> {
    if !assigned || adjudicated || first_reviewer.is_none_or(|first| first == caller) {
        return None;
    }
    match second {
        None => Some(SecondReviewer { own: None }),
        Some(own) if own.reviewer == caller => Some(SecondReviewer {
            own: Some(own.clone()),
        }),
        Some(_) => None,
    }
}

impl Service {
    /// The share of clips to label twice, with how many clips it chooses.
    pub async fn double_label_settings(&self) -> Result<DoubleLabelSettings> {
        let row = db::adjudication::share(self.db().pool()).await?;
        let mut assigned = 0u64;
        for dataset in self.all_datasets().await? {
            assigned += dataset
                .clips
                .iter()
                .filter(|c| is_assigned(&dataset.name, &c.clip.id, row.share))
                .count() as u64;
        }
        Ok(DoubleLabelSettings {
            share: row.share,
            updated_by: row.updated_by,
            updated_at: row.updated_at,
            assigned_clips: assigned,
        })
    }

    /// `PUT /api/settings/double-labelling` (admins; the route checks the role).
    pub async fn set_double_label_share(
        &self,
        share: f64,
        admin: &str,
    ) -> Result<DoubleLabelSettings> {
        if !share.is_finite() || !(0.0..=1.0).contains(&share) {
            return Err(Error::bad(
                "share",
                format!("{share} is not a share of clips: give a number from 0 to 1"),
            ));
        }
        db::adjudication::set_share(self.db().pool(), share, admin).await?;
        self.double_label_settings().await
    }

    /// `Some` when `caller` is the clip's blind second reviewer (see the module header).
    pub async fn second_reviewer_of(
        &self,
        dataset: &str,
        clip: &ClipId,
        caller: &str,
    ) -> Result<Option<SecondReviewer>> {
        let pool = self.db().pool();
        let share = db::adjudication::share(pool).await?.share;
        // Most clips are not assigned: no further query for them.
        if !is_assigned(dataset, clip, share) {
            return Ok(None);
        }
        let first = db::reviews::get_label(pool, dataset, clip).await?;
        let adjudicated = !db::adjudication::clip_adjudications(pool, dataset, clip)
            .await?
            .is_empty();
        let second = db::adjudication::second_label(pool, dataset, clip).await?;
        Ok(blind_second(
            caller,
            true,
            first.as_ref().map(|l| l.reviewer.as_str()),
            adjudicated,
            second.as_ref(),
        ))
    }

    /// Is `caller` the blind second reviewer of the clip `key`?
    pub async fn is_blind_second(&self, key: ClipKey, caller: &str) -> Result<bool> {
        let (dataset, index) = self.clip(key).await?;
        let clip = &dataset.clips[index].clip;
        Ok(self
            .second_reviewer_of(&dataset.name, &clip.id, caller)
            .await?
            .is_some())
    }

    /// `GET /api/clips/{id}/double-label`.
    pub async fn double_label_status(
        &self,
        key: ClipKey,
        caller: &str,
    ) -> Result<DoubleLabelStatus> {
        let (dataset, index) = self.clip(key).await?;
        let clip = &dataset.clips[index].clip;
        let pool = self.db().pool();
        let share = db::adjudication::share(pool).await?.share;
        let second = self
            .second_reviewer_of(&dataset.name, &clip.id, caller)
            .await?;
        Ok(DoubleLabelStatus {
            assigned: is_assigned(&dataset.name, &clip.id, share),
            blind_second_label: second.is_some(),
            second_saved: second.as_ref().is_some_and(|s| s.own.is_some()),
            adjudicated: !db::adjudication::clip_adjudications(pool, &dataset.name, &clip.id)
                .await?
                .is_empty(),
        })
    }

    /// The clip detail as `caller` may see it: their own second label in place of the
    /// clip's label when they are its blind second reviewer.
    pub async fn blind_view(
        &self,
        detail: &ClipDetail,
        caller: &str,
    ) -> Result<Option<ClipDetail>> {
        match self
            .second_reviewer_of(&detail.dataset, &detail.clip, caller)
            .await?
        {
            Some(second) => {
                let mut shown = detail.clone();
                // The verdict is judged against the caller's own label (or the data set's
                // ground truth), never the hidden first label it would give away.
                if let Some(results) = &mut shown.results {
                    let (dataset, index) = self.clip(detail.id).await?;
                    let clip = &dataset.clips[index].clip;
                    results.judgement =
                        self.detail_judgement(clip, second.own.as_ref(), &results.windows);
                }
                shown.label = second.own;
                Ok(Some(shown))
            }
            None => Ok(None),
        }
    }

    /// Saves `state` (checked by [`Service::save_label`]) as the clip's blind second label when
    /// `reviewer` is its second reviewer; `None` when the save is an ordinary one.
    pub async fn save_if_second_label(
        &self,
        dataset: &str,
        clip: &ClipId,
        state: &LabelState,
        base_version: u32,
        reviewer: &str,
    ) -> Result<Option<LabelSaved>> {
        if self
            .second_reviewer_of(dataset, clip, reviewer)
            .await?
            .is_none()
        {
            return Ok(None);
        }
        let state = db::reviews::canonical(state);
        match db::adjudication::save_second_label(
            self.db().pool(),
            dataset,
            clip,
            &state,
            base_version,
            reviewer,
        )
        .await?
        {
            Saved::Saved(label) | Saved::NothingToUndo(label) => Ok(Some(LabelSaved {
                version: label.version,
                label,
            })),
            Saved::Conflict(current) => Err(Error::Conflict { current }),
        }
    }

    /// The adjudications of one clip, oldest first.
    pub async fn clip_adjudications(&self, key: ClipKey) -> Result<Vec<Adjudication>> {
        let (dataset, index) = self.clip(key).await?;
        let clip = &dataset.clips[index].clip;
        Ok(db::adjudication::clip_adjudications(self.db().pool(), &dataset.name, &clip.id).await?)
    }

    /// `POST /api/clips/{id}/adjudication` (admins; the route checks the role): the picked
    /// label, or the admin's own, becomes the clip's ground truth.
    pub async fn adjudicate(
        &self,
        key: ClipKey,
        request: &AdjudicateRequest,
        admin: &str,
    ) -> Result<Adjudication> {
        let (dataset, index) = self.clip(key).await?;
        let clip = &dataset.clips[index].clip;
        let pool = self.db().pool();
        let first = db::reviews::get_label(pool, &dataset.name, &clip.id)
            .await?
            .ok_or_else(|| {
                Error::bad(
                    "clip",
                    format!(
                        "clip {} has no reviewer's label: there is nothing to adjudicate",
                        clip.id
                    ),
                )
            })?;
        let second = db::adjudication::second_label(pool, &dataset.name, &clip.id)
            .await?
            .ok_or_else(|| {
                Error::bad(
                    "clip",
                    format!(
                        "clip {} has only one reviewer's label: adjudication needs a second one",
                        clip.id
                    ),
                )
            })?;
        let ground_truth = match (request.pick, &request.label) {
            (AdjudicationPick::First, None) => first.state.clone(),
            (AdjudicationPick::Second, None) => second.state.clone(),
            (AdjudicationPick::New, Some(update)) => {
                self.check_label(key, update).await?;
                state_of(update)
            }
            (AdjudicationPick::New, None) => {
                return Err(Error::bad("label", "pick \"new\" needs the label to write"));
            }
            (pick, Some(_)) => {
                return Err(Error::bad(
                    "label",
                    format!(
                        "pick {:?} takes a reviewer's label as it is; send a label only with pick \"new\"",
                        pick.as_str()
                    ),
                ));
            }
        };
        let ground_truth = db::reviews::canonical(&ground_truth);
        match db::adjudication::adjudicate(
            pool,
            &dataset.name,
            &clip.id,
            admin,
            request.pick,
            &first,
            &second,
            &ground_truth,
        )
        .await?
        {
            Adjudicated::Done(done) => Ok(*done),
            Adjudicated::Stale(current) => Err(Error::Conflict { current }),
        }
    }

    /// Checks a label as a save would, without saving it (the admin's own label).
    async fn check_label(&self, key: ClipKey, update: &LabelUpdate) -> Result<()> {
        let (dataset, index) = self.clip(key).await?;
        let clip = &dataset.clips[index].clip;
        for (i, track) in update.risk_objects.iter().enumerate() {
            if !clip.tracks.iter().any(|t| t.id == *track) {
                return Err(Error::bad(
                    format!("label.risk_objects[{i}]"),
                    format!("clip {} has no track {}", clip.id, track.0),
                ));
            }
        }
        match (update.cause, update.risk_objects.is_empty()) {
            (LabelCause::Object, true) => Err(Error::bad(
                "label.risk_objects",
                "cause \"object\" needs at least one risk object",
            )),
            (cause, false) if cause != LabelCause::Object => Err(Error::bad(
                "label.risk_objects",
                format!(
                    "cause {:?} means no object made the driver stop; send no risk objects",
                    cause.as_str()
                ),
            )),
            _ => Ok(()),
        }
    }

    /// The (first, second) label pairs of a data set's doubly-labelled clips: the first as it
    /// was when adjudicated (the adjudication replaced it), else as it is.
    async fn label_pairs(
        &self,
        dataset: &str,
    ) -> Result<Vec<(ClipId, ReviewLabel, ReviewLabel, bool)>> {
        let pool = self.db().pool();
        let firsts: HashMap<ClipId, ReviewLabel> = db::reviews::all_labels(pool, Some(dataset))
            .await?
            .into_iter()
            .map(|(_, c, l)| (c, l))
            .collect();
        let mut adjudicated: HashMap<ClipId, Adjudication> = HashMap::new();
        for a in db::adjudication::adjudications(pool, Some(dataset)).await? {
            // The first adjudication holds the first label as the reviewer left it.
            adjudicated.entry(a.clip.clone()).or_insert(a);
        }
        let mut pairs = Vec::new();
        for (_, clip, second) in db::adjudication::all_second_labels(pool, Some(dataset)).await? {
            let first = match adjudicated.get(&clip) {
                Some(a) => Some(ReviewLabel {
                    state: a.first.clone(),
                    version: 0,
                    reviewer: a.first_reviewer.clone(),
                    updated_at: a.at.clone(),
                }),
                None => firsts.get(&clip).cloned(),
            };
            if let Some(first) = first {
                let done = adjudicated.contains_key(&clip);
                pairs.push((clip, first, second, done));
            }
        }
        Ok(pairs)
    }

    /// `GET /api/agreement?dataset=`: Cohen's κ over the doubly-labelled clips.
    pub async fn agreement(&self, dataset: Option<&str>) -> Result<AgreementResponse> {
        let resolved = db::datasets::resolve(self.db().pool(), dataset)
            .await
            .map_err(|e| Error::bad("dataset", format!("{e:#}")))?;
        let pairs = self.label_pairs(&resolved.name).await?;
        let states: Vec<(&LabelState, &LabelState)> = pairs
            .iter()
            .map(|(_, a, b, _)| (&a.state, &b.state))
            .collect();
        let (risk_object, go_stop) = agreement::label_agreement(&states);
        Ok(AgreementResponse {
            dataset: resolved.name,
            doubly_labelled: pairs.len() as u64,
            risk_object,
            go_stop,
        })
    }

    /// `GET /api/disagreements?dataset=&model=&operator=`, as `caller` may see it.
    pub async fn disagreement_queue(
        &self,
        dataset: Option<&str>,
        model: Option<&str>,
        operator: Option<&str>,
        caller: &str,
    ) -> Result<DisagreementQueue> {
        let pool = self.db().pool();
        let resolved = db::datasets::resolve(pool, dataset)
            .await
            .map_err(|e| Error::bad("dataset", format!("{e:#}")))?;
        // An unknown model is refused by name here (the list would quietly show no verdicts).
        if model.is_some() {
            self.choose_model(model).await?;
        }
        let clips = self.dataset_clips(resolved.id).await?;
        let settings = self.double_label_settings().await?;
        let labels: HashMap<ClipId, ReviewLabel> =
            db::reviews::all_labels(pool, Some(&resolved.name))
                .await?
                .into_iter()
                .map(|(_, c, l)| (c, l))
                .collect();
        let seconds: HashMap<ClipId, ReviewLabel> =
            db::adjudication::all_second_labels(pool, Some(&resolved.name))
                .await?
                .into_iter()
                .map(|(_, c, l)| (c, l))
                .collect();
        let adjudicated: HashSet<ClipId> =
            db::adjudication::adjudications(pool, Some(&resolved.name))
                .await?
                .into_iter()
                .map(|a| a.clip)
                .collect();
        // Clips whose first label the caller must not see yet.
        let mut blind_for_you = Vec::new();
        let mut hidden: HashSet<ClipId> = HashSet::new();
        for loaded in &clips.clips {
            let id = &loaded.clip.id;
            // Still to label: blind, and no second label of theirs saved yet.
            let to_label = blind_second(
                caller,
                is_assigned(&resolved.name, id, settings.share),
                labels.get(id).map(|l| l.reviewer.as_str()),
                adjudicated.contains(id),
                seconds.get(id),
            )
            .is_some_and(|s| s.own.is_none());
            if to_label {
                hidden.insert(id.clone());
                blind_for_you.push(ClipRef {
                    id: loaded.key,
                    dataset: resolved.name.clone(),
                    clip: id.clone(),
                });
            }
        }

        // Model against reviewer: the clip list's own judgement of every reviewed clip.
        let mut model_disagreements = Vec::new();
        let mut model_ref;
        let mut offset = 0u64;
        loop {
            let page = self
                .list_clips(&ClipQuery {
                    dataset: Some(resolved.name.clone()),
                    model: model.map(str::to_owned),
                    operator: operator.map(str::to_owned),
                    reviewed: Some("true".into()),
                    limit: Some("1000".into()),
                    offset: Some(offset.to_string()),
                    ..ClipQuery::default()
                })
                .await?;
            model_ref = page.model.clone();
            let count = page.items.len() as u64;
            for item in page.items {
                let Some(label) = labels.get(&item.clip) else {
                    continue;
                };
                if hidden.contains(&item.clip) {
                    continue;
                }
                let threshold = self.threshold();
                let label_says_go = label.state.cause == LabelCause::None;
                let go_stop = item.factual_p_go.and_then(|p| {
                    let model_says_go = p >= threshold;
                    (model_says_go != label_says_go).then_some((p - threshold).abs())
                });
                let wrong_object = label.state.cause == LabelCause::Object
                    && matches!(item.verdict, Some(Verdict::Wrong | Verdict::Abstained));
                let (kind, rank_value) = match (go_stop, wrong_object) {
                    (Some(distance), _) => (ModelDisagreementKind::GoStop, distance),
                    (None, true) => (
                        ModelDisagreementKind::RiskObject,
                        item.margin.unwrap_or(0.0),
                    ),
                    (None, false) => continue,
                };
                model_disagreements.push(ModelDisagreement {
                    id: item.id,
                    dataset: item.dataset,
                    clip: item.clip,
                    scenario: item.scenario,
                    kind,
                    label: label.clone(),
                    model_pick: item.predicted,
                    model_p_go: item.factual_p_go,
                    rank_value,
                });
            }
            offset += count;
            if count == 0 || offset >= page.total {
                break;
            }
        }
        model_disagreements.sort_by(|a, b| {
            b.rank_value
                .total_cmp(&a.rank_value)
                .then_with(|| a.clip.as_str().cmp(b.clip.as_str()))
        });

        // Reviewer against reviewer: open (not adjudicated) pairs that differ.
        let mut reviewer_disagreements = Vec::new();
        for (clip, first, second, done) in self.label_pairs(&resolved.name).await? {
            if done {
                continue;
            }
            let risk_object_differs =
                agreement::risk_category(&first.state) != agreement::risk_category(&second.state);
            let go_stop_differs = agreement::go_stop_category(&first.state)
                != agreement::go_stop_category(&second.state);
            if !risk_object_differs && !go_stop_differs {
                continue;
            }
            let Some(loaded) = clips.clips.iter().find(|c| c.clip.id == clip) else {
                continue;
            };
            reviewer_disagreements.push(ReviewerDisagreement {
                id: loaded.key,
                dataset: resolved.name.clone(),
                scenario: loaded.clip.scenario,
                clip,
                first,
                second,
                risk_object_differs,
                go_stop_differs,
            });
        }
        Ok(DisagreementQueue {
            model: model_ref,
            model_disagreements,
            reviewer_disagreements,
            blind_for_you,
            settings,
        })
    }
}

fn state_of(update: &LabelUpdate) -> LabelState {
    LabelState {
        risk_objects: update.risk_objects.clone(),
        cause: update.cause,
        window: update.window,
        ambiguous: update.ambiguous,
        comment: update.comment.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_assignment_is_deterministic_and_grows_with_the_share() {
        let ids: Vec<ClipId> = (0..400)
            .map(|i| ClipId::parse(format!("c{i:04}")).expect("clip id"))
            .collect();
        let chosen = |share: f64| -> Vec<&ClipId> {
            ids.iter()
                .filter(|c| is_assigned("bench", c, share))
                .collect()
        };
        assert!(chosen(0.0).is_empty());
        assert_eq!(chosen(1.0).len(), ids.len());
        let quarter = chosen(0.25);
        let half = chosen(0.5);
        // Roughly the share (400 clips: 100 ± a few binomial standard deviations of 8.7).
        assert!((70..=130).contains(&quarter.len()), "{}", quarter.len());
        assert!(
            quarter.iter().all(|c| half.contains(c)),
            "raising the share only adds clips"
        );
        assert_eq!(chosen(0.25), quarter, "the same clips every time");
        // Seeded by the clip's key: another data set's clip of the same id may differ.
        let other: Vec<&ClipId> = ids
            .iter()
            .filter(|c| is_assigned("other", c, 0.25))
            .collect();
        assert_ne!(other, quarter);
    }
}
