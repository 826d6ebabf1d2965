//! `vitrine app` (and `vitrine` alone) and `vitrine demo`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use vitrine::{DEFAULT_SCENE, SAMPLE_ARTWORK};

/// `vitrine` with no arguments (`cargo run --release`): the app on the default scene;
/// without the `app` feature, the headless main job.
pub fn open(scene: Option<PathBuf>, artwork: Option<PathBuf>) -> Result<()> {
    #[cfg(feature = "app")]
    {
        let screenshot = std::env::var_os("VITRINE_SCREENSHOT").map(PathBuf::from);
        let exit_after_screenshot = std::env::var_os("VITRINE_EXIT_AFTER_SCREENSHOT").is_some();
        let autodrag = std::env::var("VITRINE_AUTODRAG").ok().and_then(|v| v.parse().ok());
        // Bad files fail here, with the CLI's one-line errors, before a window opens.
        if let Some(s) = &scene {
            vitrine::scene::Scene::load(s)?;
        }
        if let Some(a) = &artwork {
            vitrine::rti::RtiFile::load(a)?;
        }
        vitrine::app::run(vitrine::app::AppOptions {
            scene,
            artwork,
            screenshot,
            exit_after_screenshot,
            autodrag,
        })
        .map_err(anyhow::Error::msg)
    }
    #[cfg(not(feature = "app"))]
    {
        if scene.is_some() || artwork.is_some() {
            anyhow::bail!("this vitrine was built without the app (feature `app`)");
        }
        eprintln!("built without the app (feature `app`): running the headless main job");
        demo()
    }
}

/// `vitrine demo`: the bundled artwork in the default scene — its environment map, its
/// lights (with the plot) and the relit artwork — each through the command a user would
/// type.
pub fn demo() -> Result<()> {
    std::fs::create_dir_all("out").context("creating out/")?;
    let scene = DEFAULT_SCENE;
    let jobs: [&[&str]; 3] = [
        &["envmap", scene, "-o", "out/a-small-gallery.exr"],
        &[
            "sample",
            "out/a-small-gallery.exr",
            "--count",
            "256",
            "-o",
            "out/a-small-gallery-lights.json",
            "--plot",
            "out/a-small-gallery-lights.png",
        ],
        &[
            "relight",
            SAMPLE_ARTWORK,
            "--scene",
            scene,
            "-o",
            "out/gilded-icon-in-a-small-gallery.png",
        ],
    ];
    for words in jobs {
        crate::run_words(words)?;
    }
    Ok(())
}
