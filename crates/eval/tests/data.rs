//! CSV round trip, the summary computed from rows, and the report generated from the summary.
mod common;

use common::*;
use eval::csv::{FRAME_COLUMNS, read_rows, write_rows};
use eval::report::{Figure, ReportLinks, SceneFigures, render_report, write_report};
use eval::summary::{Stat, Summary, utc_date};
use eval::{FrameRow, Mode};

#[test]
fn csv_round_trip_and_header() {
    let dir = test_dir("csv");
    let path = dir.join("frames.csv");
    let mut rows = synthetic_rows();
    rows[5].mse = f64::NAN; // a broken frame must survive the file, not vanish
    rows[6].nonfinite = 17;
    write_rows(&path, &rows).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let header = text.lines().next().unwrap();
    assert_eq!(
        header,
        "scene,mode,seed,frame,spp,gpu_ms,wall_ms,cum_gpu_ms,cum_wall_ms,mse,relmse,mse_srgb,guide_ms,nonfinite,flip"
    );
    assert_eq!(header.split(',').collect::<Vec<_>>(), FRAME_COLUMNS);
    assert!(
        text.lines().nth(1).unwrap().starts_with("cornell-wall,unguided,1,1,1,"),
        "{}",
        text.lines().nth(1).unwrap()
    );
    let back = read_rows(&path).unwrap();
    assert_eq!(back.len(), rows.len());
    assert!(back[5].mse.is_nan());
    rows[5].mse = 0.0;
    let mut back2 = back.clone();
    back2[5].mse = 0.0;
    assert_eq!(back2, rows, "every field round-trips bit-exactly");
    // An empty run still has the header; a file with other columns is refused.
    write_rows(&path, &[]).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap().trim(), FRAME_COLUMNS.join(","));
    assert!(read_rows(&path).unwrap().is_empty());
    std::fs::write(&path, "scene,mode\ncornell,guided\n").unwrap();
    let e = read_rows(&path).unwrap_err().to_string();
    assert!(e.contains("header"), "{e}");
}

fn row(mode: Mode, seed: u64, frame: u32, gpu_ms: f64, mse: f64, guide_ms: f64) -> FrameRow {
    FrameRow {
        scene: "box".into(),
        mode,
        seed,
        frame,
        spp: frame,
        gpu_ms,
        wall_ms: 2.0 * gpu_ms,
        cum_gpu_ms: gpu_ms * f64::from(frame),
        cum_wall_ms: 2.0 * gpu_ms * f64::from(frame),
        mse,
        relmse: 10.0 * mse,
        mse_srgb: 0.5 * mse,
        guide_ms,
        nonfinite: 0,
        flip: None,
    }
}

#[test]
fn summary_hand_computed() {
    // Unguided: 40 ms/frame (25 FPS), final MSE 0.04 and 0.06 for seeds 1, 2.
    // Guided: 50 ms/frame (20 FPS) of which 5 ms guide build, final MSE 0.02 for both seeds.
    let mut rows = Vec::new();
    for seed in [1, 2] {
        rows.push(row(Mode::Unguided, seed, 1, 40.0, 1.0, 0.0));
        rows.push(row(Mode::Unguided, seed, 2, 40.0, if seed == 1 { 0.04 } else { 0.06 }, 0.0));
        rows.push(row(Mode::Guided, seed, 2, 50.0, 0.02, 5.0)); // out of order on purpose
        rows.push(row(Mode::Guided, seed, 1, 50.0, 1.0, 5.0));
    }
    let s = Summary::from_rows(meta(), &rows).unwrap();
    assert_eq!(s.scenes.len(), 1);
    let sc = &s.scenes[0];
    let u = sc.unguided.as_ref().unwrap();
    let g = sc.guided.as_ref().unwrap();
    assert_eq!(u.frames, 2);
    assert_eq!(u.seeds, vec![1, 2]);
    assert!((u.fps_gpu.mean - 25.0).abs() < 1e-12 && u.fps_gpu.std == 0.0);
    assert!((u.fps_wall.mean - 12.5).abs() < 1e-12);
    assert!((g.fps_gpu.mean - 20.0).abs() < 1e-12);
    assert!((u.final_mse.mean - 0.05).abs() < 1e-12);
    assert!((u.final_mse.std - (0.0002f64).sqrt()).abs() < 1e-12, "sample std of 0.04, 0.06");
    assert_eq!((u.final_mse.min, u.final_mse.max), (0.04, 0.06));
    assert!((u.final_relmse.mean - 0.5).abs() < 1e-12);
    assert!((u.final_mse_srgb.mean - 0.025).abs() < 1e-12);
    assert_eq!(g.guide_ms_per_frame.mean, 5.0);
    assert_eq!(g.guide_ms_total.mean, 10.0);
    assert_eq!(u.guide_ms_total.mean, 0.0);
    assert_eq!(u.total_gpu_ms.mean, 80.0);
    // (0.05 * 80) / (0.02 * 100) = 2
    assert!((sc.efficiency_ratio_gpu.unwrap() - 2.0).abs() < 1e-12);
    assert!((sc.efficiency_ratio_wall.unwrap() - 2.0).abs() < 1e-12);
    assert!((sc.mse_ratio.unwrap() - 0.4).abs() < 1e-12);
    let per_seed = sc.efficiency_ratio_gpu_per_seed.unwrap();
    assert_eq!(per_seed.n, 2);
    assert!((per_seed.min - 1.6).abs() < 1e-12 && (per_seed.max - 2.4).abs() < 1e-12);
    assert!(sc.efficiency_ratio_gpu_corrected.is_none(), "no floor, no correction");
    // A reference noise floor of 0.01: (0.04 * 80) / (0.01 * 100) = 3.2, MSE ratio 0.25.
    let mut m = meta();
    let floor = eval::reference::NoiseFloor { mse: 0.01, relmse: 0.1, mse_srgb: 0.001 };
    m.reference_floor.insert(sc.scene.clone(), floor);
    let fs = Summary::from_rows(m.clone(), &rows).unwrap();
    let fc = &fs.scenes[0];
    assert_eq!(fc.reference_floor, Some(floor));
    assert!((fc.efficiency_ratio_gpu_corrected.unwrap() - 3.2).abs() < 1e-12);
    assert!((fc.mse_ratio_corrected.unwrap() - 0.25).abs() < 1e-12);
    assert_eq!(fc.efficiency_ratio_gpu, sc.efficiency_ratio_gpu, "the raw figures stay raw");
    // A floor above the guided MSE makes the correction meaningless, not negative.
    m.reference_floor.insert(sc.scene.clone(), eval::reference::NoiseFloor { mse: 0.03, ..floor });
    assert!(Summary::from_rows(m, &rows).unwrap().scenes[0].efficiency_ratio_gpu_corrected.is_none());
    // A seed that stopped early: final values are at the last frame all seeds reached.
    rows.retain(|r| !(r.mode == Mode::Unguided && r.seed == 2 && r.frame == 2));
    let s = Summary::from_rows(meta(), &rows).unwrap();
    assert_eq!(s.scenes[0].unguided.as_ref().unwrap().frames, 1);
    assert!(Summary::from_rows(meta(), &[]).is_err());
}

#[test]
fn summary_json_round_trip_with_nan() {
    let dir = test_dir("summary");
    let mut rows = synthetic_rows();
    rows.iter_mut()
        .filter(|r| r.scene == "underwater" && r.mode == Mode::Guided && r.seed == 2)
        .for_each(|r| r.mse = f64::NAN);
    let s = Summary::from_rows(meta(), &rows).unwrap();
    assert_eq!(s.scenes.iter().map(|s| s.scene.as_str()).collect::<Vec<_>>(), ["cornell-wall", "underwater"]);
    let uw = s.scene("underwater").unwrap();
    assert!(uw.guided.as_ref().unwrap().final_mse.mean.is_nan(), "NaN is reported, not dropped");
    let path = dir.join("summary.json");
    s.write_json(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("\"efficiency_ratio_gpu\"") && text.contains("null"));
    let back = Summary::read_json(&path).unwrap();
    assert_eq!(back.scenes[0], s.scenes[0]);
    assert_eq!(back.meta, s.meta);
    assert!(back.scene("underwater").unwrap().guided.as_ref().unwrap().final_mse.mean.is_nan());
    assert!(back.scene("underwater").unwrap().efficiency_ratio_gpu.is_none());
}

#[test]
fn stat_and_date() {
    let s = Stat::of(&[1.0, 2.0, 3.0, 4.0]).unwrap();
    assert_eq!((s.mean, s.min, s.max, s.n), (2.5, 1.0, 4.0, 4));
    assert!((s.std - (5.0f64 / 3.0).sqrt()).abs() < 1e-12);
    assert!(Stat::of(&[]).is_none());
    let t = std::time::UNIX_EPOCH + std::time::Duration::from_secs(1_709_210_096); // 2024-02-29 12:34:56 UTC
    assert_eq!(utc_date(t), "2024-02-29");
    assert_eq!(utc_date(std::time::UNIX_EPOCH), "1970-01-01");
}

#[test]
fn report_has_poster_table_and_summary_numbers() {
    let dir = test_dir("report");
    let rows = synthetic_rows();
    let mut m = meta();
    m.extra.insert("reference_spp.cornell-wall".into(), "512".into());
    m.extra.insert("reference_mode.underwater".into(), "vct alpha=0.5 emitters=on".into());
    m.extra.insert("reference_spp.underwater".into(), "256".into());
    let s = Summary::from_rows(m, &rows).unwrap();
    let links = ReportLinks {
        scenes: vec![SceneFigures {
            scene: "cornell-wall".into(),
            plots: vec![Figure::new("MSE vs frame", &dir, &dir.join("plots/cornell-wall-mse-frame.png"))],
            images: vec![Figure::new("guided, 30 frames", &dir, &dir.join("images/cornell-wall-guided.png"))],
        }],
        data: vec![Figure::new("per-frame CSV", &dir, &dir.join("frames.csv"))],
    };
    let md = render_report(&s, &links);
    assert!(md.contains(
        "| Scene | Mode | FPS (GPU) | FPS (wall) | Poster FPS | MSE (sRGB) | Poster MSE | MSE (linear) | relMSE | FLIP | Efficiency ratio (linear MSE, GPU time) [95 % CI] | Guide build [ms/frame] | Adapter | Date | Revision |"
    ), "{md}");
    let cw = s.scene("cornell-wall").unwrap();
    let u = cw.unguided.as_ref().unwrap();
    let g = cw.guided.as_ref().unwrap();
    assert!(
        md.contains(
            "References: cornell-wall 512 spp (unguided); underwater 256 spp (vct alpha=0.5 emitters=on)."
        ),
        "{md}"
    );
    let fps = format!("{} ± {}", eval::report::sig3(u.fps_gpu.mean), eval::report::sig2(u.fps_gpu.std));
    assert!(md.contains(&format!("| cornell-wall | unguided | {fps} |")), "{fps}\n{md}");
    assert!(md.contains(&eval::report::sig3(g.final_mse_srgb.mean)), "{md}");
    assert!(md.contains(&format!("{:.3}", cw.efficiency_ratio_gpu.unwrap())), "{md}");
    // The poster's numbers beside ours.
    for n in ["26.3", "0.044", "25.8", "0.039", "15.4", "0.045", "15.0", "0.036", "GTX 1070"] {
        assert!(md.contains(n), "poster number {n} missing\n{md}");
    }
    for m in ["llvmpipe (Vulkan)", "2025-01-02", "abc1234"] {
        assert!(md.contains(m), "{m}");
    }
    assert!(md.contains("![MSE vs frame](plots/cornell-wall-mse-frame.png)"), "{md}");
    assert!(md.contains("(images/cornell-wall-guided.png)"));
    assert!(md.contains("[per-frame CSV](frames.csv)"));
    assert!(!md.contains("## Warnings"));
    let path = dir.join("report.md");
    write_report(&path, &s, &links).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), md);
}
