//! CSV round trip, the summary computed from rows, and the report generated from the summary.
mod common;

use common::*;
use eval::csv::{FRAME_COLUMNS, read_rows, write_rows};
use eval::report::{Figure, ReportLinks, SceneFigures, render_report, write_report};
use eval::summary::{Pair, Stat, Summary, utc_date};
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
    // Vct: 50 ms/frame (20 FPS) of which 5 ms guide build, final MSE 0.02 for both seeds. No
    // learn rows: a two-mode run, which has the vct/unguided comparison only.
    let mut rows = Vec::new();
    for seed in [1, 2] {
        rows.push(row(Mode::Unguided, seed, 1, 40.0, 1.0, 0.0));
        rows.push(row(Mode::Unguided, seed, 2, 40.0, if seed == 1 { 0.04 } else { 0.06 }, 0.0));
        rows.push(row(Mode::Vct, seed, 2, 50.0, 0.02, 5.0)); // out of order on purpose
        rows.push(row(Mode::Vct, seed, 1, 50.0, 1.0, 5.0));
    }
    let s = Summary::from_rows(meta(), &rows).unwrap();
    assert_eq!(s.scenes.len(), 1);
    let sc = &s.scenes[0];
    let u = sc.unguided.as_ref().unwrap();
    let g = sc.vct.as_ref().unwrap();
    assert!(sc.learn.is_none());
    assert_eq!(sc.modes().count(), 2);
    let pairs: Vec<Pair> = sc.comparisons.iter().map(|c| c.pair).collect();
    assert_eq!(pairs, [Pair::VCT_UNGUIDED], "a two-mode run compares vct with unguided only");
    let vu = sc.comparison(Pair::VCT_UNGUIDED).unwrap();
    assert!(sc.comparison(Pair::LEARN_UNGUIDED).is_none() && sc.comparison(Pair::LEARN_VCT).is_none());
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
    assert!((vu.efficiency_ratio_gpu.unwrap() - 2.0).abs() < 1e-12);
    assert!((vu.efficiency_ratio_wall.unwrap() - 2.0).abs() < 1e-12);
    assert!((vu.mse_ratio.unwrap() - 0.4).abs() < 1e-12);
    let per_seed = vu.efficiency_ratio_gpu_per_seed.unwrap();
    assert_eq!(per_seed.n, 2);
    assert!((per_seed.min - 1.6).abs() < 1e-12 && (per_seed.max - 2.4).abs() < 1e-12);
    assert!(vu.efficiency_ratio_gpu_corrected.is_none(), "no floor, no correction");
    // A reference noise floor of 0.01: (0.04 * 80) / (0.01 * 100) = 3.2, MSE ratio 0.25.
    let mut m = meta();
    let floor = eval::reference::NoiseFloor { mse: 0.01, relmse: 0.1, mse_srgb: 0.001 };
    m.reference_floor.insert(sc.scene.clone(), floor);
    let fs = Summary::from_rows(m.clone(), &rows).unwrap();
    assert_eq!(fs.scenes[0].reference_floor, Some(floor));
    let fc = fs.scenes[0].comparison(Pair::VCT_UNGUIDED).unwrap();
    assert!((fc.efficiency_ratio_gpu_corrected.unwrap() - 3.2).abs() < 1e-12);
    assert!((fc.mse_ratio_corrected.unwrap() - 0.25).abs() < 1e-12);
    assert_eq!(fc.efficiency_ratio_gpu, vu.efficiency_ratio_gpu, "the raw figures stay raw");
    // A floor above the guided MSE makes the correction meaningless, not negative.
    m.reference_floor.insert(sc.scene.clone(), eval::reference::NoiseFloor { mse: 0.03, ..floor });
    let high = Summary::from_rows(m, &rows).unwrap();
    assert!(high.scenes[0].comparison(Pair::VCT_UNGUIDED).unwrap().efficiency_ratio_gpu_corrected.is_none());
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
        .filter(|r| r.scene == "underwater" && r.mode == Mode::Vct && r.seed == 2)
        .for_each(|r| r.mse = f64::NAN);
    let s = Summary::from_rows(meta(), &rows).unwrap();
    assert_eq!(s.scenes.iter().map(|s| s.scene.as_str()).collect::<Vec<_>>(), ["cornell-wall", "underwater"]);
    let uw = s.scene("underwater").unwrap();
    assert!(uw.vct.as_ref().unwrap().final_mse.mean.is_nan(), "NaN is reported, not dropped");
    let path = dir.join("summary.json");
    s.write_json(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("\"efficiency_ratio_gpu\"") && text.contains("null"));
    let back = Summary::read_json(&path).unwrap();
    assert_eq!(back.scenes[0], s.scenes[0]);
    assert_eq!(back.meta, s.meta);
    let uw = back.scene("underwater").unwrap();
    assert!(uw.vct.as_ref().unwrap().final_mse.mean.is_nan());
    assert!(uw.comparison(Pair::VCT_UNGUIDED).unwrap().efficiency_ratio_gpu.is_none());
    assert!(uw.comparison(Pair::LEARN_VCT).unwrap().efficiency_ratio_gpu.is_none(), "NaN on either side");
    let lu = uw.comparison(Pair::LEARN_UNGUIDED).unwrap();
    assert!(lu.efficiency_ratio_gpu.is_some_and(f64::is_finite), "the other pairs keep their numbers");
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
        "| Scene | Mode | FPS (GPU) | FPS (wall) | Poster FPS | MSE (sRGB) | Poster MSE | MSE (linear) | relMSE | FLIP | Efficiency ratio vs unguided (linear MSE, GPU time) [95 % CI] | Guide build [ms/frame] | Adapter | Date | Revision |"
    ), "{md}");
    let cw = s.scene("cornell-wall").unwrap();
    let u = cw.unguided.as_ref().unwrap();
    let g = cw.vct.as_ref().unwrap();
    let l = cw.learn.as_ref().unwrap();
    assert!(
        md.contains(
            "References: cornell-wall 512 spp (unguided); underwater 256 spp (vct alpha=0.5 emitters=on)."
        ),
        "{md}"
    );
    let fps = format!("{} ± {}", eval::report::sig3(u.fps_gpu.mean), eval::report::sig2(u.fps_gpu.std));
    assert!(md.contains(&format!("| cornell-wall | unguided | {fps} |")), "{fps}\n{md}");
    assert!(md.contains(&eval::report::sig3(g.final_mse_srgb.mean)), "{md}");
    let lfps = format!("{} ± {}", eval::report::sig3(l.fps_gpu.mean), eval::report::sig2(l.fps_gpu.std));
    assert!(md.contains(&format!("| cornell-wall | learn | {lfps} |")), "{lfps}\n{md}");
    assert!(md.contains("*learn* is a guide that learns") && md.contains("*vct* is the poster's guide"));
    // Every pair has its row in the comparison table, with its own ratio, and its per-metric table.
    for pair in Pair::ALL {
        let c = cw.comparison(pair).unwrap();
        let cell = eval::report::ratio_ci(c.efficiency_ratio_gpu, c.efficiency_ratio_gpu_ci);
        assert!(md.contains(&format!("| cornell-wall | {pair} | {cell} |")), "{pair}: {cell}\n{md}");
        assert!(md.contains(&format!("### cornell-wall: {pair}\n")), "{pair}\n{md}");
        assert!(md.contains(&format!("- **underwater**, {pair}: ")), "{pair} headline\n{md}");
    }
    // Learn's efficiency against unguided in its own row of the frame table.
    let lu = cw.comparison(Pair::LEARN_UNGUIDED).unwrap();
    let cell = eval::report::ratio_ci(lu.efficiency_ratio_gpu, lu.efficiency_ratio_gpu_ci);
    assert!(md.lines().any(|r| r.starts_with("| cornell-wall | learn |") && r.contains(&cell)), "{md}");
    // The poster's vct/unguided MSE ratio (0.039 / 0.044), in the vct/unguided row only.
    let poster = format!("{:.3}", 0.039 / 0.044);
    let with_poster: Vec<&str> = md.lines().filter(|r| r.contains(&format!("| {poster} |"))).collect();
    assert!(with_poster.len() == 1 && with_poster[0].starts_with("| cornell-wall | vct/unguided |"), "{md}");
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

#[test]
fn report_of_a_two_mode_run_has_no_learn() {
    let s = Summary::from_rows(meta(), &two_mode_rows()).unwrap();
    let md = render_report(&s, &ReportLinks::default());
    assert!(md.contains("| cornell-wall | vct/unguided |") && md.contains("| underwater | vct |"), "{md}");
    assert!(md.contains("### underwater: vct/unguided"), "{md}");
    assert!(!md.contains("learn"), "no learn row, pair or description\n{md}");
    assert!(!md.contains("NaN"));
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12 * b.abs().max(1.0)
}

/// Unguided 40 ms/frame, final MSE 0.04; vct 50 ms/frame (5 of it the build), 0.025; learn
/// 40 ms/frame (2 of it its update), 0.02: half unguided's error at equal time. Seeds 1, 2.
fn three_mode_rows() -> Vec<FrameRow> {
    let mut rows = Vec::new();
    for seed in [1, 2] {
        for (mode, ms, last, guide) in
            [(Mode::Unguided, 40.0, 0.04, 0.0), (Mode::Vct, 50.0, 0.025, 5.0), (Mode::Learn, 40.0, 0.02, 2.0)]
        {
            rows.push(row(mode, seed, 1, ms, 1.0, guide));
            rows.push(row(mode, seed, 2, ms, last, guide));
        }
    }
    rows
}

#[test]
fn three_modes_hand_computed() {
    let s = Summary::from_rows(meta(), &three_mode_rows()).unwrap();
    let sc = &s.scenes[0];
    let modes: Vec<Mode> = sc.modes().map(|m| m.mode).collect();
    assert_eq!(modes, Mode::ALL, "three mode summaries");
    let l = sc.learn.as_ref().unwrap();
    assert!(close(l.fps_gpu.mean, 25.0) && close(l.final_mse.mean, 0.02));
    assert_eq!(l.guide_ms_total.mean, 4.0);
    let pairs: Vec<Pair> = sc.comparisons.iter().map(|c| c.pair).collect();
    assert_eq!(pairs, Pair::ALL, "three pairs");
    assert_eq!(Pair::ALL.map(Pair::label), ["learn/unguided", "learn/vct", "vct/unguided"]);
    // Efficiency (err_den t_den) / (err_num t_num), error ratio err_num / err_den:
    // learn/unguided (0.04 * 80) / (0.02 * 80) = 2; learn/vct (0.025 * 100) / (0.02 * 80) =
    // 1.5625; vct/unguided (0.04 * 80) / (0.025 * 100) = 1.28.
    for (pair, eff, err) in
        [(Pair::LEARN_UNGUIDED, 2.0, 0.5), (Pair::LEARN_VCT, 1.5625, 0.8), (Pair::VCT_UNGUIDED, 1.28, 0.625)]
    {
        let c = sc.comparison(pair).unwrap();
        assert!(close(c.efficiency_ratio_gpu.unwrap(), eff), "{pair}: {:?}", c.efficiency_ratio_gpu);
        assert!(close(c.efficiency_ratio_wall.unwrap(), eff), "{pair}: wall time is twice GPU time");
        assert!(close(c.mse_ratio.unwrap(), err), "{pair}");
        // Every seed gives the same ratio, so the interval is that point.
        let ci = c.efficiency_ratio_gpu_ci.unwrap();
        assert!(close(ci.lo, eff) && close(ci.hi, eff) && ci.n == 2, "{pair}: {ci:?}");
        // relMSE and sRGB MSE are fixed multiples of MSE: the same ratios; no FLIP in these rows.
        let metrics: Vec<_> = c.by_metric.iter().map(|m| m.metric).collect();
        assert_eq!(metrics, [eval::ErrorMetric::Mse, eval::ErrorMetric::RelMse, eval::ErrorMetric::MseSrgb]);
        for m in &c.by_metric {
            assert!(close(m.efficiency_ratio_gpu.unwrap(), eff) && close(m.error_ratio.unwrap(), err));
        }
        let mse = c.metric(eval::ErrorMetric::Mse).unwrap();
        assert_eq!(mse.final_num.mean, sc.mode(pair.num).unwrap().final_mse.mean, "{pair}");
        assert_eq!(mse.final_den.mean, sc.mode(pair.den).unwrap().final_mse.mean, "{pair}");
    }
    let lv = sc.metric(Pair::LEARN_VCT, eval::ErrorMetric::RelMse).unwrap();
    assert!(close(lv.final_num.mean, 0.2) && close(lv.final_den.mean, 0.25), "num is learn, den is vct");
}

#[test]
fn three_modes_floor_corrected() {
    // Floor 0.01 off every MSE: learn/unguided (0.03 * 80) / (0.01 * 80) = 3, MSE ratio 1/3;
    // learn/vct (0.015 * 100) / (0.01 * 80) = 1.875; vct/unguided (0.03 * 80) / (0.015 * 100) = 1.6.
    let mut m = meta();
    let floor = eval::reference::NoiseFloor { mse: 0.01, relmse: 0.1, mse_srgb: 0.005 };
    m.reference_floor.insert("box".into(), floor);
    let s = Summary::from_rows(m, &three_mode_rows()).unwrap();
    let sc = &s.scenes[0];
    for (pair, eff, err) in [
        (Pair::LEARN_UNGUIDED, 3.0, 1.0 / 3.0),
        (Pair::LEARN_VCT, 1.875, 2.0 / 3.0),
        (Pair::VCT_UNGUIDED, 1.6, 0.5),
    ] {
        let c = sc.comparison(pair).unwrap();
        assert!(close(c.efficiency_ratio_gpu_corrected.unwrap(), eff), "{pair}");
        assert!(close(c.mse_ratio_corrected.unwrap(), err), "{pair}");
        let ci = c.efficiency_ratio_gpu_corrected_ci.unwrap();
        assert!(close(ci.lo, eff) && close(ci.hi, eff), "{pair}: {ci:?}");
        // relMSE's floor is 10 x 0.01 and relMSE is 10 x MSE: the same corrected ratios.
        let rel = c.metric(eval::ErrorMetric::RelMse).unwrap();
        assert!(close(rel.efficiency_ratio_gpu_corrected.unwrap(), eff), "{pair}");
    }
}

#[test]
fn legacy_guided_label_reads_as_vct() {
    // A scene folder of a run from before the learning guide: `guided.csv`, mode `guided`.
    let dir = test_dir("legacy-guided");
    let rows: Vec<FrameRow> = three_mode_rows().into_iter().filter(|r| r.mode != Mode::Learn).collect();
    let (unguided, vct): (Vec<FrameRow>, Vec<FrameRow>) =
        rows.into_iter().partition(|r| r.mode == Mode::Unguided);
    write_rows(&dir.join("unguided.csv"), &unguided).unwrap();
    write_rows(&dir.join("guided.csv"), &vct).unwrap();
    let text = std::fs::read_to_string(dir.join("guided.csv")).unwrap().replace(",vct,", ",guided,");
    assert!(text.lines().nth(1).unwrap().starts_with("box,guided,"), "{text}");
    std::fs::write(dir.join("guided.csv"), text).unwrap();
    assert_eq!(Mode::Vct.find_csv(&dir), Some(dir.join("guided.csv")));
    assert_eq!(Mode::Unguided.find_csv(&dir), Some(dir.join("unguided.csv")));
    assert_eq!(Mode::Learn.find_csv(&dir), None);
    let mut back = Vec::new();
    for mode in Mode::ALL {
        if let Some(csv) = mode.find_csv(&dir) {
            back.extend(read_rows(&csv).unwrap());
        }
    }
    let want: Vec<FrameRow> = unguided.iter().chain(&vct).cloned().collect();
    assert_eq!(back, want, "guided rows read back as vct");
    let s = Summary::from_rows(meta(), &back).unwrap();
    let pairs: Vec<Pair> = s.scenes[0].comparisons.iter().map(|c| c.pair).collect();
    assert_eq!(pairs, [Pair::VCT_UNGUIDED]);
    assert!(close(s.scenes[0].comparison(Pair::VCT_UNGUIDED).unwrap().efficiency_ratio_gpu.unwrap(), 1.28));
    // A new file beside the old one wins.
    write_rows(&dir.join("vct.csv"), &vct).unwrap();
    assert_eq!(Mode::Vct.find_csv(&dir), Some(dir.join("vct.csv")));
    assert!(std::fs::read_to_string(dir.join("vct.csv")).unwrap().contains("\nbox,vct,1,1,"));
}

/// The committed run (`results/`, made before the learning guide: `guided.csv` and a
/// `guided` summary field, unless it has been rerun since) reads, and summarises with a
/// vct/unguided comparison, as `cargo xtask report` needs.
#[test]
fn committed_results_still_read() {
    let results = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../results");
    let old = Summary::read_json(&results.join("summary.json")).unwrap();
    assert!(!old.scenes.is_empty());
    let mut rows = Vec::new();
    for s in &old.scenes {
        assert!(s.unguided.is_some() && s.vct.is_some(), "{}: `guided` reads as vct", s.scene);
        for mode in [Mode::Unguided, Mode::Vct] {
            let csv = mode.find_csv(&results.join(&s.scene)).unwrap_or_else(|| panic!("{} {mode}", s.scene));
            rows.extend(read_rows(&csv).unwrap());
        }
    }
    // Its references' metadata says `guided` for the one rendered with the VCT guide.
    for s in &old.scenes {
        let exr = results.join("reference").join(format!("{}-1024x1024.exr", s.scene));
        let mode = eval::reference::read_meta(&exr).unwrap().mode;
        assert!(mode == Mode::Unguided || mode == Mode::Vct, "{}: {mode}", s.scene);
    }
    let s = Summary::from_rows(old.meta, &rows).unwrap();
    // The same numbers as the committed summary: in the scene itself (two-mode format) or in
    // its vct/unguided comparison (a rerun since).
    let text = std::fs::read_to_string(results.join("summary.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    for (sc, committed) in s.scenes.iter().zip(json["scenes"].as_array().unwrap()) {
        let c = sc.comparison(Pair::VCT_UNGUIDED).unwrap();
        let theirs = match committed["comparisons"].as_array() {
            Some(cs) => {
                cs.iter().find(|c| c["pair"]["num"] == "vct" && c["pair"]["den"] == "unguided").unwrap()
            }
            None => committed,
        };
        assert!(c.efficiency_ratio_gpu.is_some_and(|r| r.is_finite() && r > 0.0), "{}", sc.scene);
        assert_eq!(theirs["efficiency_ratio_gpu"].as_f64(), c.efficiency_ratio_gpu, "{}", sc.scene);
        assert_eq!(theirs["mse_ratio"].as_f64(), c.mse_ratio, "{}", sc.scene);
        let corrected = theirs["efficiency_ratio_gpu_corrected"].as_f64();
        assert_eq!(corrected, c.efficiency_ratio_gpu_corrected, "{}", sc.scene);
        assert_eq!(c.by_metric.len(), theirs["by_metric"].as_array().unwrap().len(), "{}", sc.scene);
    }
    assert!(render_report(&s, &ReportLinks::default()).contains("| vct/unguided |"));
}
