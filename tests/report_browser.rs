//! The survey report in a real browser: headless Chromium (Debian's `chromium`) renders the
//! demo survey's report to a screenshot that must not be blank, and dumps the DOM it built,
//! which must hold every plot as an SVG element; its console must stay silent (a fetch the
//! page's Content-Security-Policy blocks, or anything that fails to load, is logged there).
//! Chromium is found on `PATH` (`chromium`, else `chromium-browser`); where it is not,
//! the test is skipped with a message, and fails under `CI=true` (`.ci/run` installs it).
//!
//! The PNG is decoded here (signature, chunk CRCs, IHDR, zlib inflate, scanline filters):
//! `png` is not a dependency of the crate.
//!
//! The printed report: Chromium prints the demo report and a two-log report to PDF
//! (`--print-to-pdf --no-pdf-header-footer`) on A4 and on Letter, and poppler's
//! `pdftotext -bbox-layout` gives every word of the PDF with its box. Chromium takes the
//! paper from the page's CSS `@page { size: A4 }` (no command-line flag sets it), so the
//! Letter print is of a copy of the page with that one rule's `A4` replaced by `letter`.
//! A table or a figure wider than the page does not show as a word outside the page:
//! Chromium first shrinks the whole page to fit (up to about half size), then cuts off
//! what still overflows. So each print is checked for: its page size and count; every
//! word's box inside the page less report.css's side margins; the scale (the median word
//! height against the same page printed on a sheet large enough that nothing shrinks);
//! and every word of the page's visible text (table headings and cells, plot text) found
//! in the PDF at least as often as the HTML has it, so that nothing was cut off. The
//! checker is itself run on two copies of the page made too wide, and must object.
//! `pdftotext` is found on `PATH` (Debian: poppler-utils); where it or Chromium is not, the
//! test is skipped with a message, and fails under `CI=true` (`.ci/run` installs both).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::{bin, root};

const PLOTS: usize = 4;
const WIDTH: u32 = 1280;
const HEIGHT: u32 = 4000;

/// Chromium with the flags that keep it off the network and out of the user's profile.
fn chromium(profile: &Path) -> Command {
    let mut c = Command::new(chromium_path().expect("chromium on PATH"));
    c.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--enable-logging=stderr",
        "--v=0",
    ])
    .arg(format!("--user-data-dir={}", profile.display()));
    c
}

/// Chromium on `PATH`.
fn chromium_path() -> Option<PathBuf> {
    common::on_path("chromium").or_else(|| common::on_path("chromium-browser"))
}

fn url(path: &Path) -> String {
    format!("file://{}", path.canonicalize().unwrap().display())
}

/// The page's console messages in Chromium's log (`INFO:CONSOLE`).
fn console_lines(stderr: &[u8]) -> Vec<String> {
    String::from_utf8_lossy(stderr)
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        .map(str::to_string)
        .collect()
}

/// Renders `page` and returns (DOM, console lines).
fn dump_dom(page: &Path, profile: &Path) -> (String, Vec<String>) {
    let out = chromium(profile).arg("--dump-dom").arg(url(page)).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    (String::from_utf8(out.stdout).unwrap(), console_lines(&out.stderr))
}

fn make_report(dir: &Path) -> PathBuf {
    make_report_of(dir, "demo", &["data/demo-point.csv"])
}

/// `gyrosurvey survey LOGS... --report DIR/NAME-report.html` (logs relative to the root).
fn make_report_of(dir: &Path, name: &str, logs: &[&str]) -> PathBuf {
    let html = dir.join(format!("{name}-report.html"));
    bin()
        .arg("survey")
        .args(logs.iter().map(|l| root().join(l)))
        .arg("--report")
        .arg(&html)
        .args(["-q", "-o"])
        .arg(dir.join(format!("{name}.txt")))
        .assert()
        .success();
    html
}

#[test]
fn the_report_renders_in_headless_chromium() {
    if chromium_path().is_none() {
        common::missing_tool("chromium is not on PATH (Debian: apt-get install chromium)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let html = make_report(dir.path());
    let written = std::fs::read_to_string(&html).unwrap();
    assert_eq!(written.matches("<svg").count(), PLOTS);

    // The DOM Chromium built: every plot an SVG element with its drawing, nothing that
    // loads from elsewhere, and a silent console.
    let (dom, console) = dump_dom(&html, &dir.path().join("profile"));
    assert!(console.is_empty(), "the console reported: {console:#?}");
    assert_eq!(dom.matches("<svg").count(), PLOTS, "SVG elements in the rendered DOM");
    for id in [
        "plot-plan",
        "plot-section",
        "plot-inclination-azimuth",
        "plot-earth-rate",
    ] {
        let at = dom
            .find(&format!("id=\"log1-{id}\""))
            .unwrap_or_else(|| panic!("{id} not in the DOM"));
        let rest = &dom[at..];
        let svg = rest.find("<svg").unwrap();
        assert!(svg < rest.find("</section>").unwrap(), "{id} has no SVG");
    }
    for tag in ["<img", "<script", "<link", "<iframe", "<object", "<embed"] {
        assert!(!dom.contains(tag), "the DOM has {tag}");
    }

    // The same page with one missing image must make the console speak: the check above
    // can fail.
    let broken = dir.path().join("broken.html");
    std::fs::write(&broken, written.replace("</body>", "<img src=\"missing.png\"></body>")).unwrap();
    let (_, console) = dump_dom(&broken, &dir.path().join("profile"));
    assert!(!console.is_empty(), "a blocked image left no console message");

    // The screenshot: a PNG of the window's size with the page drawn on it.
    let png_path = dir.path().join("shot.png");
    let out = chromium(&dir.path().join("profile"))
        .arg(format!("--screenshot={}", png_path.display()))
        .arg(format!("--window-size={WIDTH},{HEIGHT}"))
        .arg(url(&html))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let png = std::fs::read(&png_path).expect("no screenshot");
    let img = png::decode(&png);
    assert_eq!((img.width, img.height), (WIDTH, HEIGHT));
    let (w, h) = (img.width as usize, img.height as usize);
    let px = |x: usize, y: usize| img.rgb[y * w + x];
    let ink = |p: [u8; 3]| p.iter().any(|&c| c < 200);
    let inked: usize = img.rgb.iter().filter(|&&p| ink(p)).count();
    let frac = inked as f64 / (w * h) as f64;
    assert!(
        frac > 0.02,
        "the page is nearly blank: {:.4} of the pixels have ink",
        frac
    );
    // Ink all the way down (the report is longer than the window), in most bands of 200 rows.
    let bands = (0..h / 200)
        .filter(|b| (b * 200..(b + 1) * 200).any(|y| (0..w).step_by(4).any(|x| ink(px(x, y)))))
        .count();
    assert!(bands >= h / 200 - 1, "ink in only {bands} of {} bands", h / 200);
    // Tables and text are drawn in dark colours; the plots' well path in its blue.
    let near = |p: [u8; 3], q: [u8; 3]| p.iter().zip(q).all(|(&a, b)| (i32::from(a) - i32::from(b)).abs() < 40);
    let dark = img.rgb.iter().filter(|&&p| p.iter().all(|&c| c < 80)).count();
    assert!(dark > 2000, "{dark} dark pixels");
    let blue = img.rgb.iter().filter(|&&p| near(p, [0, 84, 166])).count();
    assert!(blue > 200, "only {blue} pixels of the well path's blue");
}

/// A sheet of paper: the name `@page { size }` takes, and its size in points.
struct Paper {
    css: &'static str,
    width_pt: f64,
    height_pt: f64,
}

const A4: Paper = Paper {
    css: "A4",
    width_pt: 595.28,
    height_pt: 841.89,
};
const LETTER: Paper = Paper {
    css: "letter",
    width_pt: 612.0,
    height_pt: 792.0,
};
/// A sheet on which nothing of the report overflows (1 m wide): the scale's reference.
const HUGE: Paper = Paper {
    css: "1000mm 1400mm",
    width_pt: 2834.65,
    height_pt: 3968.5,
};
/// The side margins of report.css's `@page` rule.
const SIDE_MARGIN_PT: f64 = 12.0 / 25.4 * 72.0;
/// Slack on a word's box and on the page size (Chromium rounds the page to its own units).
const TOLERANCE_PT: f64 = 1.0;
/// The least scale accepted: Chromium shrinks a page that overflows to fit it.
const MIN_SCALE: f64 = 0.97;

/// pdftotext on `PATH`.
fn pdftotext_path() -> Option<PathBuf> {
    common::on_path("pdftotext")
}

/// The page `html` with its `@page` size (`size: A4` in report.css) set to `paper`, and
/// `extra` CSS appended to its style sheet, written to `to`.
fn page_copy(html: &str, paper: &Paper, extra: &str, to: &Path) {
    assert_eq!(html.matches("size: A4").count(), 1, "the page's @page rule");
    let copy = html.replacen("size: A4", &format!("size: {}", paper.css), 1);
    assert_eq!(copy.matches("</style>").count(), 1, "one style sheet");
    let copy = copy.replacen("</style>", &format!("{extra}</style>"), 1);
    std::fs::write(to, copy).unwrap();
}

/// Chromium prints `page` to `pdf` (its own profile in `profile`).
fn print_to_pdf(page: &Path, pdf: &Path, profile: &Path) {
    let out = chromium(profile)
        .arg(format!("--print-to-pdf={}", pdf.display()))
        .arg("--no-pdf-header-footer")
        .arg(url(page))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(pdf.is_file(), "chromium wrote no PDF for {}", page.display());
}

/// One printed page as pdftotext sees it.
struct PdfPage {
    width: f64,
    height: f64,
    words: Vec<Word>,
}

struct Word {
    x_min: f64,
    y_min: f64,
    x_max: f64,
    y_max: f64,
    text: String,
}

/// The value of `name="..."` in a tag.
fn attr(tag: &str, name: &str) -> f64 {
    let key = format!("{name}=\"");
    let at = tag.find(&key).unwrap_or_else(|| panic!("no {name} in {tag}")) + key.len();
    let end = at + tag[at..].find('"').unwrap();
    tag[at..end].parse().unwrap_or_else(|e| panic!("{name} in {tag}: {e}"))
}

/// The pages and words of `pdf` (`pdftotext -bbox-layout`: one `<page>` and one `<word>`
/// element a line, coordinates in points from the page's top left).
fn pdf_words(pdf: &Path) -> Vec<PdfPage> {
    let out = Command::new(pdftotext_path().unwrap())
        .arg("-bbox-layout")
        .arg(pdf)
        .arg("-")
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut pages: Vec<PdfPage> = Vec::new();
    for line in String::from_utf8(out.stdout).unwrap().lines() {
        let line = line.trim();
        if line.starts_with("<page ") {
            pages.push(PdfPage {
                width: attr(line, "width"),
                height: attr(line, "height"),
                words: Vec::new(),
            });
        } else if let Some(rest) = line.strip_prefix("<word ") {
            let open = rest.find('>').unwrap();
            let text = rest[open + 1..].strip_suffix("</word>").expect("one word a line");
            pages.last_mut().expect("a word outside a page").words.push(Word {
                x_min: attr(rest, "xMin"),
                y_min: attr(rest, "yMin"),
                x_max: attr(rest, "xMax"),
                y_max: attr(rest, "yMax"),
                text: decode_entities(text),
            });
        }
    }
    pages
}

/// Character references decoded; a named one not listed here becomes a space (a separator,
/// so the HTML's words can only be fewer than the PDF's, never more).
fn decode_entities(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut rest = s;
    while let Some(amp) = rest.find('&') {
        out.push_str(&rest[..amp]);
        rest = &rest[amp..];
        let Some(semi) = rest.find(';').filter(|&i| i < 12) else {
            out.push('&');
            rest = &rest[1..];
            continue;
        };
        let name = &rest[1..semi];
        let c = match name {
            "amp" => Some('&'),
            "lt" => Some('<'),
            "gt" => Some('>'),
            "quot" => Some('"'),
            "apos" => Some('\''),
            "sigma" => Some('\u{3c3}'),
            "Omega" => Some('\u{3a9}'),
            "omega" => Some('\u{3c9}'),
            "micro" | "mu" => Some('\u{3bc}'),
            "deg" => Some('\u{b0}'),
            _ => name
                .strip_prefix("#x")
                .or_else(|| name.strip_prefix("#X"))
                .and_then(|h| u32::from_str_radix(h, 16).ok())
                .or_else(|| name.strip_prefix('#').and_then(|d| d.parse().ok()))
                .and_then(char::from_u32),
        };
        out.push(c.unwrap_or(' '));
        rest = &rest[semi + 1..];
    }
    out.push_str(rest);
    out
}

/// The words of a text: its runs of letters and digits (ligatures spelt out), counted.
fn count_words(text: &str, counts: &mut HashMap<String, usize>) {
    let spelt: String = text
        .chars()
        .flat_map(|c| match c {
            '\u{fb00}' => "ff".chars().collect::<Vec<_>>(),
            '\u{fb01}' => "fi".chars().collect(),
            '\u{fb02}' => "fl".chars().collect(),
            '\u{fb03}' => "ffi".chars().collect(),
            '\u{fb04}' => "ffl".chars().collect(),
            c => vec![c],
        })
        .collect();
    for w in spelt.split(|c: char| !c.is_alphanumeric()).filter(|w| !w.is_empty()) {
        *counts.entry(w.to_string()).or_default() += 1;
    }
}

/// Elements whose text the page does not draw (or draws out of its flow), removed with
/// their content.
const UNDRAWN: [&str; 5] = ["style", "script", "title", "desc", "head"];
/// Inline elements: their tags join the text around them (`demo<b>-</b>point` is drawn
/// as one word); every other tag separates words.
const INLINE: [&str; 10] = ["a", "b", "strong", "em", "i", "code", "kbd", "span", "abbr", "small"];
/// Sub- and superscripts: pdftotext reads one in its smaller type sometimes as a word of
/// its own and sometimes joined to its neighbours (`m/s2`, `gexpected`), so a script and
/// the words it touches are left out of the words looked for (they are notation in prose,
/// not the listings' cells).
const SCRIPTS: [&str; 2] = ["sub", "sup"];

/// The visible text of an HTML page: the elements it does not draw removed, tags turned
/// into separators (or nothing, for inline ones), character references decoded, sub- and
/// superscripts and the words they touch left out.
fn visible_text(html: &str) -> String {
    let mut text = String::with_capacity(html.len() / 2);
    let mut rest = html;
    let mut after_script = false;
    while let Some(lt) = rest.find('<') {
        let mut chunk = decode_entities(&rest[..lt]);
        if after_script && !chunk.is_empty() {
            chunk = chunk.trim_start_matches(char::is_alphanumeric).to_string();
            after_script = false;
        }
        text.push_str(&chunk);
        rest = &rest[lt..];
        if rest.starts_with("<!--") {
            let end = rest.find("-->").expect("an unclosed comment");
            rest = &rest[end + 3..];
            continue;
        }
        let gt = rest.find('>').expect("an unclosed tag");
        let tag = &rest[1..gt];
        let name: String = tag
            .trim_start_matches('/')
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric())
            .collect::<String>()
            .to_ascii_lowercase();
        rest = &rest[gt + 1..];
        let opens = !tag.starts_with('/') && !tag.ends_with('/');
        if opens && (UNDRAWN.contains(&name.as_str()) || SCRIPTS.contains(&name.as_str())) {
            let close = format!("</{name}>");
            let end = rest.find(&close).unwrap_or_else(|| panic!("no {close}"));
            rest = &rest[end + close.len()..];
        }
        if opens && SCRIPTS.contains(&name.as_str()) {
            text.truncate(text.trim_end_matches(char::is_alphanumeric).len());
            after_script = true;
        } else if !INLINE.contains(&name.as_str()) {
            text.push(' ');
        }
    }
    text.push_str(&decode_entities(rest));
    text
}

/// What one print measured, and what is wrong with it.
struct Measured {
    pages: usize,
    /// The smallest and largest x of any word's box (points).
    x_range: (f64, f64),
    /// The height of the box of each word that occurs once in the PDF (points).
    unique_heights: HashMap<String, f64>,
    /// Against a reference print: the median, over the words that occur once in both, of
    /// a word's height over its height there (1 unless shrunk).
    scale: Option<f64>,
    problems: Vec<String>,
}

/// Checks the print `pdf` of `html` on `paper`: the page size and count, every word's box
/// inside the page less the side margins, and every word of the page's text in the PDF.
fn measure(html: &str, pdf: &Path, paper: &Paper) -> Measured {
    let pages = pdf_words(pdf);
    let mut problems = Vec::new();
    if pages.len() < 2 {
        problems.push(format!("{} page(s)", pages.len()));
    }
    let (mut x_lo, mut x_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut heights: HashMap<String, Vec<f64>> = HashMap::new();
    let mut printed = HashMap::new();
    for (i, page) in pages.iter().enumerate() {
        if (page.width - paper.width_pt).abs() > TOLERANCE_PT || (page.height - paper.height_pt).abs() > TOLERANCE_PT {
            problems.push(format!(
                "page {}: {} x {} pt, not {} ({} x {} pt)",
                i + 1,
                page.width,
                page.height,
                paper.css,
                paper.width_pt,
                paper.height_pt
            ));
        }
        let (left, right) = (
            SIDE_MARGIN_PT - TOLERANCE_PT,
            page.width - SIDE_MARGIN_PT + TOLERANCE_PT,
        );
        for w in &page.words {
            x_lo = x_lo.min(w.x_min);
            x_hi = x_hi.max(w.x_max);
            heights.entry(w.text.clone()).or_default().push(w.y_max - w.y_min);
            if w.x_min < left || w.x_max > right || w.y_min < -TOLERANCE_PT || w.y_max > page.height + TOLERANCE_PT {
                problems.push(format!(
                    "page {}: {:?} at x {:.1}..{:.1}, y {:.1}..{:.1} pt is outside {left:.1}..{right:.1}",
                    i + 1,
                    w.text,
                    w.x_min,
                    w.x_max,
                    w.y_min,
                    w.y_max
                ));
            }
            count_words(&w.text, &mut printed);
        }
    }
    let mut wanted = HashMap::new();
    count_words(&visible_text(html), &mut wanted);
    let mut missing: Vec<_> = wanted
        .iter()
        .filter_map(|(w, &n)| {
            let got = printed.get(w).copied().unwrap_or(0);
            (got < n).then(|| format!("{w:?} {got} of {n}"))
        })
        .collect();
    missing.sort();
    if !missing.is_empty() {
        problems.push(format!(
            "words of the page missing from the PDF (cut off?): {} of {} distinct words: {}",
            missing.len(),
            wanted.len(),
            missing.iter().take(40).cloned().collect::<Vec<_>>().join(", ")
        ));
    }
    Measured {
        pages: pages.len(),
        x_range: (x_lo, x_hi),
        unique_heights: heights
            .into_iter()
            .filter(|(_, h)| h.len() == 1)
            .map(|(w, h)| (w, h[0]))
            .collect(),
        scale: None,
        problems,
    }
}

/// Measures a print and checks its scale against `reference` (the same page printed on
/// the huge sheet): a word that occurs once in both is the same text in the same type, so
/// its height changes only if Chromium shrank the page (or it is in a plot, which scales
/// with the page's width; plots hold few of the words).
fn check_print(html: &str, pdf: &Path, paper: &Paper, reference: &Measured) -> Measured {
    let mut m = measure(html, pdf, paper);
    let mut ratios: Vec<f64> = m
        .unique_heights
        .iter()
        .filter_map(|(w, h)| reference.unique_heights.get(w).map(|r| h / r))
        .collect();
    assert!(ratios.len() > 50, "only {} words to compare heights on", ratios.len());
    ratios.sort_by(f64::total_cmp);
    let scale = ratios[ratios.len() / 2];
    m.scale = Some(scale);
    if scale < MIN_SCALE {
        m.problems.push(format!(
            "shrunk to fit: the words are {scale:.3} of their height on a sheet where nothing overflows (median of {} words)",
            ratios.len()
        ));
    }
    m
}

#[test]
fn the_report_prints_on_a4_and_letter_with_every_column() {
    if chromium_path().is_none() {
        common::missing_tool("chromium is not on PATH (Debian: apt-get install chromium)");
        return;
    }
    if pdftotext_path().is_none() {
        common::missing_tool("pdftotext is not on PATH (Debian: apt-get install poppler-utils)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let reports = [
        ("demo", make_report_of(dir, "demo", &["data/demo-point.csv"])),
        (
            "two-logs",
            make_report_of(dir, "two-logs", &["data/demo-point.csv", "data/demo-point-run2.csv"]),
        ),
    ];
    // The prints: each report on A4 and Letter; the demo on the huge sheet (the scale's
    // reference: the same style sheet, so the same for both reports); and the demo made too
    // wide twice, for the checker: a table 400 mm wide (more than Chromium shrinks, so it
    // is cut off), and every cell unwrapped at the screen's font size (shrunk to fit).
    const TOO_WIDE: &str = "table { min-width: 400mm; }";
    const UNWRAPPED: &str = "th, td { white-space: nowrap; } table.listing, table.facts { font-size: 13px; }";
    let mut jobs = Vec::new();
    for (name, html) in &reports {
        let text = std::fs::read_to_string(html).unwrap();
        for paper in [&A4, &LETTER] {
            jobs.push((*name, text.clone(), paper, ""));
        }
    }
    let demo = std::fs::read_to_string(&reports[0].1).unwrap();
    jobs.push(("demo", demo.clone(), &HUGE, ""));
    jobs.push(("demo", demo.clone(), &A4, TOO_WIDE));
    jobs.push(("demo", demo.clone(), &A4, UNWRAPPED));
    // Chromium mostly waits while it prints: the prints run side by side, each with its
    // own profile.
    let pdfs: Vec<PathBuf> = std::thread::scope(|s| {
        let handles: Vec<_> = jobs
            .iter()
            .enumerate()
            .map(|(i, (name, text, paper, extra))| {
                s.spawn(move || {
                    let page = dir.join(format!("print{i}-{name}.html"));
                    page_copy(text, paper, extra, &page);
                    let pdf = dir.join(format!("print{i}-{name}.pdf"));
                    print_to_pdf(&page, &pdf, &dir.join(format!("profile{i}")));
                    pdf
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });

    let reference = measure(&demo, &pdfs[4], &HUGE);
    assert!(
        reference.problems.is_empty(),
        "the reference print: {:#?}",
        reference.problems
    );
    eprintln!(
        "reference (1000 mm sheet): {} page(s), {} words that occur once",
        reference.pages,
        reference.unique_heights.len()
    );
    for (i, (name, text, paper, _)) in jobs.iter().enumerate().take(4) {
        let m = check_print(text, &pdfs[i], paper, &reference);
        eprintln!(
            "{name} on {}: {} pages, words at x {:.1} to {:.1} pt of {:.1} (margins {:.1}), scale {:.3}",
            paper.css,
            m.pages,
            m.x_range.0,
            m.x_range.1,
            paper.width_pt,
            SIDE_MARGIN_PT,
            m.scale.unwrap()
        );
        assert!(
            m.problems.is_empty(),
            "{name} printed on {}: {:#?}",
            paper.css,
            m.problems
        );
    }

    // The checker objects to a page too wide: cut off, and shrunk.
    let cut = check_print(&demo, &pdfs[5], &A4, &reference);
    eprintln!("too wide ({TOO_WIDE}): {:#?}", cut.problems);
    assert!(
        cut.problems.iter().any(|p| p.starts_with("words of the page missing")),
        "a 400 mm table was not seen cut off: {:#?}",
        cut.problems
    );
    let shrunk = check_print(&demo, &pdfs[6], &A4, &reference);
    eprintln!("unwrapped ({UNWRAPPED}): {:#?}", shrunk.problems);
    assert!(
        shrunk.problems.iter().any(|p| p.starts_with("shrunk to fit")),
        "unwrapped tables were not seen shrunk: {:#?}",
        shrunk.problems
    );
}

/// A minimal PNG reader for the test: 8-bit RGB or RGBA, not interlaced.
mod png {
    pub struct Image {
        pub width: u32,
        pub height: u32,
        pub rgb: Vec<[u8; 3]>,
    }

    fn be32(b: &[u8]) -> u32 {
        u32::from_be_bytes([b[0], b[1], b[2], b[3]])
    }

    pub fn decode(data: &[u8]) -> Image {
        assert_eq!(&data[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
        let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);
        let mut pos = 8;
        let (mut width, mut height, mut channels) = (0u32, 0u32, 0usize);
        let mut idat = Vec::new();
        loop {
            let len = be32(&data[pos..]) as usize;
            let kind = &data[pos + 4..pos + 8];
            let body = &data[pos + 8..pos + 8 + len];
            let stored = be32(&data[pos + 8 + len..]);
            assert_eq!(
                crc.checksum(&data[pos + 4..pos + 8 + len]),
                stored,
                "bad CRC in a chunk"
            );
            match kind {
                b"IHDR" => {
                    width = be32(body);
                    height = be32(&body[4..]);
                    assert_eq!(body[8], 8, "bit depth");
                    channels = match body[9] {
                        2 => 3,
                        6 => 4,
                        t => panic!("colour type {t}"),
                    };
                    assert_eq!(body[12], 0, "interlaced");
                }
                b"IDAT" => idat.extend_from_slice(body),
                b"IEND" => break,
                _ => {}
            }
            pos += 12 + len;
        }
        assert!(width > 0 && channels > 0, "no IHDR");
        // zlib: a 2-byte header, the deflate stream, Adler-32.
        assert_eq!(idat[0] & 0x0f, 8, "not deflate");
        let raw = inflate(&idat[2..]);
        let stride = width as usize * channels;
        assert_eq!(raw.len(), (stride + 1) * height as usize, "image data size");
        let mut prev = vec![0u8; stride];
        let mut rgb = Vec::with_capacity(width as usize * height as usize);
        for row in raw.chunks(stride + 1) {
            let mut cur = row[1..].to_vec();
            for i in 0..stride {
                let a = if i >= channels { cur[i - channels] } else { 0 };
                let (b, c) = (prev[i], if i >= channels { prev[i - channels] } else { 0 });
                let pred = match row[0] {
                    0 => 0,
                    1 => a,
                    2 => b,
                    3 => ((u16::from(a) + u16::from(b)) / 2) as u8,
                    4 => {
                        let p = i16::from(a) + i16::from(b) - i16::from(c);
                        let (pa, pb, pc) = (
                            (p - i16::from(a)).abs(),
                            (p - i16::from(b)).abs(),
                            (p - i16::from(c)).abs(),
                        );
                        if pa <= pb && pa <= pc {
                            a
                        } else if pb <= pc {
                            b
                        } else {
                            c
                        }
                    }
                    f => panic!("filter {f}"),
                };
                cur[i] = cur[i].wrapping_add(pred);
            }
            rgb.extend(cur.chunks(channels).map(|p| [p[0], p[1], p[2]]));
            prev = cur;
        }
        Image { width, height, rgb }
    }

    struct Bits<'a> {
        data: &'a [u8],
        pos: usize,
        buf: u32,
        n: u32,
    }

    impl Bits<'_> {
        fn bits(&mut self, n: u32) -> u32 {
            while self.n < n {
                self.buf |= u32::from(self.data[self.pos]) << self.n;
                self.pos += 1;
                self.n += 8;
            }
            let v = self.buf & ((1u32 << n) - 1);
            self.buf = if n == 32 { 0 } else { self.buf >> n };
            self.n -= n;
            v
        }
    }

    /// Canonical Huffman code (RFC 1951 section 3.2.2), decoded bit by bit (zlib's puff).
    struct Huffman {
        count: [u16; 16],
        symbol: Vec<u16>,
    }

    impl Huffman {
        fn new(lengths: &[u8]) -> Huffman {
            let mut count = [0u16; 16];
            for &l in lengths {
                count[l as usize] += 1;
            }
            count[0] = 0;
            let mut offs = [0u16; 16];
            for l in 1..15 {
                offs[l + 1] = offs[l] + count[l];
            }
            let mut symbol = vec![0u16; lengths.len()];
            for (s, &l) in lengths.iter().enumerate() {
                if l != 0 {
                    symbol[offs[l as usize] as usize] = s as u16;
                    offs[l as usize] += 1;
                }
            }
            Huffman { count, symbol }
        }

        fn decode(&self, b: &mut Bits) -> u16 {
            let (mut code, mut first, mut index) = (0i32, 0i32, 0i32);
            for len in 1..16 {
                code |= b.bits(1) as i32;
                let count = i32::from(self.count[len]);
                if code - count < first {
                    return self.symbol[(index + code - first) as usize];
                }
                index += count;
                first = (first + count) << 1;
                code <<= 1;
            }
            panic!("bad Huffman code");
        }
    }

    const LBASE: [u16; 29] = [
        3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227,
        258,
    ];
    const LEXT: [u8; 29] = [
        0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0,
    ];
    const DBASE: [u16; 30] = [
        1, 2, 3, 4, 5, 7, 9, 13, 17, 25, 33, 49, 65, 97, 129, 193, 257, 385, 513, 769, 1025, 1537, 2049, 3073, 4097,
        6145, 8193, 12289, 16385, 24577,
    ];
    const DEXT: [u8; 30] = [
        0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13,
    ];

    /// RFC 1951 inflate.
    pub fn inflate(data: &[u8]) -> Vec<u8> {
        let mut b = Bits {
            data,
            pos: 0,
            buf: 0,
            n: 0,
        };
        let mut out = Vec::new();
        loop {
            let last = b.bits(1) == 1;
            match b.bits(2) {
                0 => {
                    // Stored: to the byte boundary, LEN, NLEN, the bytes.
                    b.buf = 0;
                    b.n = 0;
                    let len = u16::from_le_bytes([data[b.pos], data[b.pos + 1]]) as usize;
                    b.pos += 4;
                    out.extend_from_slice(&data[b.pos..b.pos + len]);
                    b.pos += len;
                }
                kind @ (1 | 2) => {
                    let (lit, dist) = if kind == 1 {
                        let mut l = [8u8; 288];
                        l[144..256].fill(9);
                        l[256..280].fill(7);
                        (Huffman::new(&l), Huffman::new(&[5u8; 30]))
                    } else {
                        dynamic_codes(&mut b)
                    };
                    loop {
                        let sym = lit.decode(&mut b) as usize;
                        if sym < 256 {
                            out.push(sym as u8);
                            continue;
                        }
                        if sym == 256 {
                            break;
                        }
                        let i = sym - 257;
                        let len = LBASE[i] as usize + b.bits(u32::from(LEXT[i])) as usize;
                        let d = dist.decode(&mut b) as usize;
                        let back = DBASE[d] as usize + b.bits(u32::from(DEXT[d])) as usize;
                        let start = out.len() - back;
                        for k in 0..len {
                            out.push(out[start + k]);
                        }
                    }
                }
                t => panic!("deflate block type {t}"),
            }
            if last {
                return out;
            }
        }
    }

    fn dynamic_codes(b: &mut Bits) -> (Huffman, Huffman) {
        const ORDER: [usize; 19] = [16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15];
        let nlen = b.bits(5) as usize + 257;
        let ndist = b.bits(5) as usize + 1;
        let ncode = b.bits(4) as usize + 4;
        let mut cl = [0u8; 19];
        for &i in &ORDER[..ncode] {
            cl[i] = b.bits(3) as u8;
        }
        let lencode = Huffman::new(&cl);
        let mut lengths = Vec::with_capacity(nlen + ndist);
        while lengths.len() < nlen + ndist {
            match lencode.decode(b) {
                s @ 0..=15 => lengths.push(s as u8),
                16 => {
                    let prev = *lengths.last().expect("repeat with no length");
                    let n = 3 + b.bits(2) as usize;
                    lengths.extend(std::iter::repeat(prev).take(n));
                }
                17 => {
                    let n = 3 + b.bits(3) as usize;
                    lengths.extend(std::iter::repeat(0).take(n));
                }
                _ => {
                    let n = 11 + b.bits(7) as usize;
                    lengths.extend(std::iter::repeat(0).take(n));
                }
            }
        }
        (Huffman::new(&lengths[..nlen]), Huffman::new(&lengths[nlen..]))
    }

    #[test]
    fn inflate_of_a_stored_and_a_fixed_block() {
        // "abc" stored (final block): 01, LEN 3, NLEN !3, bytes.
        assert_eq!(inflate(&[0x01, 0x03, 0x00, 0xfc, 0xff, b'a', b'b', b'c']), b"abc");
        // zlib's fixed-Huffman compression of "aaaaaaaaaa" (a literal, then a match).
        assert_eq!(inflate(&[0x4b, 0x4c, 0x84, 0x01, 0x00]), b"aaaaaaaaaa");
    }
}
