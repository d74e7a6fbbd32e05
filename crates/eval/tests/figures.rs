//! Plots and error maps render to PNGs of the expected size that are not blank.
mod common;

use common::*;
use eval::RgbImage;
use eval::errormap::{ErrorRange, NON_FINITE_COLOR, VIRIDIS, error_map_file_name, write_error_map};
use eval::plots::{ErrorColumn, PlotSize, mode_color, plot_error_vs_frame, plot_scene};
use plotters::style::RGBColor;
use std::collections::{BTreeMap, HashSet};
use std::path::Path;

struct Png {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
    text: BTreeMap<String, String>,
}

fn decode(path: &Path) -> Png {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let frame = reader.next_frame(&mut buf).unwrap();
    assert_eq!(frame.color_type, png::ColorType::Rgb);
    buf.truncate(frame.buffer_size());
    let info = reader.info();
    let text = info.uncompressed_latin1_text.iter().map(|t| (t.keyword.clone(), t.text.clone())).collect();
    Png { width: frame.width, height: frame.height, rgb: buf, text }
}

fn colours(p: &Png) -> HashSet<[u8; 3]> {
    p.rgb.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}

#[test]
fn scene_plots_render_at_the_requested_size() {
    let dir = test_dir("plots");
    let rows = synthetic_rows();
    let size = PlotSize { width: 800, height: 500 };
    let plots = plot_scene(&dir, &rows, "cornell-wall", Some(2e-3), size).unwrap();
    for path in [&plots.mse_vs_frame, &plots.fps_vs_frame, &plots.mse_vs_time] {
        let png = decode(path);
        assert_eq!((png.width, png.height), (800, 500), "{}", path.display());
        let c = colours(&png);
        // Anti-aliased text, three mode colours, bands, grid: far more than a handful of colours.
        assert!(c.len() > 50, "{}: only {} colours", path.display(), c.len());
        // Every mode's line colour appears: unguided blue, vct orange, learn green.
        for mode in eval::Mode::ALL {
            let RGBColor(r, g, b) = mode_color(mode);
            assert!(c.contains(&[r, g, b]), "{}: no {mode} line", path.display());
        }
    }
    assert_eq!(mode_color(eval::Mode::Learn), RGBColor(44, 160, 44));
    // A two-mode run (before the learning guide) draws no learn line.
    let two = dir.join("two");
    std::fs::create_dir_all(&two).unwrap();
    let p = plot_scene(&two, &two_mode_rows(), "cornell-wall", Some(2e-3), size).unwrap();
    for path in [&p.mse_vs_frame, &p.mse_vs_time] {
        let c = colours(&decode(path));
        assert!(c.contains(&[255, 127, 14]) && !c.contains(&[44, 160, 44]), "{}", path.display());
    }
    // The default size and another column work too, and nothing temporary is left.
    let p = dir.join("underwater-relmse.png");
    plot_error_vs_frame(&p, &rows, "underwater", ErrorColumn::RelMse, None, PlotSize::default()).unwrap();
    assert_eq!((decode(&p).width, decode(&p).height), (960, 640));
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn plots_of_a_single_seed_and_frame_and_missing_scene() {
    let dir = test_dir("plots-edge");
    let rows: Vec<_> = synthetic_rows().into_iter().filter(|r| r.seed == 1 && r.frame == 1).collect();
    plot_scene(&dir, &rows, "underwater", None, PlotSize { width: 400, height: 300 }).unwrap();
    let e = plot_scene(&dir, &rows, "no-such-scene", None, PlotSize::default()).unwrap_err();
    assert!(e.to_string().contains("no-such-scene"), "{e}");
}

#[test]
fn error_map_colours_range_and_colour_bar() {
    let dir = test_dir("errormap");
    let (w, h) = (256u32, 64u32);
    // Reference 0.5 everywhere; the error grows left to right over four decades; one NaN pixel.
    let r = RgbImage::new(w, h, vec![[0.5; 3]; (w * h) as usize]);
    let mut data = Vec::new();
    for _y in 0..h {
        for x in 0..w {
            let rel = 10f32.powf(-4.0 + 4.0 * x as f32 / (w - 1) as f32); // relative squared error wanted
            let d = (rel * 0.26).sqrt();
            data.push([0.5 + d; 3]);
        }
    }
    data[(10 * w + 20) as usize] = [f32::NAN, 0.5, 0.5];
    let x = RgbImage::new(w, h, data);
    let path = dir.join(error_map_file_name("cornell-wall-guided", -4.0, 0.0));
    let info = write_error_map(&path, &x, &r, ErrorRange::Log10 { min: -4.0, max: 0.0 }).unwrap();
    assert!(path.to_string_lossy().ends_with("cornell-wall-guided-relse-1e-4-to-1e0.png"));
    assert_eq!(info.non_finite, 1);
    let png = decode(&path);
    assert_eq!((png.width, png.height), (info.png_width, info.png_height));
    assert_eq!(png.width, w);
    assert!(png.height > h, "colour bar under the image");
    assert_eq!(png.text["voxguide.log10_min"], "-4");
    assert_eq!(png.text["voxguide.log10_max"], "0");
    assert_eq!(png.text["voxguide.non_finite"], "1");
    let px = |x: u32, y: u32| {
        let i = ((y * w + x) * 3) as usize;
        [png.rgb[i], png.rgb[i + 1], png.rgb[i + 2]]
    };
    let near = |a: [u8; 3], b: [u8; 3]| a.iter().zip(&b).all(|(a, b)| a.abs_diff(*b) <= 3);
    assert!(near(px(0, 30), VIRIDIS[0]), "{:?}", px(0, 30));
    assert!(near(px(w - 1, 30), VIRIDIS[10]), "{:?}", px(w - 1, 30));
    assert!(near(px(w / 2, 30), VIRIDIS[5]), "{:?}", px(w / 2, 30));
    assert_eq!(px(20, 10), NON_FINITE_COLOR);
    assert!(colours(&png).len() > 100);

    // Auto range, and a map too small for a colour bar.
    let small_r = RgbImage::new(8, 8, vec![[1.0; 3]; 64]);
    let small_x = RgbImage::new(8, 8, (0..64).map(|i| [1.0 + i as f32 * 0.01; 3]).collect());
    let p = dir.join("small.png");
    let info = write_error_map(&p, &small_x, &small_r, ErrorRange::Auto).unwrap();
    assert_eq!((info.png_width, info.png_height), (8, 8));
    assert!(info.log10_min < info.log10_max);
    assert!(colours(&decode(&p)).len() > 8);
    // Sizes must agree.
    let e = write_error_map(&p, &x, &small_r, ErrorRange::Auto).unwrap_err();
    assert!(e.to_string().contains("256x64"), "{e}");
}
