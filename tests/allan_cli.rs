//! `gyrosurvey allan` through the real binary: NBS14 through the CLI, gaps, noise terms and
//! the averaging-time recommendation on simulated gyro records with known coefficients,
//! and the plot files.

mod common;

use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use std::io::Write;

fn write_csv(dir: &std::path::Path, name: &str, rows: impl Iterator<Item = (f64, f64)>, col: &str) -> String {
    let path = dir.join(name);
    let mut f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    writeln!(f, "t_s,{col}").unwrap();
    for (t, v) in rows {
        if v.is_nan() {
            writeln!(f, "{t},").unwrap();
        } else {
            writeln!(f, "{t},{v:e}").unwrap();
        }
    }
    path.display().to_string()
}

/// White rate noise of known ARW plus a random walk of known RRW, in deg/h at 10 Hz.
fn gyro(n: usize, arw_dprh: f64, rrw_dph_rh: f64, seed: u64) -> Vec<f64> {
    let dt: f64 = 0.1;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let g = Normal::new(0.0, 1.0).unwrap();
    // N in dph sqrt(s) = 60 arw_dprh: white sigma = N / sqrt(dt). K in dph/sqrt(s) = rrw/60.
    let (sw, sk) = (60.0 * arw_dprh / dt.sqrt(), rrw_dph_rh / 60.0 * dt.sqrt());
    let mut walk = 0.0;
    (0..n)
        .map(|_| {
            walk += sk * g.sample(&mut rng);
            sw * g.sample(&mut rng) + walk
        })
        .collect()
}

#[test]
fn white_and_random_walk_gyro_terms_are_recovered_and_tau_recommended() {
    let dir = tempfile::tempdir().unwrap();
    let (arw, rrw) = (0.05, 5.0);
    let y = gyro(1_000_000, arw, rrw, 7);
    let path = write_csv(
        dir.path(),
        "g.csv",
        y.iter().enumerate().map(|(k, v)| (k as f64 * 0.1, *v)),
        "gyro_dph",
    );
    let plot = dir.path().join("g.svg");
    let doc = common::json(&[
        "allan",
        &path,
        "--format",
        "json",
        "--latitude",
        "60",
        "--plot",
        plot.to_str().unwrap(),
        "-q",
    ]);
    let noise = &doc["noise"];
    let got_arw = noise["arw_dprh"].as_f64().unwrap();
    assert!((got_arw / arw - 1.0).abs() < 0.02, "ARW {got_arw} vs {arw}");
    let got_rrw = noise["rrw_dph_rh"].as_f64().unwrap();
    assert!(got_rrw / rrw < 1.5 && rrw / got_rrw < 1.5, "RRW {got_rrw} vs {rrw}");
    let fit = doc["noise_terms"]["fit"].as_array().unwrap();
    let fit_arw = fit[1]["value"].as_f64().unwrap();
    assert!((fit_arw / arw - 1.0).abs() < 0.02, "fitted ARW {fit_arw}");
    // Truth: sigma^2 = N^2/tau + K^2 tau/3 has its minimum at tau = sqrt(3) N / K, here
    // 62 s; the budget allows (240 - 4 * 5) / 5 = 44 s, so the recommendation is the
    // longest tau the budget allows (the curve still falls there).
    let rec = &doc["recommendation"];
    assert_eq!(rec["tau_max_s"].as_f64().unwrap(), 44.0);
    let tau = rec["tau_s"].as_f64().unwrap();
    assert!(tau > 30.0 && tau <= 44.0, "tau {tau}");
    // And with a long budget it sits near the truth's minimum.
    let doc2 = common::json(&["allan", &path, "--format", "json", "--station-budget-s", "2000", "-q"]);
    let tau2 = doc2["recommendation"]["tau_s"].as_f64().unwrap();
    assert!(tau2 > 30.0 && tau2 < 120.0, "tau {tau2} vs truth 62 s");
    let svg = std::fs::read_to_string(&plot).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("</svg>") && svg.contains("tau (s)") && svg.contains("<polyline"));
}

#[test]
fn gaps_are_refused_split_or_filled() {
    let dir = tempfile::tempdir().unwrap();
    let y = gyro(20_000, 0.05, 0.0, 3);
    // A NaN run at 5000..5010 and 100 samples missing from t_s after row 15000.
    let rows = y
        .iter()
        .enumerate()
        .filter(|(k, _)| !(15_000..15_100).contains(k))
        .map(|(k, v)| (k as f64 * 0.1, if (5000..5010).contains(&k) { f64::NAN } else { *v }));
    let path = write_csv(dir.path(), "gap.csv", rows, "gyro_dph");
    common::bin()
        .args(["allan", &path])
        .assert()
        .code(1)
        .stderr(predicates::str::contains("2 gap(s)"));
    let split = common::json(&["allan", &path, "--gaps", "split", "--format", "json", "-q"]);
    assert_eq!(split["gaps"]["samples_used"].as_u64().unwrap(), 9990);
    let fill = common::json(&["allan", &path, "--gaps", "fill", "--format", "json", "-q"]);
    assert_eq!(fill["gaps"]["samples_used"].as_u64().unwrap(), 20_000);
    // Both white: ADEV at tau0 = N / sqrt(tau0); the gaps must not spread.
    let want = 60.0 * 0.05 / 0.1f64.sqrt();
    for doc in [&split, &fill] {
        let d = doc["points"][0]["dev"].as_f64().unwrap();
        assert!((d / want - 1.0).abs() < 0.03, "{d} vs {want}");
    }
}

#[test]
fn png_plot_and_csv_form() {
    let dir = tempfile::tempdir().unwrap();
    let y = gyro(5000, 0.05, 0.0, 1);
    let path = write_csv(
        dir.path(),
        "p.csv",
        y.iter().enumerate().map(|(k, v)| (k as f64 * 0.1, *v)),
        "gyro_dph",
    );
    // A raw log's metadata block before the header.
    let body = std::fs::read_to_string(&path).unwrap();
    std::fs::write(
        &path,
        format!("# gyrosurvey-log 1\n# latitude_deg = 61.2\n# well = A-1\n{body}"),
    )
    .unwrap();
    let png = dir.path().join("p.png");
    let out = common::bin()
        .args(["allan", &path, "--format", "csv", "--plot", png.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    // The input's metadata (without its kind line), what the columns are and their
    // rounding, then the header.
    let (meta, lines) = gyrosurvey::io::meta::read_metadata(&mut text.as_bytes(), "allan.csv").unwrap();
    assert_eq!(meta.kind, None, "{text}");
    for (k, v) in [
        ("latitude_deg", "61.2"),
        ("well", "A-1"),
        ("column", "gyro_dph"),
        ("kind", "oadev"),
        ("data", "rate"),
        ("dev_unit", "dph"),
        ("confidence", "0.683"),
    ] {
        assert_eq!(meta.get(k), Some(v), "{k}: {text}");
    }
    let tau0_s: f64 = meta.get("tau0_s").unwrap().parse().unwrap();
    assert!((tau0_s - 0.1).abs() < 1e-12, "{text}");
    assert!(meta.get("rounded").is_some_and(|r| r.contains("dev")), "{text}");
    let rows: Vec<&str> = text.lines().skip(lines as usize).collect();
    assert_eq!(rows[0], "tau_s,dev,ci_low,ci_high,n,edf,alpha", "{text}");
    // The rows are the JSON's points to the 7 digits the CSV keeps.
    let doc = common::json(&["allan", &path, "--format", "json", "-q"]);
    let points = doc["points"].as_array().unwrap();
    assert_eq!(rows.len() - 1, points.len());
    for (row, p) in rows[1..].iter().zip(points) {
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells[0].parse::<f64>().unwrap(), p["tau_s"].as_f64().unwrap(), "{row}");
        let (dev, want) = (cells[1].parse::<f64>().unwrap(), p["dev"].as_f64().unwrap());
        assert!((dev - want).abs() <= 5e-7 * want, "{row}: {want}");
    }
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.len() > 1000 && bytes.starts_with(b"\x89PNG\r\n\x1a\n"));
    common::bin().args(["allan", &path, "--plot", "x.gif"]).assert().code(1);
}

/// `--chi-square stable32` through the binary: the NBS14 1000-point rates (Stable32's
/// PHASE.DAT integrated) give Stable32's printed m = 1 limits to the printed digits, which
/// the exact quantiles miss by a few units of the 5th digit.
#[test]
fn stable32_chi_square_reproduces_the_printed_limits_through_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    let mut n: u64 = 1_234_567_890;
    let rates: Vec<f64> = (0..1000)
        .map(|_| {
            let y = n as f64 / 2_147_483_647.0;
            n = (16_807 * n) % 2_147_483_647;
            y
        })
        .collect();
    let file = write_csv(
        dir.path(),
        "nbs14.csv",
        rates.iter().enumerate().map(|(i, y)| (i as f64, *y)),
        "y",
    );
    let run = |chi: &str| {
        common::json(&[
            "allan",
            &file,
            "--column",
            "y",
            "--alpha",
            "0",
            "--taus",
            "1,2",
            "--chi-square",
            chi,
            "--format",
            "json",
        ])
    };
    // Stable32 1.60, PHASE.DAT, m = 1: min 2.8515e-01, max 2.9987e-01; m = 2: 1.9520e-01, 2.0738e-01.
    let printed = [(0.28515, 0.29987), (0.19520, 0.20738)];
    let stable = run("stable32");
    let exact = run("exact");
    let mut exact_off = 0.0f64;
    for (k, (lo, hi)) in printed.iter().enumerate() {
        let s = &stable["points"][k];
        let e = &exact["points"][k];
        for (key, want) in [("ci_low", lo), ("ci_high", hi)] {
            let got = s[key].as_f64().unwrap();
            assert!((got - want).abs() <= 1e-5, "m={} {key}: {got} vs printed {want}", k + 1);
            exact_off = exact_off.max((e[key].as_f64().unwrap() - want).abs());
        }
    }
    assert!(
        exact_off > 2e-5,
        "the exact quantiles should differ visibly: {exact_off}"
    );
}

/// Issue #13 item 6: on pure white noise (ARW 0.01 deg/sqrt(h), two hours at 100 Hz) the
/// `noise` section gave ARW 0.0066 and a bias instability and rate random walk the record
/// does not have. Now: ARW within 5 %, the other two null with an upper bound and a reason,
/// and `noise` agrees with `noise_terms`.
#[test]
fn white_noise_reports_its_arw_and_no_bias_instability_or_rate_random_walk() {
    let dir = tempfile::tempdir().unwrap();
    let (arw, dt) = (0.01, 0.01);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(952);
    let g = Normal::new(0.0, 1.0).unwrap();
    let sw = 60.0 * arw / f64::sqrt(dt);
    let rows = (0..720_000).map(|k| (k as f64 * dt, sw * g.sample(&mut rng)));
    let path = write_csv(dir.path(), "white.csv", rows, "gyro_dph");
    let doc = common::json(&["allan", &path, "--format", "json", "-q"]);
    let noise = &doc["noise"];
    let got = noise["arw_dprh"].as_f64().expect("ARW resolved");
    assert!((got / arw - 1.0).abs() < 0.05, "ARW {got} vs {arw}");
    for key in ["bias_instability_dph", "rrw_dph_rh"] {
        assert!(noise[key].is_null(), "{key} reported on white noise: {noise}");
        assert!(noise[format!("{key}_upper_bound")].is_number(), "{noise}");
        assert!(
            noise["notes"][key].as_str().unwrap().contains("not resolved"),
            "{noise}"
        );
    }
    let slope = doc["noise_terms"]["slope"].as_array().unwrap();
    for r in slope {
        let resolved = r["resolved"].as_bool().unwrap();
        match r["term"].as_str().unwrap() {
            "angle random walk" => assert!(resolved && (r["value"].as_f64().unwrap() - got).abs() < 1e-12),
            "bias instability" | "rate random walk" => assert!(!resolved, "{r}"),
            _ => {}
        }
    }
}

/// White noise plus a rate random walk: both read, no bias instability.
#[test]
fn white_plus_rate_random_walk_reads_both_and_no_bias_instability() {
    let dir = tempfile::tempdir().unwrap();
    let (arw, rrw) = (0.05, 5.0);
    let y = gyro(1_000_000, arw, rrw, 11);
    let path = write_csv(
        dir.path(),
        "wr.csv",
        y.iter().enumerate().map(|(k, v)| (k as f64 * 0.1, *v)),
        "gyro_dph",
    );
    let doc = common::json(&["allan", &path, "--format", "json", "-q"]);
    let noise = &doc["noise"];
    let got_arw = noise["arw_dprh"].as_f64().expect("ARW resolved");
    assert!((got_arw / arw - 1.0).abs() < 0.05, "ARW {got_arw} vs {arw}");
    let got_rrw = noise["rrw_dph_rh"].as_f64().expect("RRW resolved");
    assert!(got_rrw / rrw < 1.5 && rrw / got_rrw < 1.5, "RRW {got_rrw} vs {rrw}");
    assert!(noise["bias_instability_dph"].is_null(), "{noise}");
}
