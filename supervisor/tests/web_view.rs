#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! The shore's web page, with real processes: `supervisor run --telemetry` on
//! loopback, `supervisor watch --connect --web` serving the page, read by
//! hand as HTTP and, where Chromium is installed, by a headless browser that
//! runs the page's script.

mod common;

use std::io::{Read, Write};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{finish_ok, free_tcp_port, prefix, root, start_run, supervisor, temp_dir, watchdog};

/// `GET path` on `port` over HTTP/1.0: (status code, body), or None when
/// nothing answers.
fn get(port: u16, path: &str) -> Option<(u16, String)> {
    let mut s = std::net::TcpStream::connect(("127.0.0.1", port)).ok()?;
    s.set_read_timeout(Some(Duration::from_secs(5))).ok()?;
    write!(s, "GET {path} HTTP/1.0\r\nHost: localhost\r\n\r\n").ok()?;
    let mut text = String::new();
    s.read_to_string(&mut text).ok()?;
    let (head, body) = text.split_once("\r\n\r\n")?;
    let code = head.split_whitespace().nth(1)?.parse().ok()?;
    Some((code, body.to_string()))
}

fn live(port: u16) -> Option<serde_json::Value> {
    let (code, body) = get(port, "/live.json")?;
    (code == 200).then(|| serde_json::from_str(&body).ok())?
}

fn chromium() -> Option<&'static str> {
    ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|b| {
            Command::new(b)
                .arg("--version")
                .output()
                .is_ok_and(|o| o.status.success())
        })
}

/// The page's DOM after its script has run for `budget_ms` of virtual time.
fn dom(browser: &str, url: &str) -> String {
    let o = Command::new(browser)
        .args(["--headless", "--disable-gpu", "--no-sandbox", "--dump-dom"])
        .arg("--virtual-time-budget=4000")
        .arg(format!(
            "--user-data-dir={}",
            temp_dir("web-chromium").display()
        ))
        .arg(url)
        .stderr(Stdio::null())
        .output()
        .unwrap();
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The text of the element with `id` in a dumped DOM.
fn text_of<'a>(dom: &'a str, id: &str) -> Option<&'a str> {
    let at = dom.find(&format!("id=\"{id}\""))?;
    let rest = &dom[at..];
    let start = rest.find('>')? + 1;
    let end = rest[start..].find('<')? + start;
    Some(&rest[start..end])
}

#[test]
fn the_web_page_shows_the_remote_ship_live_and_says_when_its_run_ended() {
    let (zport, wport) = (free_tcp_port(), free_tcp_port());
    let endpoint = format!("tcp/127.0.0.1:{zport}");
    let out = temp_dir("web-view");
    let p = prefix("web");
    let scenario = root().join("scenarios/north-sea-pilot.toml");
    let view = supervisor()
        .arg("watch")
        .args(["--plain", "--every-s", "0.25", "--wait-s", "60"])
        .args([
            "--connect",
            &endpoint,
            "--web",
            &format!("127.0.0.1:{wport}"),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // 300 s of ship time at ten times real time: 30 s to look at the page.
    let sailing = format!(
        "--scenario {} --duration-s 300 --realtime-factor 10 --telemetry {endpoint}",
        scenario.display()
    );
    let run = start_run(&sailing.split(' ').collect::<Vec<_>>(), &out, &p);
    // The page's data while the ship sails: its route, track, state and pilot.
    let until = Instant::now() + Duration::from_secs(60);
    let v = loop {
        assert!(Instant::now() < until, "no states on the page in 60 s");
        // The run's facts (title, route) come every 5 s, states ten a second.
        let ready = |v: &serde_json::Value| v["states"].as_u64() >= Some(30) && v["title"] != "";
        if let Some(v) = live(wport).filter(ready) {
            break v;
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    assert_eq!(v["ship"], "north-sea-pilot", "{v}");
    assert!(
        v["title"].as_str().unwrap().contains("north-sea-pilot"),
        "{v}"
    );
    assert!(
        v["waypoints_north_east_m"].as_array().unwrap().len() >= 3,
        "{v}"
    );
    assert!(
        !v["track_east_north_m"].as_array().unwrap().is_empty(),
        "{v}"
    );
    let heading = v["state"]["heading_deg"].as_f64().unwrap();
    assert!((0.0..360.0).contains(&heading), "{v}");
    assert_eq!(v["command"]["mode"], "track control", "{v}");
    assert!(v["series"]["t_s"].as_array().unwrap().len() >= 10, "{v}");
    assert!(v["link"].as_str().unwrap().contains("lost 0"), "{v}");
    assert_eq!(v["ended"], false);
    let (code, page) = get(wport, "/").unwrap();
    assert_eq!(code, 200);
    assert!(page.contains("<canvas id=\"track\""), "{page}");
    assert_eq!(get(wport, "/../etc/passwd").map(|(c, _)| c), Some(404));
    // A browser runs the page's script: it fetched the data and drew it.
    match chromium() {
        Some(b) => {
            let d = dom(b, &format!("http://127.0.0.1:{wport}/"));
            let frames: u32 = d
                .split_once("data-frames=\"")
                .and_then(|(_, r)| r.split('"').next()?.parse().ok())
                .unwrap_or(0);
            assert!(frames >= 1, "the page drew nothing:\n{d}");
            assert_eq!(text_of(&d, "ship"), Some("north-sea-pilot"), "{d}");
            assert_eq!(text_of(&d, "mode"), Some("track control"), "{d}");
            let t: f64 = text_of(&d, "t").unwrap().parse().unwrap();
            assert!(t > 0.0, "{d}");
        }
        None => eprintln!("web_view: skipped the browser's part: no chromium installed (scripts/setup installs it)"),
    }
    // The run ends: the page says so before the view goes.
    finish_ok(run, Duration::from_secs(120));
    let until = Instant::now() + Duration::from_secs(30);
    let mut ended = false;
    while Instant::now() < until {
        match live(wport) {
            Some(v) if v["ended"] == true => {
                ended = true;
                break;
            }
            Some(_) => std::thread::sleep(Duration::from_millis(50)),
            None => break,
        }
    }
    let o = watchdog(view, Duration::from_secs(30));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(ended, "the page never said the run ended");
}

#[test]
fn a_web_address_in_use_is_refused_before_any_wait() {
    let busy = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = busy.local_addr().unwrap().to_string();
    let o = supervisor()
        .args(["watch", "--plain", "--wait-s", "30", "--web", &addr])
        .args(["--connect", "tcp/127.0.0.1:9"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains(&format!("--web {addr}: cannot listen there")),
        "{err}"
    );
}
