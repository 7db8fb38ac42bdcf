//! Live interventions: what-if removal sets, whole-clip timelines and first-request scoring,
//! computed by a served model's engine worker and kept in the store's result cache (so a
//! number is computed once and shown the same ever after).

use std::time::Instant;

use causeway_core::api::{InterventionRequest, InterventionResponse, Timeline};
use causeway_core::{Operator, RemovalSet};

use super::scoring::{self, Pass};
use super::{Error, Result, Served, Service};
use crate::db::{ClipKey, clips::LoadedClip};
use crate::engine::{Request, Response, plan_removals};

impl Service {
    /// Submits a request to a served model's worker without waiting for room in its queue:
    /// a full queue is [`Error::Busy`].
    async fn submit(&self, served: &Served, request: Request) -> Result<Response> {
        let answer = served
            .handle
            .try_submit(request)
            .map_err(|e| Error::Internal(anyhow::Error::new(e)))?
            .ok_or(Error::Busy)?;
        let response = answer
            .await
            .map_err(|_| Error::Internal(anyhow::anyhow!("the inference worker stopped")))?;
        Ok(response?)
    }

    /// Scores every window of a clip (factual + every single removal) into the store, with the
    /// engine's per-frame reuse. Returns how many passes were new.
    pub async fn score_clip(
        &self,
        loaded: &LoadedClip,
        served: &Served,
        operator: Operator,
    ) -> Result<u64> {
        scoring::check_fps(&served.handle.model().card, loaded)
            .map_err(|e| Error::bad("model", format!("{e:#}")))?;
        let plan = plan_removals(
            &loaded.clip,
            served.handle.model().window_frames,
            served.handle.model().factual_plan,
        );
        let status =
            scoring::missing_passes(self.db(), loaded.key, served.sha256(), operator, &plan)
                .await?;
        if status.missing == 0 {
            return Ok(0);
        }
        let clip = self.prepared(loaded, served).await?;
        let Response::Passes(windows) = self
            .submit(served, Request::TimelinePasses { clip, operator })
            .await?
        else {
            return Err(Error::Internal(anyhow::anyhow!(
                "the worker answered a timeline with something else"
            )));
        };
        let passes = scoring::passes_of(&windows);
        Ok(scoring::store_passes(
            self.db(),
            loaded.key,
            served.sha256(),
            operator,
            &passes,
            None,
        )
        .await?)
    }

    /// `POST /api/clips/{id}/interventions`: P(go) with any set of tracks removed.
    pub async fn intervene(
        &self,
        key: ClipKey,
        request: &InterventionRequest,
    ) -> Result<InterventionResponse> {
        let started = Instant::now();
        let (dataset, index) = self.clip(key).await?;
        let loaded = &dataset.clips[index];
        let choice = self.choose_model(request.model.as_deref()).await?;
        let served = choice.served.clone().ok_or_else(|| {
            Error::Unavailable(format!(
                "model {} is not served by this server, so it cannot compute what-ifs (start `causeway serve --model` with it)",
                choice.model.name
            ))
        })?;
        let operator = choice.operator(request.operator);
        scoring::check_fps(&served.handle.model().card, loaded)
            .map_err(|e| Error::bad("model", format!("{e:#}")))?;
        let t = served.handle.model().window_frames as u32;
        let frames = loaded.clip.frames.len() as u32;
        if request.window_end + 1 < t || request.window_end >= frames {
            return Err(Error::bad(
                "window_end",
                format!(
                    "no window of {t} frames ends at frame {} of clip {} (windows end at frames {}..={})",
                    request.window_end,
                    loaded.clip.id,
                    t.saturating_sub(1),
                    frames.saturating_sub(1)
                ),
            ));
        }
        for track in &request.removed {
            if !loaded.clip.tracks.iter().any(|tr| tr.id == *track) {
                return Err(Error::bad(
                    "removed",
                    format!("clip {} has no track {}", loaded.clip.id, track.0),
                ));
            }
        }
        let removed = RemovalSet::from(request.removed.clone());
        let window = causeway_core::WindowRef {
            end_frame: request.window_end,
            len: t,
        };
        let stored_now = || {
            crate::db::results::cached_for_window(
                self.db().pool(),
                key,
                window,
                served.sha256(),
                operator,
            )
        };
        let mut stored = stored_now().await?;
        let factual_key = RemovalSet::factual();
        let wanted: Vec<RemovalSet> = [factual_key.clone(), removed.clone()]
            .into_iter()
            .filter(|r| !stored.contains_key(r))
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        let cached = wanted.is_empty();
        if !cached {
            let clip = self.prepared(loaded, &served).await?;
            let computing = Instant::now();
            let Response::Logits(logits) = self
                .submit(
                    &served,
                    Request::Logits {
                        clip,
                        end_frame: request.window_end,
                        operator,
                        removals: wanted.clone(),
                    },
                )
                .await?
            else {
                return Err(Error::Internal(anyhow::anyhow!(
                    "the worker answered logits with something else"
                )));
            };
            let per_pass_ms =
                computing.elapsed().as_secs_f64() * 1000.0 / wanted.len().max(1) as f64;
            let passes: Vec<Pass> = wanted
                .iter()
                .zip(&logits)
                .map(|(r, l)| Pass {
                    window,
                    removed: r.clone(),
                    logits: *l,
                    attention: None,
                    elapsed_ms: per_pass_ms,
                })
                .collect();
            scoring::store_passes(self.db(), key, served.sha256(), operator, &passes, None).await?;
            // Read back: the store keeps the first result of a key, and that is the number.
            stored = stored_now().await?;
        }
        let p_go = stored.get(&removed).map(|r| r.p_go);
        let factual_p_go = stored.get(&factual_key).map(|r| r.p_go);
        let (Some(p_go), Some(factual_p_go)) = (p_go, factual_p_go) else {
            return Err(Error::Internal(anyhow::anyhow!(
                "a result just stored for clip {} is missing",
                loaded.clip.id
            )));
        };
        Ok(InterventionResponse {
            p_go,
            factual_p_go,
            cached,
            elapsed_ms: started.elapsed().as_secs_f64() * 1000.0,
            removed: removed.tracks().to_vec(),
            window,
            model: choice.model,
            operator,
        })
    }

    /// `GET /api/clips/{id}/timeline`: every window's factual P(go) and single removals,
    /// computed once (with per-frame reuse) and cached.
    pub async fn timeline(
        &self,
        key: ClipKey,
        model: Option<&str>,
        operator: Option<Operator>,
    ) -> Result<Timeline> {
        let started = Instant::now();
        let (dataset, index) = self.clip(key).await?;
        let loaded = &dataset.clips[index];
        let choice = self.choose_model(model).await?;
        let operator = choice.operator(operator);
        let mut computed = 0;
        if let Some(served) = &choice.served {
            computed = self.score_clip(loaded, served, operator).await?;
        }
        let passes =
            scoring::stored_by_window(self.db(), key, &choice.model.sha256, operator).await?;
        if passes.is_empty() {
            return Err(Error::Unavailable(format!(
                "model {} has no results for clip {} and is not served here",
                choice.model.name, loaded.clip.id
            )));
        }
        Ok(Timeline {
            windows: super::clips::window_scores(&passes, choice.attention, self.threshold()),
            model: choice.model,
            operator,
            cached: computed == 0,
            elapsed_ms: started.elapsed().as_secs_f64() * 1000.0,
        })
    }
}
