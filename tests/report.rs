//! Tests of the figure and report layer (src/report/): well-formed output, line breaking at
//! non-finite values, nice ticks, band and box geometry, decimation, PNG size, escaping, CSV
//! quoting, atomic writes.

use gtrack::report::{
    decimate_min_max, font_count, nice_ticks, quote, tick_labels, Field, DECIMATE_ABOVE,
};
use gtrack::report::{
    svg_to_png, write_atomic, Badge, Cell, Color, Csv, Figure, Grid, HtmlReport, ReportError,
    Style, Table,
};
use proptest::prelude::*;
use resvg::tiny_skia::Pixmap;

// ---------------------------------------------------------------- helpers

fn parse(svg: &str) -> roxmltree::Document<'_> {
    roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("SVG is not well-formed XML: {e}"))
}

fn with_class<'a>(
    doc: &'a roxmltree::Document<'a>,
    tag: &str,
    class: &str,
) -> Vec<roxmltree::Node<'a, 'a>> {
    doc.descendants()
        .filter(|n| n.has_tag_name(tag) && n.attribute("class") == Some(class))
        .collect()
}

fn points_of(node: &roxmltree::Node<'_, '_>) -> Vec<(f64, f64)> {
    node.attribute("points")
        .expect("points attribute")
        .split_whitespace()
        .map(|p| {
            let (a, b) = p.split_once(',').expect("x,y");
            (a.parse().expect("x"), b.parse().expect("y"))
        })
        .collect()
}

fn ramp(n: usize) -> Vec<f64> {
    (0..n).map(|i| i as f64).collect()
}

/// (value, pixel position) of the tick labels of one axis: `anchor` "middle" = x axis,
/// "end" = y axis.
fn tick_label_positions(doc: &roxmltree::Document<'_>, anchor: &str) -> Vec<(f64, f64)> {
    let g = doc
        .descendants()
        .find(|n| n.attribute("class") == Some("tick-labels"))
        .expect("tick labels");
    g.children()
        .filter(|n| n.has_tag_name("text") && n.attribute("text-anchor") == Some(anchor))
        .map(|n| {
            let v: f64 = n.text().unwrap().replace('\u{2212}', "-").parse().unwrap();
            let attr = if anchor == "middle" { "x" } else { "y" };
            (v, n.attribute(attr).unwrap().parse().unwrap())
        })
        .collect()
}

fn px_per_unit(ticks: &[(f64, f64)]) -> f64 {
    let (a, b) = (ticks[0], ticks[ticks.len() - 1]);
    ((b.1 - a.1) / (b.0 - a.0)).abs()
}

// ---------------------------------------------------------------- SVG structure

#[test]
fn svg_is_well_formed_and_has_one_element_per_series() {
    let x = ramp(50);
    let y: Vec<f64> = x.iter().map(|v| v.sin()).collect();
    let lo: Vec<f64> = y.iter().map(|v| v - 0.2).collect();
    let hi: Vec<f64> = y.iter().map(|v| v + 0.2).collect();
    let svg = Figure::new("all kinds")
        .x_label("t [s]")
        .y_label("x [m]")
        .band("env", &x, &lo, &hi, Style::auto())
        .line("a", &x, &y, Style::auto())
        .line("b", &x, &hi, Style::auto().dashed())
        .boxes("boxes", &lo, &hi, &lo, &hi, Style::auto())
        .points("p", &[1.0, 20.0, 40.0], &[0.0, 0.5, -0.5], Style::auto())
        .to_svg()
        .unwrap();
    let doc = parse(&svg);
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    assert_eq!(
        doc.root_element().tag_name().namespace(),
        Some("http://www.w3.org/2000/svg")
    );
    assert_eq!(with_class(&doc, "polyline", "line").len(), 2);
    assert_eq!(with_class(&doc, "polygon", "band").len(), 1);
    assert_eq!(with_class(&doc, "path", "boxes").len(), 1);
    let pts = with_class(&doc, "g", "points");
    assert_eq!(pts.len(), 1);
    assert_eq!(
        pts[0]
            .children()
            .filter(|n| n.has_tag_name("circle"))
            .count(),
        3
    );
    // Legend: one text per named series; title and axis labels present.
    let legend = with_class(&doc, "g", "legend");
    assert_eq!(legend.len(), 1);
    assert_eq!(
        legend[0]
            .children()
            .filter(|n| n.has_tag_name("text"))
            .count(),
        5
    );
    assert_eq!(with_class(&doc, "text", "title").len(), 1);
    assert_eq!(with_class(&doc, "text", "x-label").len(), 1);
    assert_eq!(with_class(&doc, "text", "y-label").len(), 1);
    // Auto colours follow the palette, in order of the series without a colour.
    let lines = with_class(&doc, "polyline", "line");
    assert_eq!(
        lines[0].attribute("stroke"),
        Some(Color::palette(1).hex().as_str())
    );
    assert_eq!(
        lines[1].attribute("stroke"),
        Some(Color::palette(2).hex().as_str())
    );
}

#[test]
fn caller_text_is_escaped_in_svg() {
    let nasty = "<script>alert('x') & \"y\"</script>\u{1}";
    let svg = Figure::new(nasty)
        .x_label(nasty)
        .y_label(nasty)
        .line(nasty, &[0.0, 1.0], &[0.0, 1.0], Style::auto())
        .to_svg()
        .unwrap();
    let doc = parse(&svg);
    assert!(!svg.contains("<script"));
    let title = with_class(&doc, "text", "title")[0]
        .text()
        .unwrap()
        .to_owned();
    // The parsed text is the original, with the forbidden control character replaced.
    assert_eq!(title, nasty.replace('\u{1}', "\u{FFFD}"));
}

#[test]
fn non_finite_values_break_a_line() {
    let x = ramp(10);
    let mut y: Vec<f64> = x.iter().map(|v| v * 0.5).collect();
    y[4] = f64::NAN;
    let doc_svg = Figure::new("")
        .line("l", &x, &y, Style::auto())
        .to_svg()
        .unwrap();
    let doc = parse(&doc_svg);
    let lines = with_class(&doc, "polyline", "line");
    assert_eq!(lines.len(), 2);
    assert_eq!(points_of(&lines[0]).len(), 4);
    assert_eq!(points_of(&lines[1]).len(), 5);

    // Infinity, huge values and a NaN in x break too; leading/trailing gaps add no segment.
    let mut y2 = y.clone();
    y2[0] = f64::INFINITY;
    y2[7] = 1e305;
    let mut x2 = x.clone();
    x2[9] = f64::NAN;
    let svg = Figure::new("")
        .line("l", &x2, &y2, Style::auto())
        .to_svg()
        .unwrap();
    let doc = parse(&svg);
    let lines = with_class(&doc, "polyline", "line");
    let lens: Vec<usize> = lines.iter().map(|l| points_of(l).len()).collect();
    assert_eq!(lens, vec![3, 2, 1 + 1]); // [1..4), [5..7), [8] drawn as a dot
                                         // Every coordinate written is a finite number inside the figure.
    for l in &lines {
        for (px, py) in points_of(l) {
            assert!((0.0..=640.0).contains(&px) && (0.0..=440.0).contains(&py));
        }
    }
}

#[test]
fn all_non_finite_series_still_gives_a_figure() {
    let svg = Figure::new("diverged")
        .line("l", &[0.0, 1.0], &[f64::NAN, f64::INFINITY], Style::auto())
        .to_svg()
        .unwrap();
    let doc = parse(&svg);
    assert_eq!(with_class(&doc, "polyline", "line").len(), 0);
    assert!(!tick_label_positions(&doc, "middle").is_empty());
}

#[test]
fn band_polygon_has_two_points_per_sample() {
    for n in [1usize, 2, 7, 100, DECIMATE_ABOVE] {
        let x = ramp(n);
        let lo: Vec<f64> = x.iter().map(|v| (v * 0.1).sin() - 1.0).collect();
        let hi: Vec<f64> = x.iter().map(|v| (v * 0.1).sin() + 1.0).collect();
        let svg = Figure::new("")
            .band("b", &x, &lo, &hi, Style::auto())
            .to_svg()
            .unwrap();
        let doc = parse(&svg);
        let bands = with_class(&doc, "polygon", "band");
        assert_eq!(bands.len(), 1);
        let p = points_of(&bands[0]);
        assert_eq!(p.len(), 2 * n, "n = {n}");
        // Upper edge left to right, then lower edge right to left, same abscissae.
        for i in 0..n {
            assert_eq!(p[i].0, p[2 * n - 1 - i].0);
            assert!(p[i].1 <= p[2 * n - 1 - i].1, "hi is drawn above lo");
        }
    }
    // A NaN in `lo` splits the band into two polygons of 2·len points each.
    let x = ramp(9);
    let mut lo = vec![0.0; 9];
    lo[3] = f64::NAN;
    let hi = vec![1.0; 9];
    let svg = Figure::new("")
        .band("b", &x, &lo, &hi, Style::auto())
        .to_svg()
        .unwrap();
    let doc = parse(&svg);
    let lens: Vec<usize> = with_class(&doc, "polygon", "band")
        .iter()
        .map(|b| points_of(b).len())
        .collect();
    assert_eq!(lens, vec![6, 10]);
}

#[test]
fn long_band_is_decimated_conservatively() {
    let n = 10 * DECIMATE_ABOVE;
    let x = ramp(n);
    let mut lo: Vec<f64> = x.iter().map(|v| (v * 0.01).sin()).collect();
    let hi: Vec<f64> = lo.iter().map(|v| v + 1.0).collect();
    lo[n / 3] = -5.0; // a single spike must stay visible
    let svg = Figure::new("")
        .band("b", &x, &lo, &hi, Style::auto())
        .to_svg()
        .unwrap();
    let doc = parse(&svg);
    let bands = with_class(&doc, "polygon", "band");
    let p = points_of(&bands[0]);
    assert!(p.len() < 2 * n / 4);
    let lowest = p.iter().map(|q| q.1).fold(f64::NEG_INFINITY, f64::max);
    let frame = &with_class(&doc, "rect", "frame")[0];
    let bottom: f64 = frame.attribute("y").unwrap().parse::<f64>().unwrap()
        + frame.attribute("height").unwrap().parse::<f64>().unwrap();
    // The spike at −5 is the data minimum: drawn at the bottom padding of the plot area.
    assert!(
        bottom - lowest < 0.05 * 440.0,
        "spike lost: {lowest} vs {bottom}"
    );
}

#[test]
fn boxes_union_is_one_path_with_one_subpath_per_box() {
    let n = 20;
    let c = ramp(n);
    let lo: Vec<f64> = c.iter().map(|v| v - 0.3).collect();
    let hi: Vec<f64> = c.iter().map(|v| v + 0.3).collect();
    let mut bad = lo.clone();
    bad[5] = f64::NAN;
    let svg = Figure::new("")
        .boxes("b", &bad, &hi, &lo, &hi, Style::auto())
        .to_svg()
        .unwrap();
    let doc = parse(&svg);
    let d = with_class(&doc, "path", "boxes")[0]
        .attribute("d")
        .unwrap()
        .to_owned();
    assert_eq!(d.matches('M').count(), n - 1);
    assert_eq!(d.matches('z').count(), n - 1);
    // Many boxes are merged into at most MAX_BOXES hulls.
    let m = 5000;
    let c = ramp(m);
    let lo: Vec<f64> = c.iter().map(|v| v - 0.3).collect();
    let hi: Vec<f64> = c.iter().map(|v| v + 0.3).collect();
    let svg = Figure::new("")
        .boxes("b", &lo, &hi, &lo, &hi, Style::auto())
        .to_svg()
        .unwrap();
    let doc = parse(&svg);
    let d = with_class(&doc, "path", "boxes")[0]
        .attribute("d")
        .unwrap()
        .to_owned();
    assert!(d.matches('M').count() <= gtrack::report::MAX_BOXES);
}

#[test]
fn long_line_is_decimated_and_keeps_its_extremes() {
    let n = 20_000;
    let x = ramp(n);
    let mut y: Vec<f64> = x.iter().map(|v| (v * 0.002).sin()).collect();
    y[1234] = 3.0; // one-sample spikes
    y[15000] = -2.0;
    let svg = Figure::new("")
        .line("l", &x, &y, Style::auto())
        .to_svg()
        .unwrap();
    let doc = parse(&svg);
    let lines = with_class(&doc, "polyline", "line");
    assert_eq!(lines.len(), 1);
    let p = points_of(&lines[0]);
    assert!(
        p.len() <= 4 * 640 && p.len() < n / 4,
        "not decimated: {}",
        p.len()
    );
    let top = p.iter().map(|q| q.1).fold(f64::INFINITY, f64::min);
    let bottom = p.iter().map(|q| q.1).fold(f64::NEG_INFINITY, f64::max);
    // The spikes are the extremes of the data, so they sit at the padded plot edges.
    let frame = &with_class(&doc, "rect", "frame")[0];
    let fy: f64 = frame.attribute("y").unwrap().parse().unwrap();
    let fh: f64 = frame.attribute("height").unwrap().parse().unwrap();
    let pad = 0.04 / 1.08 * fh;
    assert!((top - (fy + pad)).abs() < 1.0, "max spike lost");
    assert!((bottom - (fy + fh - pad)).abs() < 1.0, "min spike lost");
    // x still runs left to right (order preserved).
    assert!(p.windows(2).all(|w| w[0].0 <= w[1].0));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn decimation_keeps_min_and_max_of_each_bucket(
        ys in prop::collection::vec(-1e3f64..1e3, 1..3000),
        buckets in 1usize..200,
    ) {
        let keep = decimate_min_max(&ys, buckets);
        let n = ys.len();
        prop_assert!(keep.windows(2).all(|w| w[0] < w[1]), "indices strictly increasing");
        prop_assert!(keep.len() <= (4 * buckets).max(n.min(4 * buckets)));
        prop_assert_eq!(keep.first(), Some(&0));
        prop_assert_eq!(keep.last(), Some(&(n - 1)));
        if n > 4 * buckets {
            for b in 0..buckets {
                let (a, e) = (b * n / buckets, (b + 1) * n / buckets);
                if a >= e { continue; }
                let lo = ys[a..e].iter().cloned().fold(f64::INFINITY, f64::min);
                let hi = ys[a..e].iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                let kept: Vec<f64> = keep.iter().filter(|&&i| i >= a && i < e).map(|&i| ys[i]).collect();
                prop_assert!(kept.contains(&lo), "bucket {} lost its min", b);
                prop_assert!(kept.contains(&hi), "bucket {} lost its max", b);
                prop_assert!(kept.len() <= 4);
            }
        } else {
            prop_assert_eq!(keep.len(), n);
        }
    }

    #[test]
    fn ticks_are_nice_and_cover_the_range(
        lo in -1e6f64..1e6,
        log_span in -6f64..7.0,
        target in 2usize..12,
    ) {
        let hi = lo + 10f64.powf(log_span);
        let t = nice_ticks(lo, hi, target);
        let v = &t.values;
        prop_assert!(v.len() >= 2 && v.len() <= target + 3, "{} ticks for target {}", v.len(), target);
        prop_assert!(v[0] <= lo && *v.last().unwrap() >= hi, "{:?} does not cover [{}, {}]", v, lo, hi);
        // step = m·10^k, m ∈ {1, 2, 5}
        let k = t.step.log10().floor();
        let m = t.step / 10f64.powf(k);
        prop_assert!([1.0, 2.0, 5.0, 10.0].iter().any(|c| (m - c).abs() < 1e-9), "step {}", t.step);
        // equally spaced multiples of the step
        // (up to the resolution of binary64 at |x|: a tick near 3e4 with a step of 5e−6 carries
        // an absolute rounding of a few 1e−12, i.e. ~1e−6 of a step)
        for (i, &x) in v.iter().enumerate() {
            let q = x / t.step;
            let slack = 1e-6 + 8.0 * f64::EPSILON * q.abs();
            prop_assert!((q - q.round()).abs() < slack, "{} is not a multiple of {}", x, t.step);
            if i > 0 {
                let gap = (x - v[i - 1]) / t.step - 1.0;
                prop_assert!(gap.abs() < slack, "ticks {} and {} are not one step {} apart", v[i - 1], x, t.step);
            }
        }
        // not wastefully loose: the ticks span at most step·(target+2)
        prop_assert!(v.last().unwrap() - v[0] <= t.step * (target as f64 + 2.0) * (1.0 + 1e-9));
        // labels are distinct and parse back close to the values
        let labels = tick_labels(v, t.step);
        for w in labels.windows(2) {
            prop_assert_ne!(&w[0], &w[1]);
        }
        for (l, &x) in labels.iter().zip(v) {
            let back: f64 = l.replace('\u{2212}', "-").parse().unwrap();
            prop_assert!((back - x).abs() <= t.step * 1e-3, "label {} for {}", l, x);
        }
    }

    #[test]
    fn csv_numbers_round_trip(v in prop::num::f64::ANY) {
        let mut c = Csv::new(&["v"]);
        c.push_f64(&[v]).unwrap();
        let field = c.as_str().split("\r\n").nth(1).unwrap();
        let back: f64 = field.parse().unwrap();
        prop_assert!(back.to_bits() == v.to_bits() || (v.is_nan() && back.is_nan()));
    }

    #[test]
    fn csv_text_round_trips_through_an_rfc4180_reader(
        cells in prop::collection::vec("[a-z ,\"\r\n]{0,8}", 1..6),
    ) {
        let mut c = Csv::new(&cells);
        let row: Vec<Field<'_>> = cells.iter().map(|s| Field::from(s.as_str())).collect();
        c.push(&row).unwrap();
        let parsed = read_csv(c.as_str());
        prop_assert_eq!(parsed.len(), 2);
        prop_assert_eq!(&parsed[0], &cells);
        prop_assert_eq!(&parsed[1], &cells);
    }
}

#[test]
fn degenerate_and_reversed_tick_ranges() {
    for (lo, hi) in [
        (3.0, 3.0),
        (0.0, 0.0),
        (5.0, -5.0),
        (f64::NAN, 1.0),
        (1e-300, 1e-300),
    ] {
        let t = nice_ticks(lo, hi, 5);
        assert!(t.values.len() >= 2, "{lo} {hi}");
        assert!(t.step > 0.0 && t.step.is_finite());
        if lo.is_finite() && hi.is_finite() {
            assert!(t.values[0] <= lo.min(hi) && *t.values.last().unwrap() >= lo.max(hi));
        }
    }
}

#[test]
fn equal_aspect_gives_equal_scales() {
    let x = [0.0, 1.0, 4.0];
    let y = [0.0, 7.0, 3.0];
    let free = Figure::new("")
        .line("l", &x, &y, Style::auto())
        .to_svg()
        .unwrap();
    let eq = Figure::new("")
        .equal_aspect()
        .line("l", &x, &y, Style::auto())
        .to_svg()
        .unwrap();
    let (df, de) = (parse(&free), parse(&eq));
    let sx = px_per_unit(&tick_label_positions(&de, "middle"));
    let sy = px_per_unit(&tick_label_positions(&de, "end"));
    assert!(
        (sx / sy - 1.0).abs() < 0.02,
        "equal aspect: {sx} vs {sy} px/unit"
    );
    let fx = px_per_unit(&tick_label_positions(&df, "middle"));
    let fy = px_per_unit(&tick_label_positions(&df, "end"));
    assert!(
        (fx / fy - 1.0).abs() > 0.5,
        "this data is not square without equal_aspect"
    );
}

#[test]
fn fixed_limits_clip_and_set_ticks() {
    let svg = Figure::new("")
        .x_limits(0.0, 10.0)
        .y_limits(-1.0, 1.0)
        .line("l", &[0.0, 5.0, 10.0], &[0.0, 100.0, 0.0], Style::auto())
        .to_svg()
        .unwrap();
    let doc = parse(&svg);
    let xs = tick_label_positions(&doc, "middle");
    assert_eq!(xs.first().unwrap().0, 0.0);
    assert_eq!(xs.last().unwrap().0, 10.0);
    let ys = tick_label_positions(&doc, "end");
    assert!(ys.iter().all(|t| (-1.0..=1.0).contains(&t.0)));
    let data = with_class(&doc, "g", "data")[0];
    assert!(data.attribute("clip-path").unwrap().starts_with("url(#"));
}

#[test]
fn length_mismatch_is_an_error() {
    let r = Figure::new("")
        .line("short", &[0.0, 1.0, 2.0], &[0.0, 1.0], Style::auto())
        .to_svg();
    match r {
        Err(ReportError::LengthMismatch {
            name,
            expected,
            got,
            ..
        }) => {
            assert_eq!((name.as_str(), expected, got), ("short", 3, 2));
        }
        other => panic!("expected LengthMismatch, got {other:?}"),
    }
    assert!(Figure::new("")
        .band("b", &[0.0, 1.0], &[0.0, 1.0], &[1.0], Style::auto())
        .to_svg()
        .is_err());
}

#[test]
fn grid_has_one_panel_per_figure_with_unique_clip_ids() {
    let x = ramp(5000);
    let y: Vec<f64> = x.iter().map(|v| (v * 0.01).sin()).collect();
    let mut g = Grid::new(2, 2).title("four");
    for k in 0..4 {
        g = g.push(
            Figure::new(format!("panel {k}"))
                .line("a", &x, &y, Style::auto())
                .line("b", &y, &x, Style::auto()),
        );
    }
    let svg = g.to_svg().unwrap();
    let doc = parse(&svg);
    assert_eq!(with_class(&doc, "g", "panel").len(), 4);
    assert_eq!(with_class(&doc, "polyline", "line").len(), 8);
    let ids: Vec<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("clipPath"))
        .map(|n| n.attribute("id").unwrap())
        .collect();
    let mut uniq = ids.clone();
    uniq.sort_unstable();
    uniq.dedup();
    assert_eq!(ids.len(), 4);
    assert_eq!(uniq.len(), 4);
    let root = doc.root_element();
    assert_eq!(root.attribute("width"), Some("960"));
    assert_eq!(
        root.attribute("height"),
        Some(&*format!("{}", 2 * 360 + 34))
    );

    let over = Grid::new(1, 1)
        .push(Figure::new("a"))
        .push(Figure::new("b"))
        .to_svg();
    assert!(matches!(over, Err(ReportError::GridCell { .. })));
    assert!(Grid::new(1, 2)
        .set(0, 2, Figure::new("a"))
        .to_svg()
        .is_err());
}

// ---------------------------------------------------------------- PNG

fn png_size(png: &[u8]) -> (u32, u32) {
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&png[12..16], b"IHDR");
    let w = u32::from_be_bytes(png[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(png[20..24].try_into().unwrap());
    (w, h)
}

#[test]
fn png_has_signature_size_and_ink() {
    let fig = Figure::new("")
        .size(300.0, 200.0)
        .legend(gtrack::report::LegendPos::Hidden)
        .line(
            "l",
            &[0.0, 1.0],
            &[0.5, 0.5],
            Style::auto().color(Color::BLACK).width(6.0),
        );
    let svg = fig.to_svg().unwrap();
    for (scale, want) in [(1.0f32, (300, 200)), (1.5, (450, 300)), (0.5, (150, 100))] {
        let png = svg_to_png(&svg, scale).unwrap();
        assert_eq!(png_size(&png), want, "scale {scale}");
    }
    // The horizontal black line crosses the middle of the plot area: dark pixels there,
    // white background in a corner.
    let png = svg_to_png(&svg, 1.0).unwrap();
    let pm = Pixmap::decode_png(&png).unwrap();
    let px = |x: u32, y: u32| pm.pixel(x, y).unwrap();
    let doc = parse(&svg);
    let line = &with_class(&doc, "polyline", "line")[0];
    let (mx, my) = points_of(line)[0];
    let p = px(mx as u32 + 20, my as u32);
    assert!(
        p.red() < 60 && p.green() < 60 && p.blue() < 60,
        "line not drawn"
    );
    let c = px(2, 2);
    assert_eq!((c.red(), c.green(), c.blue()), (255, 255, 255));
}

#[test]
fn png_renders_text_when_fonts_exist() {
    let base = Figure::new("").size(300.0, 120.0).grid(false);
    let with = base.clone().x_label("MMMMMMMM WWWWWWWW");
    let ink = |f: &Figure| {
        let pm = Pixmap::decode_png(&svg_to_png(&f.to_svg().unwrap(), 1.0).unwrap()).unwrap();
        pm.pixels().iter().filter(|p| p.red() < 128).count()
    };
    if font_count() == 0 {
        eprintln!("no system fonts: text is not rasterized (documented); skipping");
        return;
    }
    assert!(ink(&with) > ink(&base) + 100, "label text did not render");
}

#[test]
fn png_rejects_bad_input() {
    let svg = Figure::new("").to_svg().unwrap();
    assert!(matches!(
        svg_to_png(&svg, 0.0),
        Err(ReportError::PngSize { .. })
    ));
    assert!(matches!(
        svg_to_png(&svg, f32::NAN),
        Err(ReportError::PngSize { .. })
    ));
    assert!(matches!(
        svg_to_png(&svg, 1e4),
        Err(ReportError::PngSize { .. })
    ));
    assert!(matches!(
        svg_to_png("<svg", 1.0),
        Err(ReportError::Svg { .. })
    ));
}

// ---------------------------------------------------------------- HTML

#[test]
fn html_escapes_everything_and_is_self_contained() {
    let evil = "<script>alert('pwned')</script> & \"q\"";
    let mut t = Table::new(&["case", evil, "ok"]).caption(evil);
    t.row(vec![
        Cell::text(evil),
        Cell::num(1.25e-7, 3),
        Cell::badge(Badge::Pass, evil),
    ])
    .unwrap();
    t.row(vec![
        Cell::text("b"),
        Cell::num(12.5, 3),
        Cell::badge(Badge::Fail, "fail"),
    ])
    .unwrap();
    assert!(t.row(vec![Cell::text("short")]).is_err());
    let fig = Figure::new(evil).line(evil, &[0.0, 1.0], &[1.0, 0.0], Style::auto());
    let mut r = HtmlReport::new(evil);
    r.section(evil)
        .paragraph(evil)
        .table(t)
        .figure(&fig, evil)
        .unwrap()
        .details(evil, format!("{{\"k\": \"{evil}\"}}"));
    let html = r.to_html();
    assert!(
        !html.to_lowercase().contains("<script"),
        "unescaped script tag"
    );
    assert!(html.contains("&lt;script&gt;alert(&#39;pwned&#39;)&lt;/script&gt;"));
    // Offline: no external resources (the SVG namespace is an identifier, not a fetch).
    let without_ns = html.replace("xmlns=\"http://www.w3.org/2000/svg\"", "");
    for bad in [
        "http://", "https://", " src=", " href=", "@import", "url(http",
    ] {
        assert!(!without_ns.contains(bad), "found {bad}");
    }
    // Structure: inline SVG, badges, right-aligned numbers, details block.
    assert_eq!(html.matches("<svg").count(), 1);
    assert!(html.contains("<td class=\"num\">1.25e-7</td>"));
    assert!(html.contains("<td class=\"num\">12.5</td>"));
    assert!(html.contains("class=\"badge pass\""));
    assert!(html.contains("class=\"badge fail\""));
    assert!(html.contains("<details>"));
    assert!(html.contains("td.num{text-align:right"));
    // Balanced sections.
    assert_eq!(
        html.matches("<section>").count(),
        html.matches("</section>").count()
    );
}

#[test]
fn html_figure_errors_propagate() {
    let bad = Figure::new("").line("x", &[0.0], &[], Style::auto());
    let mut r = HtmlReport::new("t");
    assert!(r.figure(&bad, "c").is_err());
}

// ---------------------------------------------------------------- CSV

/// A minimal RFC 4180 reader, independent of the writer.
fn read_csv(s: &str) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    let mut row = Vec::new();
    let mut field = String::new();
    let mut chars = s.chars().peekable();
    let mut quoted = false;
    while let Some(c) = chars.next() {
        if quoted {
            if c == '"' {
                if chars.peek() == Some(&'"') {
                    chars.next();
                    field.push('"');
                } else {
                    quoted = false;
                }
            } else {
                field.push(c);
            }
        } else {
            match c {
                '"' => quoted = true,
                ',' => row.push(std::mem::take(&mut field)),
                '\r' if chars.peek() == Some(&'\n') => {
                    chars.next();
                    row.push(std::mem::take(&mut field));
                    rows.push(std::mem::take(&mut row));
                }
                c => field.push(c),
            }
        }
    }
    assert!(
        field.is_empty() && row.is_empty(),
        "document must end with CRLF"
    );
    rows
}

#[test]
fn csv_quotes_commas_quotes_and_newlines() {
    assert_eq!(quote("plain"), "plain");
    assert_eq!(quote("a,b"), "\"a,b\"");
    assert_eq!(quote("say \"hi\""), "\"say \"\"hi\"\"\"");
    assert_eq!(quote("two\nlines"), "\"two\nlines\"");
    assert_eq!(quote("cr\rhere"), "\"cr\rhere\"");
    let mut c = Csv::new(&["t", "name", "x"]);
    c.push(&[
        Field::from(0.5),
        Field::from("a,\"b\"\nc"),
        Field::from(3usize),
    ])
    .unwrap();
    c.push_f64(&[1.0, f64::NAN, -f64::INFINITY]).unwrap();
    assert_eq!(
        c.as_str(),
        "t,name,x\r\n0.5,\"a,\"\"b\"\"\nc\",3\r\n1,NaN,-inf\r\n"
    );
    assert_eq!(c.rows(), 2);
    let e = c.push_f64(&[1.0]).unwrap_err();
    assert!(matches!(
        e,
        ReportError::LengthMismatch {
            expected: 3,
            got: 1,
            ..
        }
    ));
    assert_eq!(c.rows(), 2);
    assert_eq!(read_csv(c.as_str())[1][1], "a,\"b\"\nc");
}

// ---------------------------------------------------------------- write_atomic

fn names(dir: &std::path::Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn write_atomic_replaces_and_leaves_no_temp_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("out.svg");
    write_atomic(&p, b"first version, long").unwrap();
    assert_eq!(std::fs::read(&p).unwrap(), b"first version, long");
    write_atomic(&p, b"second").unwrap();
    assert_eq!(std::fs::read(&p).unwrap(), b"second");
    assert_eq!(names(dir.path()), vec!["out.svg".to_owned()]);

    // Failure: a missing directory is reported with the target path, nothing is created.
    let missing = dir.path().join("no/such/dir/file.csv");
    match write_atomic(&missing, b"x") {
        Err(ReportError::Io { path, .. }) => assert_eq!(path, missing),
        other => panic!("expected Io error, got {other:?}"),
    }
    // Failure at rename (target is a non-empty directory): old content kept, temp removed.
    let blocker = dir.path().join("blocker");
    std::fs::create_dir(&blocker).unwrap();
    std::fs::write(blocker.join("inside"), b"keep").unwrap();
    assert!(write_atomic(&blocker, b"x").is_err());
    assert_eq!(std::fs::read(blocker.join("inside")).unwrap(), b"keep");
    assert_eq!(
        names(dir.path()),
        vec!["blocker".to_owned(), "out.svg".to_owned()]
    );

    // Through the CSV and HTML writers too.
    let c = dir.path().join("log.csv");
    Csv::new(&["a"]).write(&c).unwrap();
    let h = dir.path().join("report.html");
    HtmlReport::new("r").write(&h).unwrap();
    assert_eq!(names(dir.path()).len(), 4);
}
