//! FLIP, the frames it is computed on, the confidence intervals of the ratios, and the per-metric
//! comparison in the summary and the report.
mod common;

use common::*;
use eval::csv::{FRAME_COLUMNS_BEFORE_FLIP, read_rows, write_rows};
use eval::interval::{Interval, log_t_interval, t_quantile};
use eval::report::{ReportLinks, render_report};
use eval::summary::{Comparison, Pair, SceneSummary};
use eval::{ErrorMetric, FrameRow, Mode, RgbImage, Summary};

/// A smooth colourful test image with an edge, values in [0, 1.5] (some clamp).
fn picture(w: u32, h: u32) -> RgbImage {
    let data = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32 / w as f32, (i / w) as f32 / h as f32);
            let edge = if x > 0.6 { 0.8 } else { 0.1 };
            [1.5 * x * y, edge, 0.5 + 0.4 * (6.0 * y).sin()]
        })
        .collect();
    RgbImage::new(w, h, data)
}

/// `img` with deterministic per-channel noise of amplitude `a`.
fn noisy(img: &RgbImage, a: f32, seed: u64) -> RgbImage {
    let data = img
        .data
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let n = |c: u64| a * noise(seed, i as u64, c) as f32;
            [p[0] + n(0), p[1] + n(1), p[2] + n(2)]
        })
        .collect();
    RgbImage::new(img.width, img.height, data)
}

#[test]
fn flip_is_zero_for_identical_images_and_grows_with_noise() {
    let r = picture(96, 64);
    assert_eq!(eval::flip(&r, &r).unwrap(), 0.0);
    let f: Vec<f64> = [0.02, 0.08, 0.3].iter().map(|&a| eval::flip(&noisy(&r, a, 7), &r).unwrap()).collect();
    assert!(0.0 < f[0] && f[0] < f[1] && f[1] < f[2] && f[2] < 1.0, "{f:?}");
    // compare_images computes it; compare (no dimensions) and compare_images_with(false) do not.
    let x = noisy(&r, 0.08, 7);
    let m = eval::compare_images(&x, &r).unwrap();
    assert_eq!(m.flip, Some(f[1]));
    assert_eq!(eval::compare_images_with(&x, &r, false).unwrap().flip, None);
    assert_eq!(eval::compare(&x.data, &r.data).unwrap().flip, None);
    assert_eq!(eval::compare_images_with(&x, &r, false).unwrap().mse, m.mse);
    // Sizes must match.
    assert!(eval::flip(&picture(4, 4), &picture(4, 5)).is_err());
}

#[test]
fn flip_sees_the_tone_mapped_image() {
    // Differences above 1 vanish in the clamp, as in the PNG preview; a NaN shows black.
    let r = RgbImage::new(16, 16, vec![[1.0; 3]; 256]);
    let bright = RgbImage::new(16, 16, vec![[5.0; 3]; 256]);
    assert_eq!(eval::flip(&bright, &r).unwrap(), 0.0);
    let mut nan = r.clone();
    nan.data[40] = [f32::NAN; 3];
    assert!(eval::flip(&nan, &r).unwrap() > 0.0);
}

/// How long one 1024 x 1024 FLIP takes (the cost that decides [`eval::flip_frame`]):
/// `cargo test -p eval --test metrics -- --ignored --nocapture flip_timing`.
#[test]
#[ignore = "timing, about a second"]
fn flip_timing_1024() {
    let r = picture(1024, 1024);
    let x = noisy(&r, 0.1, 3);
    let _ = eval::flip(&x, &r).unwrap();
    let runs = 3;
    let t = std::time::Instant::now();
    for _ in 0..runs {
        std::hint::black_box(eval::flip(&x, &r).unwrap());
    }
    let per = t.elapsed().as_secs_f64() / f64::from(runs);
    let m = std::time::Instant::now();
    std::hint::black_box(eval::compare(&x.data, &r.data).unwrap());
    println!("FLIP 1024x1024: {per:.3} s per pair; the other metrics: {:.3} s", m.elapsed().as_secs_f64());
}

#[test]
fn flip_frames_are_powers_of_two_and_the_last() {
    let frames: Vec<u32> = (1..=30).filter(|&f| eval::flip_frame(f, 30)).collect();
    assert_eq!(frames, [1, 2, 4, 8, 16, 30]);
    assert!(eval::flip_frame(32, 32) && eval::flip_frame(3, 3) && !eval::flip_frame(3, 5));
}

#[test]
fn log_t_interval_hand_computed() {
    // ln q = ln 2 - d, ln 2, ln 2 + d with d = ln 1.5: mean ln 2, sample sd d, so the interval
    // is 2 * 1.5^(±t/√3) with t = t(0.975, 2) = 4.302653 -> [0.730458, 5.476019].
    assert!((t_quantile(2) - 4.302_652_729_9).abs() < 1e-8);
    let ci = log_t_interval(&[4.0 / 3.0, 2.0, 3.0]).unwrap();
    assert_eq!(ci.n, 3);
    assert!((ci.lo - 0.730_457_677_855).abs() < 1e-9, "{ci:?}");
    assert!((ci.hi - 5.476_018_832_117).abs() < 1e-9, "{ci:?}");
    let half = 4.302_652_729_9 * 1.5f64.ln() / 3f64.sqrt();
    assert!((ci.hi / 2.0 - half.exp()).abs() < 1e-8 && (2.0 / ci.lo - half.exp()).abs() < 1e-8);
    assert!(ci.contains(2.0) && ci.contains(4.0 / 3.0) && ci.contains(3.0));
    assert_eq!(log_t_interval(&[2.0]), None, "one seed: no interval");
}

/// Three seeds, 2 frames, equal times: unguided MSE 0.06, vct 0.045 / 0.03 / 0.02 at the
/// last frame, so the per-seed efficiency ratios are 4/3, 2, 3 (the hand-computed set above).
fn three_seed_rows(seeds: &[u64]) -> Vec<FrameRow> {
    let vct = |seed: u64| [0.045, 0.03, 0.02][seed as usize - 1];
    seed_rows(seeds, &[(Mode::Unguided, &|_| 0.06), (Mode::Vct, &vct)])
}

/// Rows of 2 frames at 10 ms each of every `(mode, final MSE of a seed)` and seed; MSE 1 at
/// frame 1, relMSE 2 x and sRGB MSE 0.5 x MSE, FLIP (final frame only) its square root.
fn seed_rows(seeds: &[u64], modes: &[(Mode, &dyn Fn(u64) -> f64)]) -> Vec<FrameRow> {
    let mut rows = Vec::new();
    for &seed in seeds {
        for &(mode, last) in modes {
            let last = last(seed);
            for frame in 1..=2u32 {
                let mse = if frame == 2 { last } else { 1.0 };
                rows.push(FrameRow {
                    scene: "box".into(),
                    mode,
                    seed,
                    frame,
                    spp: frame,
                    gpu_ms: 10.0,
                    wall_ms: 20.0,
                    cum_gpu_ms: 10.0 * f64::from(frame),
                    cum_wall_ms: 20.0 * f64::from(frame),
                    mse,
                    relmse: 2.0 * mse,
                    mse_srgb: 0.5 * mse,
                    guide_ms: 0.0,
                    nonfinite: 0,
                    flip: (frame == 2).then(|| mse.sqrt()),
                });
            }
        }
    }
    rows
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9 * b.abs().max(1.0)
}

fn same(a: Option<Interval>, lo: f64, hi: f64) -> bool {
    a.is_some_and(|a| close(a.lo, lo) && close(a.hi, hi))
}

/// The vct/unguided comparison, the only one of a two-mode run.
fn vu(sc: &SceneSummary) -> &Comparison {
    sc.comparison(Pair::VCT_UNGUIDED).expect("vct/unguided")
}

#[test]
fn summary_intervals_from_per_seed_ratios() {
    let s = Summary::from_rows(meta(), &three_seed_rows(&[1, 2, 3])).unwrap();
    let sc = vu(&s.scenes[0]);
    let (lo, hi) = (0.730_457_677_855_277_7, 5.476_018_832_117_065);
    assert!(same(sc.efficiency_ratio_gpu_ci, lo, hi), "{:?}", sc.efficiency_ratio_gpu_ci);
    assert!(same(sc.efficiency_ratio_wall_ci, lo, hi));
    assert!(same(sc.mse_ratio_ci, 1.0 / hi, 1.0 / lo), "the MSE ratio is the inverse here");
    // The headline (ratio of the means, 0.06 / mean(0.045, 0.03, 0.02)) lies in its interval.
    let headline = sc.efficiency_ratio_gpu.unwrap();
    assert!(close(headline, 0.06 / (0.095 / 3.0)));
    assert!(sc.efficiency_ratio_gpu_ci.unwrap().contains(headline));
    assert!(sc.mse_ratio_ci.unwrap().contains(sc.mse_ratio.unwrap()));
    // Every metric: the same per-seed ratios for the scaled MSEs, FLIP its own.
    let keys: Vec<ErrorMetric> = sc.by_metric.iter().map(|m| m.metric).collect();
    assert_eq!(keys, ErrorMetric::ALL);
    for m in &sc.by_metric[..3] {
        assert!(same(m.efficiency_ratio_gpu_ci, lo, hi), "{:?}", m.metric);
        assert!(m.efficiency_ratio_gpu_ci.unwrap().contains(m.efficiency_ratio_gpu.unwrap()));
        assert_eq!(m.per_seed.len(), 3);
    }
    let mse = sc.metric(ErrorMetric::Mse).unwrap();
    assert_eq!(mse.efficiency_ratio_gpu, sc.efficiency_ratio_gpu, "the MSE entry is the headline");
    let flip = sc.metric(ErrorMetric::Flip).unwrap();
    let q: Vec<f64> = [0.045f64, 0.03, 0.02].iter().map(|g| 0.06f64.sqrt() / g.sqrt()).collect();
    let want = log_t_interval(&q).unwrap();
    assert!(same(flip.efficiency_ratio_gpu_ci, want.lo, want.hi));
    let vct_flip = [0.045f64, 0.03, 0.02].iter().map(|g| g.sqrt()).sum::<f64>() / 3.0;
    assert!(close(s.scenes[0].vct.as_ref().unwrap().final_flip.unwrap().mean, vct_flip));
    assert!(flip.efficiency_ratio_gpu_corrected.is_none(), "FLIP has no additive floor");
}

#[test]
fn one_seed_has_no_interval_never_nan() {
    let s = Summary::from_rows(meta(), &three_seed_rows(&[2])).unwrap();
    let sc = vu(&s.scenes[0]);
    assert!(close(sc.efficiency_ratio_gpu.unwrap(), 2.0));
    assert!(sc.efficiency_ratio_gpu_ci.is_none() && sc.mse_ratio_ci.is_none());
    assert!(sc.by_metric.iter().all(|m| m.efficiency_ratio_gpu_ci.is_none() && m.error_ratio_ci.is_none()));
    let json = s.to_json();
    assert!(json.contains("\"efficiency_ratio_gpu_ci\": null"), "{json}");
    assert!(!json.contains("NaN"));
    let back: Summary = serde_json::from_str(&json).unwrap();
    assert_eq!(back, s);
    let md = render_report(&s, &ReportLinks::default());
    assert!(md.contains("2.000 [–]"), "{md}");
    assert!(!md.contains("NaN"), "{md}");
}

#[test]
fn floor_corrected_intervals() {
    // Floor 0.01 under every metric: corrected per-seed efficiency ratios 0.05 / (0.035, 0.02,
    // 0.01) = 10/7, 2.5, 5.
    let mut m = meta();
    m.reference_floor
        .insert("box".into(), eval::reference::NoiseFloor { mse: 0.01, relmse: 0.02, mse_srgb: 0.005 });
    let s = Summary::from_rows(m, &three_seed_rows(&[1, 2, 3])).unwrap();
    let sc = vu(&s.scenes[0]);
    let want = log_t_interval(&[10.0 / 7.0, 2.5, 5.0]).unwrap();
    assert!(
        same(sc.efficiency_ratio_gpu_corrected_ci, want.lo, want.hi),
        "{:?}",
        sc.efficiency_ratio_gpu_corrected_ci
    );
    assert!(same(sc.mse_ratio_corrected_ci, 1.0 / want.hi, 1.0 / want.lo));
    for metric in [ErrorMetric::RelMse, ErrorMetric::MseSrgb] {
        let c = sc.metric(metric).unwrap();
        assert!(same(c.efficiency_ratio_gpu_corrected_ci, want.lo, want.hi), "{metric:?}");
    }
}

#[test]
fn report_names_the_metric_and_gives_intervals() {
    let s = Summary::from_rows(meta(), &synthetic_rows()).unwrap();
    let md = render_report(&s, &ReportLinks::default());
    assert!(md.contains("## Efficiency by error metric") && md.contains("## Headline"), "{md}");
    let header = "| Metric | Final error, unguided | Final error, vct \
                  | Efficiency ratio vct/unguided (GPU time) [95 % CI] | Error ratio vct/unguided [95 % CI] |";
    assert!(md.contains(header), "{md}");
    let header = "| Metric | Final error, vct | Final error, learn \
                  | Efficiency ratio learn/vct (GPU time) [95 % CI] | Error ratio learn/vct [95 % CI] |";
    assert!(md.contains(header), "{md}");
    assert!(md.contains("Student-t interval on the log"), "the method is stated");
    let uw = s.scene("underwater").unwrap();
    for c in &uw.comparisons {
        let headline =
            md.lines().find(|l| l.starts_with(&format!("- **underwater**, {}: ", c.pair))).unwrap();
        for m in &c.by_metric {
            let cell = eval::report::ratio_ci(m.efficiency_ratio_gpu, m.efficiency_ratio_gpu_ci);
            assert!(m.efficiency_ratio_gpu_ci.is_some(), "{:?}", m.metric);
            assert!(headline.contains(&format!("{cell} with {}", m.metric.label())), "{cell}\n{headline}");
            assert!(md.contains(&format!("| {} |", m.metric.label())), "{md}");
        }
    }
    assert!(md.contains("FLIP (sRGB)") && !md.contains("NaN"));
}

#[test]
fn csv_without_flip_column_still_reads() {
    let dir = test_dir("csv-before-flip");
    let path = dir.join("old.csv");
    let mut text = FRAME_COLUMNS_BEFORE_FLIP.join(",");
    text.push_str("\nbox,guided,1,1,1,10,20,10,20,0.5,1.5,0.25,0.8,0");
    text.push_str("\nbox,guided,1,2,2,10,20,20,40,0.25,0.75,0.125,0,3\n");
    // (From before the learning guide too: `guided` is vct.)
    std::fs::write(&path, text).unwrap();
    let rows = read_rows(&path).unwrap();
    assert_eq!(rows.len(), 2);
    assert!(rows.iter().all(|r| r.mode == Mode::Vct));
    assert!(rows.iter().all(|r| r.flip.is_none()));
    assert_eq!((rows[1].mse, rows[1].nonfinite), (0.25, 3));
    // Summaries of such rows have no FLIP entry and no final FLIP, and plots no FLIP plot.
    let mut both = rows.clone();
    both.extend(rows.iter().map(|r| FrameRow { mode: Mode::Unguided, ..r.clone() }));
    let s = Summary::from_rows(meta(), &both).unwrap();
    assert!(s.scenes[0].metric(Pair::VCT_UNGUIDED, ErrorMetric::Flip).is_none());
    assert!(s.scenes[0].vct.as_ref().unwrap().final_flip.is_none());
    assert_eq!(vu(&s.scenes[0]).by_metric.len(), 3);
    let p =
        eval::plots::plot_scene(&dir, &both, "box", None, eval::plots::PlotSize { width: 400, height: 300 })
            .unwrap();
    assert!(p.flip_vs_time.is_none());
    // Written again, the file has the flip column, empty.
    write_rows(&path, &rows).unwrap();
    let back = std::fs::read_to_string(&path).unwrap();
    assert!(back.lines().next().unwrap().ends_with(",nonfinite,flip"));
    assert!(back.lines().nth(1).unwrap().ends_with(",0,"), "{back}");
    assert_eq!(read_rows(&path).unwrap(), rows);
}

#[test]
fn flip_on_a_subset_of_frames_in_summary_and_plots() {
    let rows = synthetic_rows();
    assert!(rows.iter().any(|r| r.flip.is_none()) && rows.iter().any(|r| r.flip.is_some()));
    let s = Summary::from_rows(meta(), &rows).unwrap();
    let cw = s.scene("cornell-wall").unwrap();
    for pair in Pair::ALL {
        let f = cw.metric(pair, ErrorMetric::Flip).unwrap();
        assert!(f.per_seed.iter().all(|p| p.frame == FRAMES), "FLIP compared at the final frame");
        assert!(f.final_num.mean.is_finite() && f.efficiency_ratio_gpu.unwrap().is_finite());
        assert_eq!(cw.mode(pair.num).unwrap().final_flip.unwrap().mean, f.final_num.mean);
        assert_eq!(cw.mode(pair.den).unwrap().final_flip.unwrap().mean, f.final_den.mean);
    }
    let dir = test_dir("plots-flip");
    let p =
        eval::plots::plot_scene(&dir, &rows, "cornell-wall", None, eval::plots::PlotSize::default()).unwrap();
    assert!(p.flip_vs_time.as_ref().is_some_and(|p| p.exists()));
}

#[test]
fn summary_json_from_before_the_intervals_still_reads() {
    // `xtask report` reuses an earlier run's summary.json. One from a two-mode run says
    // `guided`, has its vct/unguided ratios in the scene itself (the oldest without intervals
    // or `by_metric`) and no `comparisons`, `learn` or `final_flip`: it must read.
    let s = Summary::from_rows(meta(), &two_mode_rows()).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&s.to_json()).unwrap();
    for scene in v["scenes"].as_array_mut().unwrap() {
        let o = scene.as_object_mut().unwrap();
        let vct = o.remove("vct").unwrap();
        o.insert("guided".into(), vct);
        o.remove("comparisons");
        o.remove("learn");
        o.insert("efficiency_ratio_gpu".into(), 1.5.into());
        o.insert("efficiency_ratio_gpu_per_seed".into(), serde_json::Value::Null);
        for mode in ["unguided", "guided"] {
            o[mode].as_object_mut().unwrap().remove("final_flip");
        }
    }
    let old: Summary = serde_json::from_value(v).unwrap();
    let sc = &old.scenes[0];
    assert!(sc.comparisons.is_empty() && sc.learn.is_none());
    let vct = sc.vct.as_ref().expect("`guided` reads as vct");
    assert_eq!(vct.final_mse, s.scenes[0].vct.as_ref().unwrap().final_mse);
    assert_eq!(old.meta, s.meta, "the run metadata is what `xtask report` takes from it");
    assert!(!render_report(&old, &ReportLinks::default()).contains("## Efficiency by error metric"));
}

/// Learn against unguided and vct over three seeds, every mode at 10 ms per frame (equal
/// times), final MSE: unguided 0.04, vct 0.025, learn 0.02 / 0.04 / 0.01 (seeds 1, 2, 3).
#[test]
fn three_mode_intervals_pair_seeds() {
    let learn = |seed: u64| [0.02, 0.04, 0.01][seed as usize - 1];
    let modes: [(Mode, &dyn Fn(u64) -> f64); 3] =
        [(Mode::Unguided, &|_| 0.04), (Mode::Vct, &|_| 0.025), (Mode::Learn, &learn)];
    let s = Summary::from_rows(meta(), &seed_rows(&[1, 2, 3], &modes)).unwrap();
    let sc = &s.scenes[0];
    // learn/unguided per seed: 2, 1, 4; learn/vct: 1.25, 0.625, 2.5. Both have log spread ln 2,
    // so the intervals are geometric mean x exp(± t(0.975, 2) ln 2 / sqrt 3).
    let half = (4.302_652_729_9 * 2f64.ln() / 3f64.sqrt()).exp();
    for (pair, per_seed, centre) in
        [(Pair::LEARN_UNGUIDED, [2.0, 1.0, 4.0], 2.0), (Pair::LEARN_VCT, [1.25, 0.625, 2.5], 1.25)]
    {
        let c = sc.comparison(pair).unwrap();
        let mse = c.metric(ErrorMetric::Mse).unwrap();
        let got: Vec<f64> = mse.per_seed.iter().map(|p| p.efficiency_ratio_gpu).collect();
        assert!(got.iter().zip(per_seed).all(|(g, w)| close(*g, w)), "{pair}: {got:?}");
        assert!(
            same(c.efficiency_ratio_gpu_ci, centre / half, centre * half),
            "{pair}: {:?}",
            c.efficiency_ratio_gpu_ci
        );
        assert!(same(c.mse_ratio_ci, 1.0 / (centre * half), half / centre), "{pair}");
        // The headline is the ratio of the means: learn's mean MSE is 0.07 / 3.
        let want = [0.04, 0.025][usize::from(pair == Pair::LEARN_VCT)] / (0.07 / 3.0);
        assert!(close(c.efficiency_ratio_gpu.unwrap(), want), "{pair}");
        // FLIP is the square root of MSE here: per-seed ratios the square roots.
        let flip = c.metric(ErrorMetric::Flip).unwrap();
        let q: Vec<f64> = per_seed.iter().map(|r| r.sqrt()).collect();
        let want = log_t_interval(&q).unwrap();
        assert!(same(flip.efficiency_ratio_gpu_ci, want.lo, want.hi), "{pair}");
    }
    // vct/unguided is 1.6 for every seed: a point interval.
    assert!(same(vu(sc).efficiency_ratio_gpu_ci, 1.6, 1.6));
    // A seed learn did not run is left out of its pairs, not of vct/unguided.
    let rows: Vec<FrameRow> = seed_rows(&[1, 2, 3], &modes)
        .into_iter()
        .filter(|r| !(r.mode == Mode::Learn && r.seed == 3))
        .collect();
    let s = Summary::from_rows(meta(), &rows).unwrap();
    let sc = &s.scenes[0];
    let lu = sc.comparison(Pair::LEARN_UNGUIDED).unwrap();
    assert_eq!(lu.efficiency_ratio_gpu_ci.unwrap().n, 2);
    assert_eq!(
        lu.metric(ErrorMetric::Mse).unwrap().per_seed.iter().map(|p| p.seed).collect::<Vec<_>>(),
        [1, 2]
    );
    assert_eq!(vu(sc).efficiency_ratio_gpu_ci.unwrap().n, 3);
}
