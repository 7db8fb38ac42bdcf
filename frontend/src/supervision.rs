//! What each model was trained with, where the explorer shows a model's numbers (issue 28).
//!
//! Why it is shaped so: the words are core's ([`Supervision`]), the same as `causeway evaluate`
//! and the API say. `/api/models` carries each model's supervision; the clip view and the
//! presenter know their model only by name and sha256 ([`causeway_core::api::ModelRef`]), so
//! they fetch the (short) model list once and look the model up by its graph's sha256 — a
//! model the list does not know reads "supervision not recorded", never a guess.

use causeway_core::api::ModelInfo;
use causeway_core::supervision::Supervision;
use leptos::prelude::*;
use leptos::task::spawn_local;

use crate::api;

/// The server's model list, fetched once for the view that asks (empty until it answers).
pub fn model_list() -> RwSignal<Vec<ModelInfo>> {
    let models = RwSignal::new(Vec::new());
    spawn_local(async move {
        if let Ok(list) = api::get::<Vec<ModelInfo>>("/api/models").await {
            let _ = models.try_set(list);
        }
    });
    models
}

/// The supervision of the model with this graph, from the list; `None` until the list is in.
pub fn of_model(models: &[ModelInfo], sha256: &str) -> Option<Supervision> {
    if models.is_empty() {
        return None;
    }
    Some(
        models
            .iter()
            .find(|m| m.sha256 == sha256)
            .map(|m| m.supervision.clone())
            .unwrap_or_default(),
    )
}

/// A picker's option text: the model's name, then its supervision in short.
pub fn option_label(name: &str, supervision: &Supervision) -> String {
    format!("{name} — {}", supervision.short())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(name: &str, sha: &str, supervision: Supervision) -> ModelInfo {
        ModelInfo {
            name: name.into(),
            sha256: sha.into(),
            variant: "partial_cnn_object".into(),
            served: true,
            stale: false,
            attention: false,
            operators: Vec::new(),
            summary: String::new(),
            supervision,
        }
    }

    #[test]
    fn a_model_is_found_by_its_graph_and_an_unknown_one_is_not_guessed() {
        let list = vec![
            model("ref", "aaa", Supervision::Simulator { detail: None }),
            model("weak", "bbb", Supervision::Weak { detail: None }),
        ];
        assert_eq!(
            of_model(&list, "bbb"),
            Some(Supervision::Weak { detail: None })
        );
        assert_eq!(of_model(&list, "ccc"), Some(Supervision::Unknown));
        assert_eq!(of_model(&[], "aaa"), None, "not loaded yet");
        assert_eq!(
            option_label("ref", &Supervision::Simulator { detail: None }),
            "ref — simulator-supervised"
        );
    }
}
