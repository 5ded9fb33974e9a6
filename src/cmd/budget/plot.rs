//! `budget ... --plot FILE.svg|png`: the budget's sigmas against measured depth.
//!
//! - the covariance form (`--stations FILE --model MODEL`): the ellipse's semi-major and
//!   semi-minor axes (1 sigma, or at `--confidence`) and sigma TVD;
//! - the per-station forms (`--stations FILE`, `budget LOG`): sigma azimuth and sigma
//!   inclination (and sigma heading where a station is vertical).
//!
//! The plot is drawn from the form's own JSON answer (the docs/CLI.md keys), kept from the
//! one computation: the forms need no plotting code, and the plot shows exactly the numbers
//! the command prints. `--sweep`, `--write-model` and `--monte-carlo` have no
//! plot.

use super::Args;
use crate::io::plot::{check_extension, plot_against_depth, DepthPlot};
use anyhow::{bail, Context, Result};
use serde_json::Value;
use std::path::Path;

/// Refuses a plot the options cannot have, before any work (the files it must not
/// replace are the command's [`crate::io::output::Guard`]'s).
pub fn check(args: &Args, plot: &Path) -> Result<()> {
    check_extension(plot)?;
    let form = if args.monte_carlo.is_some() {
        Some("--monte-carlo")
    } else if args.sweep {
        Some("--sweep")
    } else if args.write_model.is_some() {
        Some("--write-model")
    } else {
        None
    };
    if let Some(form) = form {
        bail!("--plot draws sigma against depth: it is not available with {form}");
    }
    Ok(())
}

/// Draws the form's JSON answer `doc` to `plot`, naming the well and the latitude.
pub fn draw(args: &Args, doc: &Value, plot: &Path) -> Result<()> {
    let mut p = depth_plot(doc)?;
    p.subtitle = Some(subtitle(args, doc)?);
    Ok(plot_against_depth(plot, &p)?)
}

/// The line under the title: the well (the input's `# well =`, else the input as the user
/// named it) and the latitude the budget used (none stated when the answer has none).
fn subtitle(args: &Args, doc: &Value) -> Result<String> {
    let input = args.stations.as_ref().or(args.log.as_ref());
    let mut parts = Vec::new();
    if let Some(path) = input {
        let file = path.display().to_string();
        let reader = crate::io::text::open(path).with_context(|| format!("cannot open {file}"))?;
        let (meta, _) = crate::io::meta::read_metadata(&mut std::io::BufReader::new(reader), &file)?;
        match crate::io::export::WellInfo::from_metadata(&meta).well {
            Some(well) => parts.push(format!("well {well} ({file})")),
            None => parts.push(file),
        }
    }
    if let Some(lat) = doc["latitude_deg"].as_f64() {
        parts.push(format!("latitude {} deg", crate::io::number::plain(lat)));
    }
    Ok(parts.join(", "))
}

/// The series of a budget's JSON answer: the covariance form's when it has ellipse keys,
/// else the per-station form's.
fn depth_plot(doc: &Value) -> Result<DepthPlot> {
    let stations = doc["stations"].as_array().map_or(&[][..], Vec::as_slice);
    let unit = match stations.first() {
        Some(s) if s.get("md_ft").is_some() => "ft",
        _ => "m",
    };
    let md_key = format!("md_{unit}");
    let series = |key: &str, name: &str| -> (String, Vec<(f64, f64)>) {
        let points = stations
            .iter()
            .map(|s| {
                let x = |k: &str| s.get(k).and_then(Value::as_f64).unwrap_or(f64::NAN);
                (x(&md_key), x(key))
            })
            .collect();
        (name.to_string(), points)
    };
    let has = |key: &str| stations.iter().any(|s| s.get(key).is_some_and(Value::is_number));
    let depth_label = format!("measured depth ({unit})");
    if has(&format!("ellipse_major_{unit}")) {
        let level = match doc["confidence"].as_f64() {
            Some(p) => format!("{:.1} %", 100.0 * p),
            None => "1 sigma".to_string(),
        };
        let model = doc["model"].as_str().unwrap_or("?");
        Ok(DepthPlot {
            title: format!("position uncertainty, model {model}"),
            subtitle: None,
            depth_label,
            y_label: format!("uncertainty ({unit})"),
            series: vec![
                series(
                    &format!("ellipse_major_{unit}"),
                    &format!("ellipse semi-major ({level})"),
                ),
                series(
                    &format!("ellipse_minor_{unit}"),
                    &format!("ellipse semi-minor ({level})"),
                ),
                series(&format!("sigma_tvd_{unit}"), "sigma TVD (1 sigma)"),
            ],
        })
    } else {
        let file = doc["file"].as_str().unwrap_or("");
        let method = doc["method"].as_str().unwrap_or("?");
        let mut v = vec![
            series("sigma_azimuth_deg", "sigma azimuth"),
            series("sigma_inclination_deg", "sigma inclination"),
        ];
        if has("sigma_heading_deg") {
            v.push(series("sigma_heading_deg", "sigma heading (vertical stations)"));
        }
        Ok(DepthPlot {
            title: format!("{file}: station sigmas (1 sigma), method {method}"),
            subtitle: None,
            depth_label,
            y_label: "sigma (deg)".to_string(),
            series: v,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_form_is_read_from_its_keys() {
        let cov = serde_json::json!({"model": "m", "confidence": null, "stations": [
            {"md_ft": 0.0, "sigma_tvd_ft": 0.0, "ellipse_major_ft": 0.0, "ellipse_minor_ft": 0.0},
            {"md_ft": 100.0, "sigma_tvd_ft": 1.0, "ellipse_major_ft": 3.0, "ellipse_minor_ft": 2.0}]});
        let p = depth_plot(&cov).unwrap();
        assert_eq!(p.depth_label, "measured depth (ft)");
        assert_eq!(p.series.len(), 3);
        assert_eq!(p.series[0].1[1], (100.0, 3.0));
        let station = serde_json::json!({"file": "f", "method": "lsq", "stations": [
            {"md_m": 10.0, "sigma_azimuth_deg": null, "sigma_inclination_deg": 0.01, "sigma_heading_deg": 0.5}]});
        let p = depth_plot(&station).unwrap();
        assert_eq!(p.series.len(), 3);
        assert!(p.series[0].1[0].1.is_nan());
        assert_eq!(p.series[1].1[0], (10.0, 0.01));
    }
}
