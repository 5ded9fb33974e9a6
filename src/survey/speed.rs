//! How fast a continuous run went, measured from the log's depth against time in the
//! pass that processes it.

/// How fast a continuous run went, from the log's depth against time.
///
/// # Units
/// Metres, seconds, m/s; `start_t_s` is the log's time of the first moving window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Running {
    /// Depth travelled while moving over the time spent moving.
    pub mean_mps: f64,
    /// The fastest window.
    pub max_mps: f64,
    pub moving_s: f64,
    pub distance_m: f64,
    pub start_t_s: f64,
}

/// Accumulates `(t, depth)` samples into windows of [`SpeedMeter::WINDOW_S`] and measures
/// the running speed over the windows where the probe moves (faster than
/// [`SpeedMeter::MOVING_MPS`]): the stations at rest and the winch's stops do not count.
/// A window's speed is its depth change over its time span, so encoder steps and noise
/// within it average out.
#[derive(Debug, Clone, Default)]
pub struct SpeedMeter {
    window: Option<(f64, f64, f64, f64)>,
    distance_m: f64,
    moving_s: f64,
    max_mps: f64,
    start_t_s: Option<f64>,
}

impl SpeedMeter {
    /// Window length, s.
    pub const WINDOW_S: f64 = 2.0;
    /// Below this a window is at rest, m/s.
    pub const MOVING_MPS: f64 = 0.02;

    /// One sample: time (s, increasing) and depth (m). Non-finite values are skipped.
    pub fn push(&mut self, t_s: f64, depth_m: f64) {
        if !(t_s.is_finite() && depth_m.is_finite()) {
            return;
        }
        match self.window {
            None => self.window = Some((t_s, depth_m, t_s, depth_m)),
            Some((t0, d0, _, _)) if t_s - t0 >= Self::WINDOW_S => {
                self.close(t0, d0, t_s, depth_m);
                self.window = Some((t_s, depth_m, t_s, depth_m));
            }
            Some((t0, d0, _, _)) => self.window = Some((t0, d0, t_s, depth_m)),
        }
    }

    fn close(&mut self, t0: f64, d0: f64, t1: f64, d1: f64) {
        let dt = t1 - t0;
        if dt <= 0.0 {
            return;
        }
        let v = (d1 - d0).abs() / dt;
        if v > Self::MOVING_MPS {
            self.distance_m += (d1 - d0).abs();
            self.moving_s += dt;
            self.max_mps = self.max_mps.max(v);
            self.start_t_s.get_or_insert(t0);
        }
    }

    /// The run's speeds; None when the probe never moved.
    pub fn finish(mut self) -> Option<Running> {
        if let Some((t0, d0, t1, d1)) = self.window.take() {
            self.close(t0, d0, t1, d1);
        }
        Some(Running {
            mean_mps: self.distance_m / self.moving_s,
            max_mps: self.max_mps,
            moving_s: self.moving_s,
            distance_m: self.distance_m,
            start_t_s: self.start_t_s?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_of_a_run_between_rests() {
        // 100 s at rest, 300 m at 1.5 m/s, 50 s at rest, then 100 m back up at 0.5 m/s.
        let mut m = SpeedMeter::default();
        let mut t = 0.0;
        let dt = 0.05;
        let mut depth = 250.0;
        let mut push = |secs: f64, v: f64, m: &mut SpeedMeter| {
            for _ in 0..(secs / dt).round() as usize {
                m.push(t, depth);
                t += dt;
                depth += v * dt;
            }
        };
        push(100.0, 0.0, &mut m);
        push(200.0, 1.5, &mut m);
        push(50.0, 0.0, &mut m);
        push(200.0, -0.5, &mut m);
        let r = m.finish().unwrap();
        // Windows that straddle a start or stop count at their own mean speed.
        assert!((r.distance_m - 400.0).abs() < 2.0, "{r:?}");
        assert!((r.moving_s - 400.0).abs() < 5.0, "{r:?}");
        assert!((r.mean_mps - 1.0).abs() < 0.02, "{r:?}");
        assert!((r.max_mps - 1.5).abs() < 1e-6, "{r:?}");
        assert!((r.start_t_s - 100.0).abs() <= SpeedMeter::WINDOW_S, "{r:?}");
    }

    #[test]
    fn a_probe_at_rest_has_no_run() {
        let mut m = SpeedMeter::default();
        for i in 0..1000 {
            m.push(f64::from(i) * 0.1, 250.0 + 1e-4 * f64::from(i % 3));
        }
        m.push(f64::NAN, 1.0);
        assert_eq!(m.finish(), None);
    }
}
