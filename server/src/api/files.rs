//! Files the server hands out: frame images (paths from the store, resolved under their data
//! set's root and never outside it) and the built frontend.

use std::path::{Component, Path, PathBuf};

use causeway_core::ClipId;

/// `ROOT/clips/<clip>/<relative>`, if that file exists and — after resolving every symlink —
/// still lies under `ROOT`. A relative path with `..`, a root or a prefix is refused outright.
pub fn resolve_under(root: &Path, clip: &ClipId, relative: &str) -> Option<PathBuf> {
    let rel = Path::new(relative);
    if rel
        .components()
        .any(|c| !matches!(c, Component::Normal(_) | Component::CurDir))
    {
        return None;
    }
    let root = root.canonicalize().ok()?;
    let path = causeway_core::io::clip_dir(&root, clip)
        .join(rel)
        .canonicalize()
        .ok()?;
    (path.starts_with(&root) && path.is_file()).then_some(path)
}

/// The page served at `/` when no frontend build is found.
pub const NO_FRONTEND: &str = r#"<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>Causeway</title>
<style>body{font-family:system-ui,sans-serif;max-width:40rem;margin:4rem auto;line-height:1.5;color:#222}
code{background:#f3f3f3;padding:.1rem .3rem;border-radius:3px}</style></head>
<body><h1>Causeway</h1>
<p>The server is running, but the browser explorer has not been built, so there is nothing to show here yet.</p>
<p>Build it with <code>scripts/build-frontend</code> (or run <code>scripts/demo</code>, which builds it), then reload.
The JSON API is at <a href="/api/openapi.json"><code>/api/openapi.json</code></a>.</p>
</body></html>"#;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_path_cannot_climb_out_of_its_data_set() {
        let tmp = tempfile::tempdir().expect("tempdir");
        let root = tmp.path().join("data");
        let clip = ClipId::parse("c1").expect("id");
        let frames = root.join("clips/c1/frames");
        std::fs::create_dir_all(&frames).expect("mkdir");
        std::fs::write(frames.join("000000.jpg"), b"jpeg").expect("write");
        std::fs::write(tmp.path().join("secret.txt"), b"secret").expect("write");
        assert!(resolve_under(&root, &clip, "frames/000000.jpg").is_some());
        assert!(resolve_under(&root, &clip, "../../../secret.txt").is_none());
        assert!(resolve_under(&root, &clip, "/etc/passwd").is_none());
        assert!(resolve_under(&root, &clip, "frames/missing.jpg").is_none());
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(tmp.path().join("secret.txt"), frames.join("link.jpg"))
                .expect("symlink");
            assert!(resolve_under(&root, &clip, "frames/link.jpg").is_none());
        }
    }
}
