//! The engine behind its worker thread answers as the engine does, to blocking and async
//! callers, and reports a failed load at spawn.

mod engine_support;

use std::sync::Arc;

use causeway::engine::{Engine, EngineOptions, Request, Response, Worker};
use causeway_core::{Operator, RemovalSet, TrackId};
use engine_support::{engine, prepared, reference_model, runtime};

#[test]
fn the_worker_answers_like_the_engine_itself() {
    let mut direct = engine(EngineOptions::default());
    let clip = Arc::new(prepared(&direct));
    let expected = direct.window(&clip, 5, Operator::ConvMask).expect("direct");

    let worker = Worker::spawn(4, || {
        Engine::load(&runtime(), &reference_model(), EngineOptions::default())
    })
    .expect("worker starts");
    let handle = worker.handle();
    assert_eq!(handle.model_sha256(), direct.model().sha256());
    let answer = handle
        .call_blocking(Request::Window {
            clip: clip.clone(),
            end_frame: 5,
            operator: Operator::ConvMask,
        })
        .expect("worker answers");
    assert_eq!(answer, Response::Window(expected));

    let rt = tokio::runtime::Builder::new_current_thread()
        .build()
        .expect("tokio runtime");
    let async_answer = rt
        .block_on(handle.call(Request::WhatIf {
            clip: clip.clone(),
            end_frame: 5,
            operator: Operator::ConvMask,
            removals: vec![RemovalSet::factual(), RemovalSet::single(TrackId(3))],
        }))
        .expect("async answer");
    let Response::PGo(p) = async_answer else {
        panic!("expected P(go) values, got {async_answer:?}");
    };
    assert_eq!(p.len(), 2);

    // A bad request is an error answer, and the worker keeps serving.
    let err = handle
        .call_blocking(Request::Window {
            clip: clip.clone(),
            end_frame: 99,
            operator: Operator::ConvMask,
        })
        .expect_err("no such window");
    assert!(
        err.to_string().contains("no window ends at frame 99"),
        "{err}"
    );
    let timeline = handle
        .call_blocking(Request::Timeline {
            clip,
            operator: Operator::Feature,
        })
        .expect("still serving");
    assert!(
        matches!(timeline, Response::Timeline(ref w) if w.len() == 6),
        "{timeline:?}"
    );
    drop(handle);
    worker.join();
}

#[test]
fn a_worker_whose_model_fails_to_load_says_so_at_spawn() {
    let err = Worker::spawn(4, || {
        Engine::load(
            &runtime(),
            std::path::Path::new("/nonexistent/model.onnx"),
            EngineOptions::default(),
        )
    })
    .expect_err("cannot load");
    assert!(
        err.to_string().contains("/nonexistent/model.card.json"),
        "{err}"
    );
}

#[test]
fn a_full_queue_refuses_instead_of_piling_up() {
    let worker = Worker::spawn(1, || {
        Engine::load(&runtime(), &reference_model(), EngineOptions::default())
    })
    .expect("worker starts");
    let handle = worker.handle();
    let clip = Arc::new(prepared(&engine(EngineOptions::default())));
    let timeline = || Request::Timeline {
        clip: clip.clone(),
        operator: Operator::ConvMask,
    };
    // Submit until refused: one is being worked on, one fits the queue, so refusal comes by the third.
    let mut accepted = Vec::new();
    let mut refused = false;
    for _ in 0..3 {
        match handle.try_submit(timeline()).expect("worker alive") {
            Some(answer) => accepted.push(answer),
            None => {
                refused = true;
                break;
            }
        }
    }
    assert!(
        refused,
        "a queue of one must refuse the third request while busy"
    );
    for answer in accepted {
        assert!(answer.blocking_recv().expect("answered").is_ok());
    }
}
