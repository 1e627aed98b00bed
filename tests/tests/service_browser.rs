//! The HTML pages in a real browser: Debian's headless chromium loads the sweep list and a
//! sweep's page from a real server, and every phase-map picture must have been decoded
//! (its `onload` handler records the image's natural width in the DOM).
//!
//! Skips, with a notice, only when chromium is not installed and CI is not `true`
//! (`scripts/test.sh` installs it where it can); under `CI=true` a missing chromium fails.
use std::path::Path;
use std::process::Command;
use std::time::Duration;

use ricochet_e2e::{TestServer, chromium, submit, wait_finished};
use serde_json::json;

fn headless(browser: &Path, profile: &Path, what: &[&str], url: &str) -> std::process::Output {
    Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--virtual-time-budget=5000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(what)
        .arg(url)
        .output()
        .expect("chromium runs")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pages_list_sweeps_and_show_phase_maps_in_a_headless_browser() {
    let Some(browser) = chromium() else {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "CI=true: chromium (or chromium-browser) must be on PATH for the browser test"
        );
        eprintln!("NOTICE: chromium is not installed; skipping the headless-browser check of the HTML pages");
        return;
    };
    let srv = TestServer::start(2).await;
    let c = reqwest::Client::new();
    let sweep = json!({"name": "browser <check>", "scenario": {"model": "synthetic"},
        "grid": {"v0": [10.0, 20.0, 30.0, 40.0], "beta": [20.0, 30.0, 40.0], "shear_modulus": [89170.0], "rigid": true}});
    let (_, created) = submit(&c, &srv.url, &sweep).await;
    let id = created["id"].as_i64().unwrap();
    wait_finished(&c, &srv.url, id, Duration::from_secs(30)).await;
    let profile = tempfile::tempdir().unwrap();

    let (b, p, index_url) = (browser.clone(), profile.path().to_owned(), format!("{}/", srv.url));
    let index = tokio::task::spawn_blocking(move || headless(&b, &p, &["--dump-dom"], &index_url))
        .await
        .unwrap();
    let dom = String::from_utf8_lossy(&index.stdout);
    assert!(
        dom.contains("browser &lt;check&gt;"),
        "the list shows the sweep's name, escaped:\n{dom}"
    );
    assert!(
        dom.contains(&format!("data-id=\"{id}\" data-status=\"finished\"")),
        "{dom}"
    );
    assert!(dom.contains("<progress max=\"24\" value=\"24\">"), "{dom}");
    // The workers table: the server's in-process pool, alive, under this process's id.
    let worker_id = format!("{}:{}", ricochet_service::worker::pool::host_name(), std::process::id());
    assert!(dom.contains("<table id=\"workers\">"), "{dom}");
    assert!(
        dom.contains(&format!("data-id=\"{worker_id}\" data-status=\"alive\"")),
        "{worker_id} alive in the workers table:\n{dom}"
    );

    let (b, p, page_url) = (
        browser.clone(),
        profile.path().to_owned(),
        format!("{}/sweeps/{id}", srv.url),
    );
    let page = tokio::task::spawn_blocking(move || headless(&b, &p, &["--dump-dom"], &page_url))
        .await
        .unwrap();
    let dom = String::from_utf8_lossy(&page.stdout);
    // Two stiffnesses x four metrics; every image decoded with a positive width.
    let imgs: Vec<&str> = dom.split("<img").skip(1).collect();
    assert_eq!(imgs.len(), 8, "{dom}");
    for img in imgs {
        let loaded = img
            .split("data-loaded=\"")
            .nth(1)
            .and_then(|r| r.split('"').next())
            .and_then(|w| w.parse::<u32>().ok());
        assert!(
            loaded.is_some_and(|w| w > 100),
            "a phase map did not load in the browser: <img{}",
            &img[..img.len().min(300)]
        );
    }
    assert!(dom.contains("id=\"cases\""));

    // A screenshot, kept when RICOCHET_SCREENSHOT names a file (for people to look at).
    let shot = profile.path().join("page.png");
    let arg = format!("--screenshot={}", shot.display());
    let (b, p, page_url) = (browser, profile.path().to_owned(), format!("{}/sweeps/{id}", srv.url));
    let out =
        tokio::task::spawn_blocking(move || headless(&b, &p, &[arg.as_str(), "--window-size=1400,1400"], &page_url))
            .await
            .unwrap();
    let png =
        std::fs::read(&shot).unwrap_or_else(|_| panic!("no screenshot: {}", String::from_utf8_lossy(&out.stderr)));
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    if let Ok(keep) = std::env::var("RICOCHET_SCREENSHOT") {
        std::fs::copy(&shot, keep).unwrap();
    }
    srv.stop().await;
}
