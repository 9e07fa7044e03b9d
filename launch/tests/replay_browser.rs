//! `replay.html` in a real browser: headless Chromium opens the replay of a split, the page
//! reports no error, fills its legend with each group's size and C, and its screenshot shows
//! the two groups in their colours. Without Chromium the test says SKIPPED and passes, unless
//! `FLOCK_REQUIRE_CHROMIUM=1` (as in CI) makes that a failure.

use flock_testkit::{workspace, TempDir};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Chromium: `FLOCK_CHROMIUM`, or the first of the usual names on `PATH`.
fn chromium() -> Option<PathBuf> {
    if let Some(path) = std::env::var_os("FLOCK_CHROMIUM") {
        return Some(PathBuf::from(path));
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .flat_map(|dir| ["chromium", "chromium-browser", "google-chrome"].map(|name| dir.join(name)))
        .find(|p| p.is_file())
}

/// Chromium headless on `page` with `what` (`--dump-dom`, `--screenshot=…`), a profile of its
/// own, and no network of its own (the page needs none).
fn headless(browser: &Path, profile: &Path, page: &str, what: &str) -> Output {
    Command::new(browser)
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run"])
        .args(["--disable-background-networking", "--disable-component-update", "--disable-sync"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(["--window-size=1300,1100", "--virtual-time-budget=1500", what, page])
        .output()
        .expect("chromium starts")
}

/// Pixels of the RGBA(8) `image` within 40 of `colour` in every channel.
fn pixels_near(image: &[u8], channels: usize, colour: [u8; 3]) -> usize {
    image.chunks_exact(channels).filter(|p| (0..3).all(|c| p[c].abs_diff(colour[c]) <= 40)).count()
}

#[test]
fn the_replay_of_a_split_shows_its_groups_in_headless_chromium() {
    let Some(browser) = chromium() else {
        assert!(
            std::env::var_os("FLOCK_REQUIRE_CHROMIUM").is_none(),
            "FLOCK_REQUIRE_CHROMIUM is set but no Chromium was found"
        );
        eprintln!("SKIPPED: no Chromium (install Debian's chromium, or set FLOCK_CHROMIUM)");
        return;
    };
    let tmp = TempDir::new("replay");
    let run = tmp.arg("run");
    let o = Command::new(env!("CARGO_BIN_EXE_flock"))
        .args(["sim", "scenarios/case1-split.toml", "--set", "duration=3", "--quiet", "--out", &run])
        .current_dir(workspace())
        .output()
        .expect("flock runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // At 2.9 s, after the split at 1.26 s, paused there.
    let page = format!("file://{}#t=2.9&paused", tmp.path("run/replay.html").display());

    let dom = headless(&browser, &tmp.path("profile-dom"), &page, "--dump-dom");
    assert!(dom.status.success(), "{}", String::from_utf8_lossy(&dom.stderr));
    let dom = String::from_utf8_lossy(&dom.stdout).into_owned();
    let errors = dom.split("id=\"errors\"").nth(1).and_then(|rest| rest.split("</pre>").next()).unwrap_or("");
    assert!(errors.ends_with('>'), "the page reported errors: {errors}");
    let shown: Option<f64> =
        dom.split("<span id=\"time\">t = ").nth(1).and_then(|rest| rest.split(' ').next()).and_then(|t| t.parse().ok());
    assert!(shown.is_some_and(|t| (t - 2.9).abs() < 0.02), "the page shows t = {shown:?}, not 2.9 s");
    for target in [1, 2] {
        let legend = format!("group of target {target}: <span class=\"groups\">60 sensors, C = 1.000</span>");
        assert!(dom.contains(&legend), "no `{legend}` in the page");
    }

    let shot = tmp.path("shot.png");
    let o = headless(&browser, &tmp.path("profile-shot"), &page, &format!("--screenshot={}", shot.display()));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let decoder = png::Decoder::new(std::fs::File::open(&shot).expect("a screenshot"));
    let mut reader = decoder.read_info().expect("a PNG");
    let mut image = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut image).expect("its pixels");
    let channels = info.color_type.samples();
    let pixels = info.width as usize * info.height as usize;
    let background = pixels_near(&image, channels, [245, 245, 245]);
    assert!(background < pixels * 98 / 100, "the screenshot is blank");
    // The two groups' colours (those of every figure): the sensors' dots and the C(t) strip.
    for (target, colour) in [(1, [214, 39, 40]), (2, [44, 160, 44])] {
        let n = pixels_near(&image, channels, colour);
        assert!(n > 500, "group {target}'s colour covers {n} pixels only");
    }
}
