//! The engine on its own thread, fed through a bounded queue.
//!
//! Why: ONNX Runtime calls block for tens of milliseconds and a session runs one call at a
//! time, so the async server must not call the engine on its runtime threads. One worker
//! thread owns the [`Engine`] (and so its sessions, which never cross threads: the engine is
//! built *on* the worker thread); requests carry a `tokio::sync::oneshot` reply that async code
//! awaits and blocking code reads with `blocking_recv`. The queue is bounded so that a flood of
//! requests is refused ([`WorkerHandle::try_submit`]) or waits, instead of piling up memory.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::thread::JoinHandle;

use causeway_core::{Operator, RemovalSet, WindowResult};
use tokio::sync::{mpsc, oneshot};

use super::card::ModelCard;
use super::engine::{Engine, WindowPasses};
use super::error::{EngineError, Result};
use super::preprocess::PreparedClip;
use super::runtime::panic_message;

/// What the worker can be asked.
#[derive(Debug, Clone)]
pub enum Request {
    /// [`Engine::window`].
    Window {
        clip: Arc<PreparedClip>,
        end_frame: u32,
        operator: Operator,
    },
    /// [`Engine::p_go`]: what-if removal sets on one window.
    WhatIf {
        clip: Arc<PreparedClip>,
        end_frame: u32,
        operator: Operator,
        removals: Vec<RemovalSet>,
    },
    /// [`Engine::timeline`]: every window of a clip.
    Timeline {
        clip: Arc<PreparedClip>,
        operator: Operator,
    },
    /// [`Engine::logits`]: raw logits of what-if removal sets (what the store keeps).
    Logits {
        clip: Arc<PreparedClip>,
        end_frame: u32,
        operator: Operator,
        removals: Vec<RemovalSet>,
    },
    /// [`Engine::timeline_passes`]: every forward pass of every window, with reuse.
    TimelinePasses {
        clip: Arc<PreparedClip>,
        operator: Operator,
    },
}

#[derive(Debug, Clone, PartialEq)]
pub enum Response {
    Window(WindowResult),
    PGo(Vec<f32>),
    Timeline(Vec<WindowResult>),
    Logits(Vec<[f32; 2]>),
    Passes(Vec<WindowPasses>),
}

struct Job {
    request: Request,
    reply: oneshot::Sender<Result<Response>>,
}

/// Owns the worker thread. Dropping it (or every handle) closes its side of the queue; the
/// thread answers what is queued and ends when no handle is left.
#[derive(Debug)]
pub struct Worker {
    handle: WorkerHandle,
    thread: Option<JoinHandle<()>>,
}

/// A cheap, clonable way to submit requests.
#[derive(Debug, Clone)]
pub struct WorkerHandle {
    queue: mpsc::Sender<Job>,
    model: Arc<LoadedModel>,
}

/// What the worker's model is, known once it has loaded: what callers need to prepare clips
/// for it and to key its results, without a round trip to the worker thread.
#[derive(Debug, Clone)]
pub struct LoadedModel {
    pub sha256: String,
    pub card: ModelCard,
    /// The card file as JSON (stored with the model's registration).
    pub card_path: std::path::PathBuf,
    pub monolithic_path: std::path::PathBuf,
    /// The object-attention selector: its scores are attention weights.
    pub attention: bool,
    /// Its scoring plans name only the factual pass ([`super::Model::plans_factual_only`]).
    pub factual_plan: bool,
    pub window_frames: usize,
}

impl Worker {
    /// Starts the worker thread and builds the engine on it with `load`; returns once the
    /// engine is loaded, with the load error if it failed. `capacity` bounds the queue.
    pub fn spawn<F>(capacity: usize, load: F) -> Result<Self>
    where
        F: FnOnce() -> Result<Engine> + Send + 'static,
    {
        let (queue, mut jobs) = mpsc::channel::<Job>(capacity.max(1));
        let (loaded_tx, loaded_rx) = std::sync::mpsc::sync_channel::<Result<LoadedModel>>(1);
        let thread = std::thread::Builder::new()
            .name("causeway-engine".into())
            .spawn(move || {
                let mut engine = match catch_unwind(AssertUnwindSafe(load)) {
                    Ok(Ok(engine)) => engine,
                    Ok(Err(e)) => {
                        let _ = loaded_tx.send(Err(e));
                        return;
                    }
                    Err(panic) => {
                        let _ = loaded_tx.send(Err(EngineError::Worker(format!(
                            "loading the engine panicked: {}",
                            panic_message(&panic)
                        ))));
                        return;
                    }
                };
                let model = engine.model();
                let _ = loaded_tx.send(Ok(LoadedModel {
                    sha256: model.sha256().to_owned(),
                    card: model.card().clone(),
                    card_path: model.card_path().to_owned(),
                    monolithic_path: model.monolithic_path().to_owned(),
                    attention: model.has_attention(),
                    factual_plan: model.plans_factual_only(),
                    window_frames: model.window_frames(),
                }));
                drop(loaded_tx);
                while let Some(job) = jobs.blocking_recv() {
                    let answer = catch_unwind(AssertUnwindSafe(|| serve(&mut engine, job.request)))
                        .unwrap_or_else(|panic| {
                            Err(EngineError::Worker(format!(
                                "the request panicked: {}",
                                panic_message(&panic)
                            )))
                        });
                    // The caller may have given up waiting; that is not the worker's problem.
                    let _ = job.reply.send(answer);
                }
            })
            .map_err(|e| EngineError::Worker(format!("cannot start the worker thread: {e}")))?;
        let model = loaded_rx
            .recv()
            .map_err(|_| EngineError::Worker("the worker thread stopped while loading".into()))??;
        Ok(Self {
            handle: WorkerHandle {
                queue,
                model: Arc::new(model),
            },
            thread: Some(thread),
        })
    }

    pub fn handle(&self) -> WorkerHandle {
        self.handle.clone()
    }
}

impl Worker {
    /// Closes this owner's side of the queue and waits for the thread to finish. The thread
    /// ends once every [`WorkerHandle`] is dropped and the queued requests are answered, so
    /// drop the handles first.
    pub fn join(mut self) {
        let (closed, _) = mpsc::channel(1);
        self.handle.queue = closed;
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

impl WorkerHandle {
    /// SHA-256 of the model the worker runs (for cache keys).
    pub fn model_sha256(&self) -> &str {
        &self.model.sha256
    }

    /// The loaded model's identity and card.
    pub fn model(&self) -> &LoadedModel {
        &self.model
    }

    /// Queues a request, waiting while the queue is full; await the answer.
    pub async fn call(&self, request: Request) -> Result<Response> {
        let (reply, answer) = oneshot::channel();
        self.queue
            .send(Job { request, reply })
            .await
            .map_err(|_| stopped())?;
        answer.await.map_err(|_| stopped())?
    }

    /// Blocking form of [`WorkerHandle::call`], for threads outside an async runtime.
    pub fn call_blocking(&self, request: Request) -> Result<Response> {
        let (reply, answer) = oneshot::channel();
        self.queue
            .blocking_send(Job { request, reply })
            .map_err(|_| stopped())?;
        answer.blocking_recv().map_err(|_| stopped())?
    }

    /// Queues a request only if there is room; `Ok(None)` means the queue is full (busy).
    pub fn try_submit(
        &self,
        request: Request,
    ) -> Result<Option<oneshot::Receiver<Result<Response>>>> {
        let (reply, answer) = oneshot::channel();
        match self.queue.try_send(Job { request, reply }) {
            Ok(()) => Ok(Some(answer)),
            Err(mpsc::error::TrySendError::Full(_)) => Ok(None),
            Err(mpsc::error::TrySendError::Closed(_)) => Err(stopped()),
        }
    }
}

fn stopped() -> EngineError {
    EngineError::Worker("the inference worker has stopped".into())
}

fn serve(engine: &mut Engine, request: Request) -> Result<Response> {
    match request {
        Request::Window {
            clip,
            end_frame,
            operator,
        } => engine
            .window(&clip, end_frame, operator)
            .map(Response::Window),
        Request::WhatIf {
            clip,
            end_frame,
            operator,
            removals,
        } => engine
            .p_go(&clip, end_frame, operator, &removals)
            .map(Response::PGo),
        Request::Timeline { clip, operator } => {
            engine.timeline(&clip, operator).map(Response::Timeline)
        }
        Request::Logits {
            clip,
            end_frame,
            operator,
            removals,
        } => engine
            .logits(&clip, end_frame, operator, &removals)
            .map(Response::Logits),
        Request::TimelinePasses { clip, operator } => engine
            .timeline_passes(&clip, operator)
            .map(Response::Passes),
    }
}
