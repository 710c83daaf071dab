//! Computed order tracking: a signal resampled at uniform steps of a shaft's angle.

/// A signal on a uniform angle grid.
#[derive(Debug, Clone, PartialEq)]
pub struct AngleGrid {
    /// Angle of the first grid point, revolutions (a whole multiple of `1 / spr`).
    pub first: f64,
    /// Samples per revolution.
    pub spr: usize,
    /// The resampled values, at `first + j / spr`.
    pub values: Vec<f64>,
    /// The (fractional) time-sample index of each grid point, relative to the first
    /// sample of the input.
    pub sample_pos: Vec<f64>,
}

/// `x` (one value per time sample, with shaft angle `revs[i]` in revolutions, strictly
/// increasing) resampled at every whole multiple of `1 / spr` revolutions inside the
/// angle range.
///
/// The instant of each grid angle is found by inverse linear interpolation of the angle
/// between the two samples around it, and `x` is read there by cubic (Catmull-Rom)
/// interpolation. The grid must be no coarser than the time samples where the signal has
/// content to keep: the caller low-passes first where it is not (the diagnosis chooses
/// `spr` so that it is). Cubic interpolation of a tone at `f` sampled at `fs` loses about
/// `(pi f / fs)^4 / 6` of its amplitude... less than 0.1 % at `fs = 10 f`.
pub fn to_angle(x: &[f64], revs: &[f64], spr: usize) -> AngleGrid {
    let n = x.len().min(revs.len());
    let spr_f = spr as f64;
    if n < 2 || spr == 0 {
        return AngleGrid {
            first: revs.first().copied().unwrap_or(0.0),
            spr,
            values: Vec::new(),
            sample_pos: Vec::new(),
        };
    }
    let j0 = (revs[0] * spr_f).ceil() as i64;
    let j1 = (revs[n - 1] * spr_f).floor() as i64;
    let count = (j1 - j0 + 1).max(0) as usize;
    let mut values = Vec::with_capacity(count);
    let mut sample_pos = Vec::with_capacity(count);
    let mut i = 0usize;
    let at = |p: f64| -> f64 {
        let k = (p.floor() as usize).min(n - 2);
        let t = p - k as f64;
        let xm1 = x[k.saturating_sub(1)];
        let x0 = x[k];
        let x1 = x[k + 1];
        let x2 = x[(k + 2).min(n - 1)];
        // Catmull-Rom.
        x0 + 0.5
            * t
            * (x1 - xm1
                + t * (2.0 * xm1 - 5.0 * x0 + 4.0 * x1 - x2 + t * (3.0 * (x0 - x1) + x2 - xm1)))
    };
    for j in 0..count {
        let a = (j0 + j as i64) as f64 / spr_f;
        while i + 2 < n && revs[i + 1] < a {
            i += 1;
        }
        let (a0, a1) = (revs[i], revs[i + 1]);
        let t = if a1 > a0 {
            ((a - a0) / (a1 - a0)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let p = i as f64 + t;
        sample_pos.push(p);
        values.push(at(p));
    }
    AngleGrid {
        first: j0 as f64 / spr_f,
        spr,
        values,
        sample_pos,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_order_locked_tone_under_a_run_up_resamples_to_a_pure_order() {
        // Shaft speed rising linearly from 20 to 30 rev/s over 2 s; a tone at order 7.
        let fs = 20_000.0;
        let len = 40_000;
        let revs: Vec<f64> = (0..len)
            .map(|i| {
                let t = i as f64 / fs;
                20.0 * t + 2.5 * t * t
            })
            .collect();
        let x: Vec<f64> = revs
            .iter()
            .map(|r| (std::f64::consts::TAU * 7.0 * r).cos())
            .collect();
        let g = to_angle(&x, &revs, 64);
        assert!(g.values.len() > 64 * 40);
        let worst = g
            .values
            .iter()
            .enumerate()
            .map(|(j, v)| {
                let a = g.first + j as f64 / 64.0;
                (v - (std::f64::consts::TAU * 7.0 * a).cos()).abs()
            })
            .fold(0.0, f64::max);
        // 7 x 30 = 210 Hz at 20 kHz: cubic interpolation error far below 1e-4.
        assert!(worst < 1e-4, "{worst}");
    }
}
