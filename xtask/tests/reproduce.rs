//! End to end: a tiny reproduce run writes every output, and each parses.
use std::path::Path;
use std::process::Command;

fn png_size(path: &Path) -> (u32, u32) {
    let d = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())),
    ));
    let r = d.read_info().unwrap();
    (r.info().width, r.info().height)
}

#[test]
fn tiny_reproduce_writes_every_output() {
    let out = std::env::temp_dir().join(format!("voxguide-repro-{}", std::process::id()));
    let run = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args([
            "reproduce",
            "--size",
            "64",
            "--frames",
            "3",
            "--seeds",
            "1",
            "--make-reference",
            "--reference-spp",
            "16",
        ])
        .arg("--out")
        .arg(&out)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{log}");
    // stderr is a pipe here, as in a log file: plain progress lines stand in for the bar, with
    // scene, mode, seed, frame of total, elapsed and time left, and the last one says all is done.
    let lines: Vec<&str> = log.lines().filter(|l| l.starts_with("progress: reproduce ")).collect();
    assert!(!lines.is_empty(), "no progress lines in a redirected run:\n{log}");
    let last = lines.last().unwrap();
    assert!(last.contains("seed 0 frame 3/3") && last.contains("27 of 27 frames"), "{last}");
    assert!(lines.iter().all(|l| l.contains("elapsed") && l.contains("left")), "{lines:?}");
    assert!(log.lines().any(|l| l.starts_with("progress: reference ")), "references show progress too");

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["meta"]["frames"], 3);
    assert_eq!(summary["meta"]["width"], 64);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for scene in ["cornell-wall", "underwater", "door-ajar"] {
        assert!(report.contains(scene), "report lacks {scene}");
        let s = summary["scenes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["scene"] == scene)
            .expect("scene in summary");
        assert!(s["unguided"]["final_mse"]["mean"].as_f64().unwrap() > 0.0, "{s}");
        // Three pairs (learn/unguided, learn/vct, vct/unguided), four error metrics each.
        let pairs = s["comparisons"].as_array().expect("comparisons");
        assert_eq!(pairs.len(), 3, "three pairs: {s}");
        assert!(
            pairs.iter().all(|c| c["by_metric"].as_array().map(Vec::len) == Some(4)),
            "four metrics: {s}"
        );
        let dir = out.join(scene);
        for mode in ["unguided", "vct", "learn"] {
            let rows = eval::csv::read_rows(&dir.join(format!("{mode}.csv"))).unwrap();
            assert_eq!(rows.len(), 3, "{scene} {mode}: one row per frame");
            assert!(rows.iter().all(|r| r.mse.is_finite() && r.mse > 0.0 && r.nonfinite == 0));
            assert!(rows.last().unwrap().flip.is_some_and(|f| f > 0.0), "FLIP at the final frame");
            assert_eq!(png_size(&dir.join(format!("{mode}.png"))), (64, 64));
            let (img, _) = eval::read_exr(&dir.join(format!("{mode}.exr"))).unwrap();
            assert_eq!((img.width, img.height), (64, 64));
            assert!(png_size(&dir.join(format!("{mode}-error.png"))).0 >= 64);
        }
        for plot in ["mse-frame", "fps-frame", "mse-time"] {
            let (w, h) = png_size(&dir.join(format!("{scene}-{plot}.png")));
            assert!(w >= 320 && h >= 200, "{plot}: {w}x{h}");
        }
        assert!(report.contains(&format!("{scene}/{scene}-mse-frame.png")), "report does not embed the plot");
        // The references made on the way carry their noise floor, and the summary has it.
        assert!(s["reference_floor"]["mse"].as_f64().unwrap() > 0.0, "{s}");
        for mode in ["vct", "learn"] {
            assert!(
                report.contains(&format!("{scene}/{mode}-error.png")),
                "report does not embed {mode}'s error map"
            );
        }
    }
    // The underwater reference was made with the guide (the scene has a dielectric).
    let meta = eval::reference::read_meta(&out.join("reference").join("underwater-64x64.exr")).unwrap();
    assert_eq!(meta.mode, eval::Mode::Vct);

    // `report` rebuilds summary.json from the CSVs alone: the same numbers.
    let before = std::fs::read_to_string(out.join("summary.json")).unwrap();
    std::fs::remove_file(out.join("report.md")).unwrap();
    let status = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["report", "--out"])
        .arg(&out)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    assert_eq!(std::fs::read_to_string(out.join("summary.json")).unwrap(), before);
    assert!(out.join("report.md").exists());
    let _ = std::fs::remove_dir_all(&out);
}
