//! The validator never panics, whatever the files hold: random bytes, truncations and byte
//! flips of every file of a valid data set. Seeded, so a failure reproduces.

mod common;

use std::path::Path;

use causeway_core::validate::validate_dataset;
use common::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const FILES: [&str; 3] = [
    "dataset.json",
    "clips/clip-00001/clip.json",
    "clips/clip-00001/detections.json",
];

fn with_file_replaced(
    root: &Path,
    file: &str,
    original: &[u8],
    bytes: &[u8],
) -> causeway_core::validate::Report {
    std::fs::write(root.join(file), bytes).expect("write mutated file");
    let report = validate_dataset(root);
    std::fs::write(root.join(file), original).expect("restore file");
    report
}

#[test]
fn every_truncation_of_every_file_is_reported_without_panicking() {
    let dir = Dataset::valid().write();
    let root = dir.path();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for file in FILES {
        let original = std::fs::read(root.join(file)).expect("read");
        // The last byte is the trailing newline: dropping it leaves valid JSON.
        let meaningful = original.len() - 1;
        let mut cuts: Vec<usize> = (0..40).map(|_| rng.random_range(0..meaningful)).collect();
        cuts.extend([0, 1, meaningful - 1]);
        for cut in cuts {
            let report = with_file_replaced(root, file, &original, &original[..cut]);
            assert!(
                report.problems.iter().any(|p| p.file == Path::new(file)),
                "{file} cut to {cut} bytes was not reported"
            );
        }
    }
}

#[test]
fn random_bytes_and_byte_flips_never_panic() {
    let dir = Dataset::valid().write();
    let root = dir.path();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for file in FILES {
        let original = std::fs::read(root.join(file)).expect("read");
        for _ in 0..30 {
            let len = rng.random_range(0..200);
            let noise: Vec<u8> = (0..len).map(|_| rng.random()).collect();
            let report = with_file_replaced(root, file, &original, &noise);
            assert!(!report.is_ok(), "{file} replaced by random bytes passed");
        }
        // Flipping digits and punctuation keeps much of the file parseable, so the semantic
        // checks run on odd values (huge indices, negative sizes, swapped ids).
        for _ in 0..60 {
            let mut bytes = original.clone();
            for _ in 0..rng.random_range(1..4) {
                let at = rng.random_range(0..bytes.len());
                bytes[at] = *b"0123456789-.,:[]{}\"e"
                    .get(rng.random_range(0..20))
                    .unwrap_or(&b'0');
            }
            let _ = with_file_replaced(root, file, &original, &bytes);
        }
    }
    assert!(validate_dataset(root).is_ok(), "the files were restored");
}

#[test]
fn a_directory_that_is_not_a_dataset_is_reported_without_panicking() {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::create_dir_all(dir.path().join("dataset.json"))
        .expect("a directory named like the manifest");
    let report = validate_dataset(dir.path());
    assert_eq!(report.problems.len(), 1);
    assert!(
        report.problems[0].reason.starts_with("cannot read"),
        "{}",
        report.problems[0]
    );
    let report = validate_dataset(&dir.path().join("does-not-exist"));
    assert!(
        report.problems[0].reason.contains("no such file"),
        "{}",
        report.problems[0]
    );
}
