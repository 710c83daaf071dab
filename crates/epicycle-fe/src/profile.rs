//! Involute spur-gear outlines in the transverse plane.
//!
//! An external gear (sun, planet) is the envelope of a standard basic rack: straight flanks
//! at the pressure angle generate the involute, and the rack's rounded tip (radius
//! `rho_f m`) generates the trochoidal root fillet. The fillet is computed as that envelope:
//! while the gear rolls on the rack's pitch line, the tip circle touches the gear where the
//! normal through the pitch point meets it.
//!
//! The internal ring cannot be cut by a rack (a shaper cutter cuts it); its tooth spaces
//! are the involute teeth of an external gear with the ring's tooth count, and its root
//! fillet is a smooth spline from the end of the involute (radius `r + h_a m`, as far as a
//! mating standard pinion's tip reaches) to the root circle. The ring's fillet barely
//! changes its stiffness: the ring is held on its outer surface.
//!
//! Conventions: lengths in metres, angles in radians, counter-clockwise positive. Tooth 0 of
//! an external gear is centred on the `+x` axis of the gear's own frame; tooth 0 of the ring
//! points inwards along `+x`. Profile shift is zero.

use std::f64::consts::PI;

/// Tooth proportions and the cutting rack, as multiples of the module.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RackForm {
    /// Addendum coefficient `h_a` (standard 1.0).
    pub addendum: f64,
    /// Dedendum coefficient `h_f` (standard 1.25).
    pub dedendum: f64,
    /// Tip radius of the cutting rack, `rho_f` (standard 0.38).
    pub tip_radius: f64,
}

impl Default for RackForm {
    fn default() -> Self {
        RackForm {
            addendum: 1.0,
            dedendum: 1.25,
            tip_radius: 0.38,
        }
    }
}

/// One curve of a gear outline, in the gear's frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Curve {
    /// A smooth interpolating spline through the points (first and last are its ends).
    Spline(Vec<[f64; 2]>),
    /// A circular arc about the gear centre from `start` to `end` (counter-clockwise
    /// when `end` has the larger angle).
    Arc {
        /// Radius, m.
        radius: f64,
        /// Start angle, rad.
        start: f64,
        /// End angle, rad.
        end: f64,
    },
}

impl Curve {
    /// First point.
    pub fn first(&self) -> [f64; 2] {
        match self {
            Curve::Spline(p) => p[0],
            Curve::Arc { radius, start, .. } => polar(*radius, *start),
        }
    }

    /// Last point.
    pub fn last(&self) -> [f64; 2] {
        match self {
            Curve::Spline(p) => p[p.len() - 1],
            Curve::Arc { radius, end, .. } => polar(*radius, *end),
        }
    }

    /// Points along the curve (for areas, plots and tests), `n` per spline segment or arc.
    pub fn sample(&self, n: usize) -> Vec<[f64; 2]> {
        match self {
            Curve::Spline(p) => p.clone(),
            Curve::Arc { radius, start, end } => (0..=n)
                .map(|k| polar(*radius, start + (end - start) * k as f64 / n as f64))
                .collect(),
        }
    }

    /// The curve rotated by `angle` about the gear centre.
    pub fn rotated(&self, angle: f64) -> Curve {
        match self {
            Curve::Spline(p) => Curve::Spline(p.iter().map(|q| rotate(*q, angle)).collect()),
            Curve::Arc { radius, start, end } => Curve::Arc {
                radius: *radius,
                start: start + angle,
                end: end + angle,
            },
        }
    }
}

/// The point at radius `r` and angle `theta`.
pub fn polar(r: f64, theta: f64) -> [f64; 2] {
    [r * theta.cos(), r * theta.sin()]
}

/// `p` rotated by `angle` about the origin.
pub fn rotate(p: [f64; 2], angle: f64) -> [f64; 2] {
    let (s, c) = angle.sin_cos();
    [c * p[0] - s * p[1], s * p[0] + c * p[1]]
}

/// The involute function `tan a - a`.
pub fn inv(a: f64) -> f64 {
    a.tan() - a
}

/// Why an outline cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProfileError {
    /// The rack's fillet cuts into the involute (too few teeth for zero profile shift).
    #[error("{teeth} teeth undercut with a standard rack at this pressure angle (the involute would start at {form_mm:.3} mm, inside the base circle {base_mm:.3} mm); use more teeth")]
    Undercut {
        /// Tooth count.
        teeth: u32,
        /// Radius where the fillet meets the flank, mm.
        form_mm: f64,
        /// Base radius, mm.
        base_mm: f64,
    },
    /// The tooth tip comes to a point (or beyond) before the tip circle.
    #[error("{teeth} teeth: the tooth is pointed below the tip circle")]
    Pointed {
        /// Tooth count.
        teeth: u32,
    },
    /// The ring's tip circle lies inside its base circle, where no involute exists.
    #[error("a ring of {teeth} teeth has its tip circle inside the base circle; use more teeth")]
    RingTipInsideBase {
        /// Tooth count.
        teeth: u32,
    },
}

/// A closed gear outline: the curves in order, counter-clockwise, each starting where the
/// previous one ends.
#[derive(Debug, Clone, PartialEq)]
pub struct Outline {
    /// The curves.
    pub curves: Vec<Curve>,
    /// Radius where the involute meets the fillet, m.
    pub form_radius: f64,
    /// Tip radius, m.
    pub tip_radius: f64,
    /// Root radius, m.
    pub root_radius: f64,
}

impl Outline {
    /// Points around the outline (closed: the last point is not repeated).
    pub fn polygon(&self, arc_points: usize) -> Vec<[f64; 2]> {
        let mut pts = Vec::new();
        for c in &self.curves {
            let s = c.sample(arc_points);
            pts.extend_from_slice(&s[..s.len() - 1]);
        }
        pts
    }
}

/// The curves of one tooth repeated round the gear, tooth `t` turned by `t` pitches.
fn repeat(one: &[Curve], teeth: u32) -> Vec<Curve> {
    let pitch = 2.0 * PI / f64::from(teeth);
    (0..teeth)
        .flat_map(|t| one.iter().map(move |c| c.rotated(pitch * f64::from(t))))
        .collect()
}

/// Area and polar second moment `integral (x^2 + y^2) dA` of a polygon (counter-clockwise).
pub fn polygon_area_and_polar_moment(p: &[[f64; 2]]) -> (f64, f64) {
    let (mut area, mut j) = (0.0, 0.0);
    for i in 0..p.len() {
        let [x0, y0] = p[i];
        let [x1, y1] = p[(i + 1) % p.len()];
        let cross = x0 * y1 - x1 * y0;
        area += cross / 2.0;
        j += cross * (x0 * x0 + x0 * x1 + x1 * x1 + y0 * y0 + y0 * y1 + y1 * y1) / 12.0;
    }
    (area, j)
}

/// Radius where a rack-cut external gear's involute begins (the rack flank's lowest
/// straight point generates it): `sqrt(r_b^2 + (r sin a - d / sin a)^2)` with
/// `d = (h_f - x) m - rho_f m (1 - sin a)`; `None` when the gear is undercut.
pub fn form_radius(teeth: u32, module: f64, alpha: f64, shift: f64, rack: RackForm) -> Option<f64> {
    let r = module * f64::from(teeth) / 2.0;
    let depth = (rack.dedendum - shift) * module - rack.tip_radius * module * (1.0 - alpha.sin());
    let l = r * alpha.sin() - depth / alpha.sin();
    (l >= 0.0).then(|| ((r * alpha.cos()).powi(2) + l * l).sqrt())
}

/// Half the angular tooth thickness of an external involute tooth with profile shift `x`
/// at radius `rho`: `(pi / 2 + 2 x tan(alpha)) / Z + inv(alpha) - inv(alpha_rho)`,
/// `cos(alpha_rho) = r_b / rho`.
/// `base` is the base radius `m Z cos(alpha) / 2`.
pub fn half_angle(teeth: u32, alpha: f64, shift: f64, base: f64, rho: f64) -> f64 {
    let z = f64::from(teeth);
    let a_rho = (base / rho).min(1.0).acos();
    (PI / 2.0 + 2.0 * shift * alpha.tan()) / z + inv(alpha) - inv(a_rho)
}

/// Points of an involute flank (polar angle `+half_angle`) from `r0` to `r1`.
fn involute_points(
    teeth: u32,
    alpha: f64,
    shift: f64,
    base: f64,
    r0: f64,
    r1: f64,
    n: usize,
) -> Vec<[f64; 2]> {
    (0..=n)
        .map(|k| {
            // Points evenly spaced in roll angle, denser near the base circle.
            let t0 = ((r0 / base).powi(2) - 1.0).max(0.0).sqrt();
            let t1 = ((r1 / base).powi(2) - 1.0).max(0.0).sqrt();
            let t = t0 + (t1 - t0) * k as f64 / n as f64;
            let rho = base * (1.0 + t * t).sqrt();
            polar(rho, half_angle(teeth, alpha, shift, base, rho))
        })
        .collect()
}

/// The rack-generated fillet on the `+` side of the tooth space centred at angle `pi / Z`
/// (that is, below the left flank of tooth 0), from the root circle up to the involute.
/// Returns points in tooth-0 coordinates ordered from the involute down to the root.
fn rack_fillet(
    teeth: u32,
    module: f64,
    alpha: f64,
    shift: f64,
    rack: RackForm,
    n: usize,
) -> Vec<[f64; 2]> {
    let z = f64::from(teeth);
    let r = module * z / 2.0;
    let rho = rack.tip_radius * module;
    // Rack frame: the gear's pitch circle rolls on y = 0; the rack's datum line (where its
    // tooth is half a pitch thick) lies at y = x m; the rack tooth is centred on x = 0 and
    // points down (-y); the gear is below it with its centre at (s, -r), turned
    // counter-clockwise by s / r.
    let yc = shift * module - (rack.dedendum * module - rho);
    let xc = PI * module / 4.0 + (yc - shift * module) * alpha.tan() - rho / alpha.cos();
    let s0 = xc + yc / alpha.tan();
    let mut pts = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let s = s0 + (xc - s0) * k as f64 / n as f64;
        let (ux, uy) = (s - xc, -yc);
        let norm = (ux * ux + uy * uy).sqrt();
        let tp = [xc - rho * ux / norm, yc - rho * uy / norm];
        let rel = [tp[0] - s, tp[1] + r];
        // Into the gear frame (space centred on +y), then turn so the space is centred at
        // angle pi / Z with tooth 0 on +x.
        let g = rotate(rel, -s / r);
        pts.push(rotate(g, PI / z - PI / 2.0));
    }
    pts
}

/// The outline of an external gear with `teeth` teeth and profile shift `shift` (in
/// modules), tooth 0 centred on `+x`. `back_thinning` (modules of arc on the reference
/// circle) turns every tooth's clockwise-facing flank and its fillet towards the tooth's
/// centre: backlash on that flank alone, the counter-clockwise-facing (drive) flank kept.
pub fn external(
    teeth: u32,
    module: f64,
    alpha: f64,
    shift: f64,
    rack: RackForm,
    back_thinning: f64,
) -> Result<Outline, ProfileError> {
    let z = f64::from(teeth);
    let r = module * z / 2.0;
    let base = r * alpha.cos();
    let tip = r + (rack.addendum + shift) * module;
    let root = r - (rack.dedendum - shift) * module;
    // Fillet on the left side of tooth 0, from the involute (first) to the root (last).
    let fillet = rack_fillet(teeth, module, alpha, shift, rack, 12);
    let form = fillet[0][0].hypot(fillet[0][1]);
    // The rack flank's lowest straight point generates the involute only where the line of
    // action has not yet reached the base circle's tangent point: otherwise the trochoid
    // cuts the flank (undercut).
    let depth = (rack.dedendum - shift) * module - rack.tip_radius * module * (1.0 - alpha.sin());
    if r * alpha.sin() < depth / alpha.sin() {
        return Err(ProfileError::Undercut {
            teeth,
            form_mm: form * 1e3,
            base_mm: base * 1e3,
        });
    }
    let tip_half = half_angle(teeth, alpha, shift, base, tip);
    // The back flank's turn towards the tooth centre.
    let thin = 2.0 * back_thinning / z;
    if tip_half - 0.5 * thin <= 0.0 {
        return Err(ProfileError::Pointed { teeth });
    }
    let mut left_flank = involute_points(teeth, alpha, shift, base, form, tip, 10);
    // The flank starts exactly where the fillet ends.
    left_flank[0] = fillet[0];
    let mirror = |p: &[f64; 2]| rotate([p[0], -p[1]], thin);
    let right_flank: Vec<[f64; 2]> = left_flank.iter().map(mirror).collect();
    let right_fillet: Vec<[f64; 2]> = fillet.iter().map(mirror).collect();
    let root_end = fillet[fillet.len() - 1];
    let root_angle = root_end[1].atan2(root_end[0]);
    let pitch = 2.0 * PI / z;
    // Counter-clockwise around tooth 0: right fillet (root -> involute), right flank up,
    // tip arc, left flank down, left fillet down to the root, root arc to the next tooth.
    let one = [
        Curve::Spline(right_fillet.iter().rev().cloned().collect()),
        Curve::Spline(right_flank),
        Curve::Arc {
            radius: tip,
            start: -tip_half + thin,
            end: tip_half,
        },
        Curve::Spline(left_flank.into_iter().rev().collect()),
        Curve::Spline(fillet),
        Curve::Arc {
            radius: root,
            start: root_angle,
            end: pitch - root_angle + thin,
        },
    ];
    let curves = repeat(&one, teeth);
    Ok(Outline {
        curves,
        form_radius: form,
        tip_radius: tip,
        root_radius: root,
    })
}

/// The inner outline of an internal ring with `teeth` teeth and profile shift `shift` (in
/// modules; positive moves the profile outwards, widening the tooth spaces), tooth 0
/// pointing inwards along `+x` (counter-clockwise); its tip circle `tip_shortening`
/// modules further out than the standard tooth's; `back_thinning` as in [`external`], on the
/// ring's teeth.
pub fn internal(
    teeth: u32,
    module: f64,
    alpha: f64,
    shift: f64,
    rack: RackForm,
    tip_shortening: f64,
    back_thinning: f64,
) -> Result<Outline, ProfileError> {
    let z = f64::from(teeth);
    let r = module * z / 2.0;
    let base = r * alpha.cos();
    let tip = r - (rack.addendum - shift - tip_shortening) * module;
    let root = r + (rack.dedendum + shift) * module;
    if tip <= base {
        return Err(ProfileError::RingTipInsideBase { teeth });
    }
    let pitch = 2.0 * PI / z;
    // The ring's tooth space at rho is the tooth of an external Z-tooth gear with the same
    // shift there.
    let tooth_half = |rho: f64| pitch / 2.0 - half_angle(teeth, alpha, shift, base, rho);
    let flank_end = r + (rack.addendum + shift) * module;
    let n = 10;
    // Left flank of ring tooth 0 (positive angles), from the tip outwards.
    let left: Vec<[f64; 2]> = (0..=n)
        .map(|k| {
            let rho = tip + (flank_end - tip) * k as f64 / n as f64;
            polar(rho, tooth_half(rho))
        })
        .collect();
    let end_angle = tooth_half(flank_end);
    let space_half = pitch / 2.0 - end_angle;
    let delta = (rack.tip_radius * module / root).min(0.8 * space_half);
    let fillet = vec![
        polar(flank_end, end_angle),
        polar(
            flank_end + 0.6 * (root - flank_end),
            end_angle + 0.35 * delta,
        ),
        polar(root, end_angle + delta),
    ];
    let tip_half = tooth_half(tip);
    let thin = 2.0 * back_thinning / z;
    if tip_half - 0.5 * thin <= 0.0 {
        return Err(ProfileError::Pointed { teeth });
    }
    let mirror = |p: &[f64; 2]| rotate([p[0], -p[1]], thin);
    // Counter-clockwise (increasing angle) along the inner outline of the annulus:
    // right flank from the root towards the tip, tip arc, left flank out, fillet, root.
    let right_fillet: Vec<[f64; 2]> = fillet.iter().rev().map(mirror).collect();
    let right: Vec<[f64; 2]> = left.iter().rev().map(mirror).collect();
    let one = [
        Curve::Spline(right_fillet),
        Curve::Spline(right),
        Curve::Arc {
            radius: tip,
            start: -tip_half + thin,
            end: tip_half,
        },
        Curve::Spline(left),
        Curve::Spline(fillet),
        Curve::Arc {
            radius: root,
            start: end_angle + delta,
            end: pitch - end_angle - delta + thin,
        },
    ];
    let curves = repeat(&one, teeth);
    Ok(Outline {
        curves,
        form_radius: flank_end,
        tip_radius: tip,
        root_radius: root,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
        (a[0] - b[0]).hypot(a[1] - b[1])
    }

    fn check_closed(o: &Outline) {
        let n = o.curves.len();
        for i in 0..n {
            let gap = dist(o.curves[i].last(), o.curves[(i + 1) % n].first());
            assert!(gap < 1e-12, "curve {i} ends {gap} m from the next");
        }
    }

    #[test]
    fn back_thinning_turns_only_the_clockwise_facing_flank() {
        let (m, a) = (2e-3, 20f64.to_radians());
        let j = 0.04;
        for (full, thin, z) in [
            (
                external(23, m, a, 0.1, RackForm::default(), 0.0).unwrap(),
                external(23, m, a, 0.1, RackForm::default(), j).unwrap(),
                23.0,
            ),
            (
                internal(73, m, a, -0.2, RackForm::default(), 0.05, 0.0).unwrap(),
                internal(73, m, a, -0.2, RackForm::default(), 0.05, j).unwrap(),
                73.0,
            ),
        ] {
            check_closed(&thin);
            // Per tooth: right fillet, right flank, tip arc, left flank, left fillet, root.
            let angle = |p: [f64; 2]| p[1].atan2(p[0]);
            for k in 0..6 {
                let (c0, c1) = (&full.curves[k], &thin.curves[k]);
                let turn = angle(c1.first()) - angle(c0.first());
                let want = match k {
                    0 | 1 => 2.0 * j / z,
                    2 => 2.0 * j / z,
                    _ => 0.0,
                };
                assert!(
                    (turn - want).abs() < 1e-12,
                    "curve {k}: turned {turn}, not {want}"
                );
            }
            assert_eq!(full.tip_radius, thin.tip_radius);
        }
    }

    #[test]
    fn external_outline_is_closed_and_has_standard_thickness() {
        let (m, a) = (2e-3, 20f64.to_radians());
        let o = external(23, m, a, 0.0, RackForm::default(), 0.0).unwrap();
        check_closed(&o);
        assert_eq!(o.curves.len(), 6 * 23);
        // Tooth thickness on the pitch circle is half the circular pitch.
        let r = m * 23.0 / 2.0;
        let s = 2.0 * r * half_angle(23, a, 0.0, r * a.cos(), r);
        assert!((s - PI * m / 2.0).abs() < 1e-15);
        assert!((o.tip_radius - (r + m)).abs() < 1e-15);
        assert!((o.root_radius - (r - 1.25 * m)).abs() < 1e-15);
    }

    #[test]
    fn rack_fillet_meets_the_involute_and_the_root() {
        let (m, a, z) = (2e-3, 20f64.to_radians(), 24u32);
        let rack = RackForm::default();
        for x in [0.0, 0.3, -0.2] {
            let f = rack_fillet(z, m, a, x, rack, 40);
            let r = m * f64::from(z) / 2.0;
            let base = r * a.cos();
            // Top end lies on the involute: its polar angle is the involute's at its radius.
            let top = f[0];
            let rho = top[0].hypot(top[1]);
            let angle = top[1].atan2(top[0]);
            assert!(
                (angle - half_angle(z, a, x, base, rho)).abs() < 1e-9,
                "x {x}: {angle}"
            );
            // Known form radius: the rack flank's lowest straight point (depth
            // h_f m - rho (1 - sin a) - x m below the rolling line) generates the involute
            // at sqrt(r_b^2 + (r sin a - depth / sin a)^2).
            let depth = rack.dedendum * m - rack.tip_radius * m * (1.0 - a.sin()) - x * m;
            let want = (base * base + (r * a.sin() - depth / a.sin()).powi(2)).sqrt();
            assert!((rho - want).abs() < 1e-12, "x {x}: {rho} vs {want}");
            // Bottom end on the root circle, on the space's side of the tooth.
            let bottom = f[f.len() - 1];
            assert!((bottom[0].hypot(bottom[1]) - (r - (1.25 - x) * m)).abs() < 1e-12);
            assert!(bottom[1].atan2(bottom[0]) < PI / f64::from(z));
            // Radii decrease monotonically from the involute to the root (no loop).
            for w in f.windows(2) {
                assert!(w[1][0].hypot(w[1][1]) <= w[0][0].hypot(w[0][1]) + 1e-15);
            }
        }
    }

    #[test]
    fn too_few_teeth_undercut() {
        let e = external(12, 2e-3, 20f64.to_radians(), 0.0, RackForm::default(), 0.0).unwrap_err();
        assert!(matches!(e, ProfileError::Undercut { teeth: 12, .. }), "{e}");
    }

    #[test]
    fn ring_outline_is_closed_and_leaves_room_for_a_tooth() {
        let (m, a) = (2e-3, 20f64.to_radians());
        let o = internal(71, m, a, 0.0, RackForm::default(), 0.0, 0.0).unwrap();
        check_closed(&o);
        let o = internal(73, m, a, -0.2, RackForm::default(), 0.0, 0.0).unwrap();
        check_closed(&o);
        // The ring's space at the pitch circle equals an external tooth's thickness.
        let r = m * 71.0 / 2.0;
        let space = 2.0 * PI / 71.0 - 2.0 * (PI / 71.0 - half_angle(71, a, 0.0, r * a.cos(), r));
        assert!((space * r - PI * m / 2.0).abs() < 1e-15);
    }

    #[test]
    fn polygon_moments_of_a_square_and_a_disc() {
        let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let (a, j) = polygon_area_and_polar_moment(&sq);
        assert!((a - 1.0).abs() < 1e-15);
        assert!((j - 2.0 / 3.0).abs() < 1e-15);
        let disc: Vec<[f64; 2]> = (0..4000)
            .map(|k| polar(0.5, 2.0 * PI * k as f64 / 4000.0))
            .collect();
        let (a, j) = polygon_area_and_polar_moment(&disc);
        assert!((a - PI * 0.25).abs() < 1e-6);
        assert!((j - PI * 0.5f64.powi(4) / 2.0).abs() < 1e-6);
    }
}
