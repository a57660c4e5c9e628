//! A self-contained interactive HTML viewer of robot solutions and planned motions
//! (`tt ik query --html`, `tt plan query --html`): one file, no network, plain JavaScript on a
//! 2-D canvas (`viewer.js`, embedded), so it opens in any browser, offline.
//!
//! # The embedded data
//!
//! The page carries one JSON object in `<script type="application/json" id="tt-data">`:
//!
//! ```json
//! {"title": "...", "planar": false,
//!  "scene": {"shapes": [...]},            // the scene file schema (robot::geometry)
//!  "targets": [[x, y, z], ...],
//!  "poses": [{"label": "best", "cost": 0.01, "points": [[x, y, z], ...],
//!             "spheres": [[x, y, z, r], ...]}, ...],
//!  "motion": [{"points": [...], "spheres": [...]}, ...]}   // empty unless a planned motion
//! ```
//!
//! `points` are the joint frames' origins from the base to the tip (the arm drawn as a
//! polyline), `spheres` the collision spheres of the obstacle cost in the world frame; planar
//! arms have `z = 0`. With a motion, `poses` are its decided configurations (pick, place,
//! start) drawn in grey and the motion's pose at the slider's time in colour.

use anyhow::{Context, Result};
use robotics::robot::transform::Iso;
use robotics::robot::{FkWorkspace, IkProblem};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// The viewer's script (see the module docs).
pub const VIEWER_JS: &str = include_str!("viewer.js");

/// One configuration as the viewer draws it: frame origins and collision spheres.
fn pose(problem: &IkProblem, q: &[f64]) -> Value {
    let kin = problem.kinematics();
    let mut frames: Vec<Iso<f64>> = Vec::new();
    kin.frames_into(q, &mut frames);
    let mut points: Vec<[f64; 3]> = frames.iter().map(|t| t.p).collect();
    points.push(kin.tip(q).p);
    let mut ws = FkWorkspace::default();
    kin.eval(q, &mut ws);
    let spheres: Vec<[f64; 4]> = ws
        .centers
        .iter()
        .zip(kin.spheres())
        .filter(|(_, &(_, _, r))| r > 0.0)
        .map(|(c, &(_, _, r))| [c[0], c[1], c[2], r])
        .collect();
    json!({"points": points, "spheres": spheres})
}

/// The page's data object (module docs): `poses` with their labels and costs, `motion` the
/// configurations along a planned motion (empty for IK solutions), `target` the targets one
/// after another (`task_dims` values each; planar ones get `z = 0`).
pub fn data(
    problem: &IkProblem,
    title: &str,
    target: &[f64],
    poses: &[(String, Option<f64>, Vec<f64>)],
    motion: &[Vec<f64>],
) -> Value {
    let td = problem.task_dims().max(1);
    let targets: Vec<[f64; 3]> = target
        .chunks(td)
        .map(|t| {
            [
                t[0],
                t.get(1).copied().unwrap_or(0.0),
                t.get(2).copied().unwrap_or(0.0),
            ]
        })
        .collect();
    let poses: Vec<Value> = poses
        .iter()
        .map(|(label, cost, q)| {
            let mut p = pose(problem, q);
            p["label"] = json!(label);
            if let Some(c) = cost {
                p["cost"] = json!(c);
            }
            p
        })
        .collect();
    let motion: Vec<Value> = motion.iter().map(|q| pose(problem, q)).collect();
    json!({
        "title": title,
        "planar": problem.robot.planar,
        "scene": problem.scene.to_json(),
        "targets": targets,
        "poses": poses,
        "motion": motion,
    })
}

/// The HTML page around `data` (module docs).
pub fn page(data: &Value) -> String {
    // `</` inside the JSON would end the script element early.
    let json = data.to_string().replace("</", "<\\/");
    format!(
        r#"<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>tt viewer</title>
<style>
html, body {{ margin: 0; height: 100%; font: 14px sans-serif; }}
#bar {{ position: absolute; top: 0; left: 0; right: 0; padding: 6px 10px; background: #f4f4f4;
  border-bottom: 1px solid #ccc; display: flex; gap: 12px; align-items: center; }}
#view {{ position: absolute; top: 38px; left: 0; width: 100%; height: calc(100% - 38px); }}
#help {{ color: #666; margin-left: auto; }}
</style>
</head>
<body>
<div id="bar">
<strong id="title"></strong>
<select id="pose"><option value="-1">all solutions</option></select>
<button id="play">play</button>
<input id="time" type="range" min="0" max="0" value="0">
<label><input id="spheres" type="checkbox" checked> collision spheres</label>
<span id="help">drag: rotate, wheel: zoom, double-click: reset</span>
</div>
<canvas id="view"></canvas>
<script type="application/json" id="tt-data">{json}</script>
<script>
{VIEWER_JS}
</script>
</body>
</html>
"#
    )
}

/// Write the page to `path` (the extension set to `.html`); returns the path written.
pub fn write(path: &Path, data: &Value) -> Result<PathBuf> {
    let out = path.with_extension("html");
    std::fs::write(&out, page(data))
        .with_context(|| format!("cannot write the viewer {}", out.display()))?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use robotics::robot::{IkWeights, Orientation, Robot, Scene};

    fn panda() -> IkProblem {
        IkProblem::new(
            Robot::builtin("panda", None).unwrap(),
            Scene::builtin("panda-shelf").unwrap(),
            Orientation::Free,
            IkWeights::thesis(),
        )
        .unwrap()
    }

    /// The page data of two Panda poses on `panda-shelf` with a target, and (with `motion`)
    /// the five-pose motion between them.
    fn two_pose_data(p: &IkProblem, title: &str, motion: bool) -> Value {
        let qs = [
            vec![0.3, -0.4, 0.2, -2.0, 0.1, 1.8, 0.5],
            vec![0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
        ];
        let poses: Vec<Vec<f64>> = if motion {
            (0..5)
                .map(|t| {
                    let s = t as f64 / 4.0;
                    qs[0]
                        .iter()
                        .zip(&qs[1])
                        .map(|(a, b)| a + s * (b - a))
                        .collect()
                })
                .collect()
        } else {
            vec![]
        };
        data(
            p,
            title,
            &[0.6, 0.1, 0.4],
            &[
                ("best".into(), Some(0.01), qs[0].clone()),
                ("#2".into(), None, qs[1].clone()),
            ],
            &poses,
        )
    }

    /// The JSON text embedded in a page.
    fn embedded(html: &str) -> String {
        let start = html.find(r#"id="tt-data">"#).unwrap() + r#"id="tt-data">"#.len();
        let end = start + html[start..].find("</script>").unwrap();
        html[start..end].replace("<\\/", "</")
    }

    #[test]
    fn the_page_embeds_the_poses_scene_and_targets() {
        let p = panda();
        let q = vec![0.3, -0.4, 0.2, -2.0, 0.1, 1.8, 0.5];
        let d = data(
            &p,
            "IK </script> test",
            &[0.6, 0.1, 0.4],
            &[("best".into(), Some(0.01), q.clone())],
            &[],
        );
        let html = page(&d);
        // The page holds the data's text exactly (serde_json's parser may move a float by
        // an ulp, so the text is compared, not the parsed value).
        let text = embedded(&html);
        assert_eq!(text, d.to_string());
        let back: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(back["title"], "IK </script> test");
        let pose = &back["poses"][0];
        let pts = pose["points"].as_array().unwrap();
        // The tip is the last point, at the forward kinematics' tip.
        let tip = p.kinematics().tip(&q).p;
        let last = pts.last().unwrap();
        for k in 0..3 {
            assert!((last[k].as_f64().unwrap() - tip[k]).abs() < 1e-15);
        }
        assert!(!pose["spheres"].as_array().unwrap().is_empty());
        assert_eq!(
            back["scene"]["shapes"].as_array().unwrap().len(),
            p.scene.shapes.len()
        );
        assert_eq!(back["targets"][0][2], 0.4);
        assert!(html.contains("<canvas id=\"view\">") && html.contains("ttViewer"));
    }

    /// Opens a plan's page in headless Chromium (when the machine has it; `.ci/run`
    /// installs Debian's `chromium`): the script must run to its end without an error, draw
    /// more primitives than the scene's box edges alone (the exact counts are the Node
    /// test's), and paint the canvas (a screenshot with many non-white pixels below the
    /// control bar).
    #[test]
    fn the_page_renders_in_headless_chromium() {
        let Some(chromium) = ["chromium", "chromium-browser", "google-chrome"]
            .into_iter()
            .find(|c| {
                std::process::Command::new(c)
                    .arg("--version")
                    .output()
                    .is_ok()
            })
        else {
            eprintln!("chromium not found: the viewer's browser test is skipped");
            return;
        };
        let d = two_pose_data(&panda(), "chromium test", true);
        let dir = std::env::temp_dir().join(format!("tt-viewer-chromium-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let html = write(&dir.join("plan"), &d).unwrap();
        let url = format!("file://{}", html.display());
        let run = |extra: &[String]| {
            let out = std::process::Command::new(chromium)
                .args([
                    "--headless",
                    "--no-sandbox",
                    "--disable-gpu",
                    "--disable-quic",
                    "--no-first-run",
                    "--disable-background-networking",
                    "--disable-component-update",
                    "--disable-sync",
                    "--hide-scrollbars",
                    "--window-size=800,600",
                    "--virtual-time-budget=3000",
                ])
                .arg(format!("--user-data-dir={}", dir.join("profile").display()))
                .args(extra)
                .arg(&url)
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            String::from_utf8_lossy(&out.stdout).into_owned()
        };
        let dom = run(&["--dump-dom".to_string()]);
        assert!(!dom.contains("data-error=\""), "{dom}");
        assert!(
            dom.contains("chromium test"),
            "the script did not set the title: {dom}"
        );
        let items: usize = dom
            .split("data-items=\"")
            .nth(1)
            .and_then(|s| s.split('"').next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("no data-items on the canvas: {dom}"));
        // The page's first view (the first pose of the motion): every scene box's 12 edges,
        // the arm and the target cross, and the spheres; the Node test checks the counts
        // themselves, here they must be there at all.
        let boxes = d["scene"]["shapes"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|s| s["kind"] == "box")
            .count();
        assert!(items > 12 * boxes, "{items} items for {boxes} boxes");
        let shot = dir.join("shot.png");
        run(&[format!("--screenshot={}", shot.display())]);
        let img = resvg::tiny_skia::Pixmap::load_png(&shot).unwrap();
        let (w, h) = (img.width() as usize, img.height() as usize);
        let px = img.pixels();
        let painted = (60..h)
            .flat_map(|y| (0..w).map(move |x| y * w + x))
            .filter(|&i| {
                let c = px[i];
                c.red() < 235 || c.green() < 235 || c.blue() < 235
            })
            .count();
        assert!(
            painted > 2000,
            "only {painted} painted pixels of {w} x {h} below the bar"
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    /// Runs the viewer's `render` under Node (when the machine has it) with a recording
    /// canvas context, on a page's own data: it must draw every shape edge, pose segment and
    /// target, project the scene's centre near the canvas centre, and put a box's corners
    /// where the quaternion says.
    #[test]
    fn the_script_renders_under_node() {
        if std::process::Command::new("node")
            .arg("--version")
            .output()
            .is_err()
        {
            eprintln!("node not found: the script's render test is skipped");
            return;
        }
        let p = panda();
        let dir = std::env::temp_dir().join(format!("tt-viewer-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (name, motion) in [("ik", false), ("plan", true)] {
            let d = two_pose_data(&p, name, motion);
            let data_path = dir.join(format!("{name}.json"));
            std::fs::write(&data_path, d.to_string()).unwrap();
            let script = dir.join("viewer.js");
            std::fs::write(&script, VIEWER_JS).unwrap();
            let harness = format!(
                r#"
const fs = require('fs');
eval(fs.readFileSync({script:?}, 'utf8'));
const v = globalThis.ttViewer;
const data = JSON.parse(fs.readFileSync({data:?}, 'utf8'));
const calls = {{ lines: 0, arcs: 0, bad: 0 }};
const ctx = {{
  clearRect() {{}}, beginPath() {{}}, stroke() {{}}, fill() {{}},
  moveTo(x, y) {{ if (!isFinite(x) || !isFinite(y)) calls.bad++; }},
  lineTo(x, y) {{ calls.lines++; if (!isFinite(x) || !isFinite(y)) calls.bad++; }},
  arc(x, y, r) {{ calls.arcs++; if (!isFinite(x) || !isFinite(y) || !(r > 0)) calls.bad++; }},
}};
const view = {{ yaw: -1, pitch: 0.4, zoom: 1, pose: -1, time: 2, spheres: true }};
const n = v.render(ctx, data, view, 800, 600);
const b = v.bounds(data);
const pc = v.camera(view, b, 800, 600)(b.center);
const box = data.scene.shapes.find((s) => s.kind === 'box');
const c = v.boxCorners({{ center: [1, 2, 3], size: [2, 4, 6], quaternion: [Math.SQRT1_2, 0, 0, Math.SQRT1_2] }});
console.log(JSON.stringify({{ n, calls, pc, corner: c[7], boxes: box ? 1 : 0 }}));
"#,
                script = script.display().to_string(),
                data = data_path.display().to_string(),
            );
            let out = std::process::Command::new("node")
                .arg("-e")
                .arg(&harness)
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            let r: Value = serde_json::from_slice(&out.stdout).unwrap();
            let shapes = d["scene"]["shapes"].as_array().unwrap();
            let boxes = shapes.iter().filter(|s| s["kind"] == "box").count();
            let segs = |pose: &Value| pose["points"].as_array().unwrap().len() - 1;
            let spheres = |pose: &Value| pose["spheres"].as_array().unwrap().len();
            // Lines: 12 per box, the arm's segments, two per target cross; arcs: spheres.
            let (arm_lines, arm_arcs) = if !motion {
                (
                    segs(&d["poses"][0]) + segs(&d["poses"][1]),
                    spheres(&d["poses"][0]),
                )
            } else {
                let m = &d["motion"][2];
                let steps = d["motion"].as_array().unwrap().len();
                (
                    segs(m) + segs(&d["poses"][0]) + segs(&d["poses"][1]) + steps - 1,
                    spheres(m),
                )
            };
            assert_eq!(r["calls"]["bad"], 0, "{name}: {r}");
            assert_eq!(
                r["calls"]["lines"].as_u64().unwrap() as usize,
                12 * boxes + arm_lines + 2,
                "{name}: {r}"
            );
            assert_eq!(
                r["calls"]["arcs"].as_u64().unwrap() as usize,
                arm_arcs,
                "{name}"
            );
            let pc = r["pc"].as_array().unwrap();
            assert!((pc[0].as_f64().unwrap() - 400.0).abs() < 1e-6, "{r}");
            assert!((pc[1].as_f64().unwrap() - 300.0).abs() < 1e-6, "{r}");
            // A quarter turn about z maps the box's +x+y+z corner (1, 2, 3) to (-2, 1, 3).
            let corner: Vec<f64> = r["corner"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            let want = [1.0 - 2.0, 2.0 + 1.0, 3.0 + 3.0];
            for k in 0..3 {
                assert!((corner[k] - want[k]).abs() < 1e-12, "{corner:?}");
            }
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
