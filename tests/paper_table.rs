//! The paper's laboratory table (METHOD.md section 10): `--method paper` reproduces every
//! printed wx1, wx2 and heading error, and the default method beats the paper's RMS.

use std::path::PathBuf;

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/paper").join(name)
}

mod common;

fn compass(args: &[&str]) -> serde_json::Value {
    let input = data("paper-table.positions.csv");
    let mut all = vec!["compass", input.to_str().unwrap()];
    all.extend_from_slice(args);
    all.extend(["--format", "json"]);
    common::json(&all)
}

/// (true heading, printed wx1, printed wx2, printed heading error) per row.
fn printed() -> Vec<(f64, f64, f64, f64)> {
    let text = std::fs::read_to_string(data("paper-table.expected.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[1], v[2], v[3], v[4])
        })
        .collect()
}

fn heading_error(st: &serde_json::Value, true_deg: f64) -> f64 {
    let h = st["heading_deg"].as_f64().or(st["azimuth_deg"].as_f64()).unwrap();
    (h - true_deg + 540.0) % 360.0 - 180.0
}

#[test]
fn paper_method_reproduces_the_printed_table() {
    let doc = compass(&["--method", "paper"]);
    let st = doc["stations"].as_array().unwrap();
    let rows = printed();
    assert_eq!(st.len(), rows.len());
    for (s, &(true_deg, wx1, wx2, err)) in st.iter().zip(&rows) {
        // Printed to three decimals, computed by the paper from readings it printed to
        // three decimals too: one unit of the last digit either way (row 2's wx2 is
        // 7.346 from the printed readings, 7.347 in print).
        assert!((s["wx1_dph"].as_f64().unwrap() - wx1).abs() <= 0.0015, "{s}");
        assert!((s["wx2_dph"].as_f64().unwrap() - wx2).abs() <= 0.0015, "{s}");
        // The heading errors likewise: within 0.011 deg of the printed two decimals.
        assert!((heading_error(s, true_deg) - err).abs() <= 0.011, "{s}: printed {err}");
        // A level table is a vertical station: the gyro's answer is the heading.
        assert!(s["azimuth_deg"].is_null());
    }
}

#[test]
fn default_method_beats_the_papers_rms() {
    let rms = |doc: &serde_json::Value| {
        let e: Vec<f64> = doc["stations"]
            .as_array()
            .unwrap()
            .iter()
            .zip(printed())
            .map(|(s, r)| heading_error(s, r.0))
            .collect();
        (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
    };
    let paper = rms(&compass(&["--method", "paper"]));
    let closed = rms(&compass(&["--method", "closed"]));
    let default = rms(&compass(&[]));
    // METHOD.md section 9 item 2: 0.66 deg with the paper's form, 0.57 corrected.
    assert!((paper - 0.659).abs() < 0.002, "paper {paper}");
    assert!((closed - 0.567).abs() < 0.002, "closed {closed}");
    assert!(default < 0.58 && default < paper, "default {default}");
}
