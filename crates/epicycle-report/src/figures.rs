//! The report's figures: plot descriptions built from the results, drawn to SVG and PNG.

use std::collections::BTreeMap;

use epicycle_core::frequencies::campbell::TargetKind;
use epicycle_core::frequencies::{self, ring_mesh_family};
use epicycle_core::model::Component;

use crate::compute::Results;
use crate::plot::{tick, BarPlot, Disc, Heatmap, Label, Mark, ModeShape, Plot, Series, XyPlot};
use crate::{Figure, ReportError, Settings};

const WIDE: (u32, u32) = (920, 440);
const SQUARE: (u32, u32) = (440, 440);

fn figure(
    name: &str,
    title: &str,
    caption: String,
    plot: Plot,
    size: (u32, u32),
) -> Result<Figure, ReportError> {
    let err = |why: String| ReportError::Figure {
        name: name.into(),
        why,
    };
    Ok(Figure {
        name: name.into(),
        title: title.into(),
        caption,
        svg: plot.svg(size).map_err(err)?,
        png: plot.png(size).map_err(err)?,
    })
}

/// Every figure, in the order of the page.
pub fn all(r: &Results, s: &Settings) -> Result<Vec<Figure>, ReportError> {
    let mut out = Vec::new();
    if let Some((source, d)) = &s.diagnosis {
        for (name, plot) in crate::diagnosis::figures(d) {
            let title = match &plot {
                Plot::Xy(p) => p.title.clone(),
                Plot::Heat(h) => h.title.clone(),
                _ => name.clone(),
            };
            out.push(figure(
                &format!("diagnosis-{name}"),
                &title,
                format!("The diagnosis of {source}: {title}."),
                plot,
                WIDE,
            )?);
        }
    }
    for (name, title, caption, plot) in mode_shapes(r) {
        out.push(figure(&name, &title, caption, Plot::Shape(plot), SQUARE)?);
    }
    for (name, title, caption, plot) in energy(r) {
        out.push(figure(&name, &title, caption, Plot::Bars(plot), WIDE)?);
    }
    let (title, caption, plot, (t0, t1)) = stiffness(r);
    let mut detail = plot.clone();
    detail.title = format!("Detail: mesh periods {t0:.0} to {t1:.0}");
    detail.x_range = Some((t0, t1));
    for s in &mut detail.series {
        s.points.retain(|p| p.0 >= t0 && p.0 <= t1);
    }
    out.push(figure(
        "mesh-stiffness",
        &title,
        caption,
        Plot::Xy(plot),
        WIDE,
    )?);
    out.push(figure(
        "mesh-stiffness-detail",
        "Mesh stiffness, detail",
        format!(
            "The same mesh stiffness over mesh periods {t0:.1} to {t1:.1}, around the first \
             contact of the damaged tooth: the rectangular waveform's switches between one and \
             two tooth pairs, and the damaged window."
        ),
        Plot::Xy(detail),
        WIDE,
    )?);
    if let Some((caption, plot)) = tooth_damage(r) {
        out.push(figure(
            "mesh-stiffness-geometry",
            "Mesh stiffness from the tooth geometry, with a crack and a spall",
            caption,
            Plot::Xy(plot),
            WIDE,
        )?);
    }
    let (title, caption, plot) = resonances(r);
    out.push(figure("resonances", &title, caption, Plot::Xy(plot), WIDE)?);
    for (name, title, caption, plot) in responses(r) {
        out.push(figure(&name, &title, caption, Plot::Xy(plot), WIDE)?);
    }
    let (title, caption, plot) = stability(r, s);
    out.push(figure(
        "stability",
        &title,
        caption,
        Plot::Heat(plot),
        (920, 500),
    )?);
    let (title, caption, plot) = campbell(r, s);
    out.push(figure(
        "campbell",
        &title,
        caption,
        Plot::Xy(plot),
        (920, 520),
    )?);
    if let Some((title, caption, plot)) = carrier_speed(r) {
        out.push(figure(
            "carrier-speed",
            &title,
            caption,
            Plot::Xy(plot),
            (920, 520),
        )?);
    }
    if let Some(((title, caption, plot), (t2, c2, p2))) = forced_response(r) {
        out.push(figure(
            "forced-response",
            &title,
            caption,
            Plot::Xy(plot),
            (920, 500),
        )?);
        out.push(figure(
            "forced-campbell",
            &t2,
            c2,
            Plot::Xy(p2),
            (920, 520),
        )?);
    }
    let (title, caption, plot) = spectrum(r, s);
    out.push(figure(
        "spectrum",
        &title,
        caption,
        Plot::Xy(plot),
        (920, 480),
    )?);
    let (title, caption, plot) = sensor_path(r);
    out.push(figure(
        "sensor-path",
        &title,
        caption,
        Plot::Xy(plot),
        WIDE,
    )?);
    Ok(out)
}

/// The planet-pass window of the simulation against the planet's angle from the sensor,
/// beside the other windows at their default widths, with the planets where the run starts.
fn sensor_path(r: &Results) -> (String, String, XyPlot) {
    use epicycle_core::simulate::PassWindow;
    let s = &r.simulation_settings;
    let g = &r.gearbox;
    let chosen = s.sensor_window;
    let n = g.planet_count();
    let curve = |w: PassWindow, width: f64| -> Vec<(f64, f64)> {
        (0..=720)
            .map(|i| {
                let deg = -180.0 + 0.5 * i as f64;
                (deg, w.weight(deg.to_radians(), width))
            })
            .collect()
    };
    let mut series = vec![Series {
        name: format!("{} (the simulation's)", chosen.name()),
        points: curve(chosen, s.window_width(g)),
        colour: 0,
        mark: Mark::Line,
    }];
    for (k, w) in [PassWindow::Gaussian, PassWindow::Hann, PassWindow::Distance]
        .into_iter()
        .filter(|w| *w != chosen)
        .enumerate()
    {
        series.push(Series {
            name: format!("{} (default width)", w.name()),
            points: curve(w, w.default_width(n)),
            colour: k + 1,
            mark: Mark::Dashed,
        });
    }
    let planets: Vec<(f64, f64)> = g
        .planet_angles
        .iter()
        .map(|&psi| {
            let a = psi - s.sensor_angle;
            let deg =
                (a - std::f64::consts::TAU * (a / std::f64::consts::TAU).round()).to_degrees();
            (deg, chosen.weight(a, s.window_width(g)))
        })
        .collect();
    series.push(Series {
        name: "planets at t = 0".into(),
        points: planets,
        colour: 3,
        mark: Mark::Dot,
    });
    let caption = format!(
        "How the simulated sensor hears each planet as the carrier turns: the weight of a          planet's ring-planet mesh force against its angle from the sensor, for the run's          window and, dashed, the other windows at their default widths; dots: the {n}          planets where the run starts. The path: {}.",
        s.sensor_path(g)
    );
    (
        "Planet-pass window and sensor path".into(),
        caption,
        XyPlot {
            title: "Planet-pass window".into(),
            x_label: "planet angle from the sensor (deg)".into(),
            y_label: "weight".into(),
            log_y: false,
            series,
            labels: Vec::new(),
            x_range: Some((-180.0, 180.0)),
            y_range: Some((0.0, 1.05)),
        },
    )
}

/// Displacement of one body in a mode: translation (m, global frame) and arc length of
/// its rotation (m).
#[derive(Default, Clone, Copy)]
struct Motion {
    shift: (f64, f64),
    arc: f64,
}

fn mode_shapes(r: &Results) -> Vec<(String, String, String, ModeShape)> {
    let g = &r.gearbox;
    let mm = 1000.0;
    let planet_at = |k: usize| {
        let a = g.planet_angles[k];
        (g.carrier.radius * a.cos(), g.carrier.radius * a.sin())
    };
    let extent = 1.12
        * mm
        * g.ring
            .pitch_radius
            .max(g.carrier.radius + g.planet.pitch_radius);
    let mut out = Vec::new();
    for group in &r.modes.groups {
        let mode = &r.modes.modes[group.modes[0] - 1];
        let mut motion: BTreeMap<Component, Motion> = BTreeMap::new();
        for (c, &a) in r.model.coordinates.iter().zip(&mode.shape) {
            let m = motion.entry(c.body).or_default();
            if c.rotation {
                m.arc += a * c.radius;
                continue;
            }
            let n = c.name.as_str();
            let dir = match c.body {
                Component::Planet(k) => {
                    let psi = g.planet_angles[k];
                    let radial = (psi.cos(), psi.sin());
                    let tangential = (-psi.sin(), psi.cos());
                    let paper = matches!(
                        r.model.kind,
                        epicycle_core::ModelKind::Paper | epicycle_core::ModelKind::PaperConsistent
                    );
                    if n.starts_with("zeta") || (paper && n.starts_with('y')) {
                        radial
                    } else {
                        tangential
                    }
                }
                _ if n.starts_with('y') => (0.0, 1.0),
                _ => (1.0, 0.0),
            };
            m.shift.0 += a * dir.0;
            m.shift.1 += a * dir.1;
        }
        let largest = motion
            .values()
            .map(|m| m.shift.0.hypot(m.shift.1).max(m.arc.abs()))
            .fold(0.0, f64::max);
        let shown = 0.15 * extent;
        let k = if largest > 0.0 { shown / largest } else { 0.0 };
        let get = |c: Component| motion.get(&c).copied().unwrap_or_default();
        let disc = |c: Component, centre: (f64, f64), radius: f64, name: &str, colour, dashed| {
            let m = get(c);
            Disc {
                centre: (centre.0 * mm, centre.1 * mm),
                radius: radius * mm,
                name: name.into(),
                colour,
                shift: (m.shift.0 * k, m.shift.1 * k),
                arc: m.arc * k,
                dashed,
            }
        };
        let mut discs = vec![
            disc(
                Component::Ring,
                (0.0, 0.0),
                g.ring.pitch_radius,
                "ring",
                6,
                false,
            ),
            disc(
                Component::Carrier,
                (0.0, 0.0),
                g.carrier.radius,
                "carrier",
                9,
                true,
            ),
            disc(
                Component::Sun,
                (0.0, 0.0),
                g.sun.pitch_radius,
                "sun",
                0,
                false,
            ),
        ];
        for p in 0..g.planet_count() {
            discs.push(disc(
                Component::Planet(p),
                planet_at(p),
                g.planet.pitch_radius,
                &format!("p{}", p + 1),
                1 + p % 5,
                false,
            ));
        }
        let mult = if group.modes.len() > 1 {
            format!(" (x{})", group.modes.len())
        } else {
            String::new()
        };
        let title = format!(
            "Mode {}: {:.2} Hz{mult}, {}",
            mode.number,
            mode.frequency_hz,
            mode.class.name()
        );
        let caption = format!(
            "Mode {} ({}): {:.3} Hz, multiplicity {}, class {}. {} Pitch circles at their \
             positions (grey, mm); in colour, translation arrows from each centre and rotation \
             as an arc along the circle (arc length r theta). Largest motion drawn as {:.1} \
             mm; M-normalised shape{}.",
            mode.number,
            r.model.kind,
            mode.frequency_hz,
            group.modes.len(),
            mode.class.name(),
            sentence(&mode.description),
            shown,
            if group.modes.len() > 1 {
                format!(", the first of the repeated modes {:?}", group.modes)
            } else {
                String::new()
            }
        );
        out.push((
            format!("mode-{}", group.group),
            title.clone(),
            caption,
            ModeShape {
                title,
                extent,
                discs,
                note: format!("positions in mm; largest motion drawn as {shown:.1} mm"),
            },
        ));
    }
    out
}

/// A component's group for the energy bars: its label without the planet number.
fn component_group(label: &str) -> String {
    let base = label
        .trim_end_matches(|c: char| c.is_ascii_digit())
        .trim_end();
    if base.len() == label.len() {
        return label.to_string();
    }
    match base {
        "planet" => "planets".into(),
        b if b.ends_with("mesh") => format!("{b}es"),
        b => format!("{b}s"),
    }
}

fn energy(r: &Results) -> Vec<(String, String, String, BarPlot)> {
    let modes = &r.modes.modes;
    let categories: Vec<String> = modes.iter().map(|m| m.number.to_string()).collect();
    let mut kinetic: Vec<(String, Vec<f64>)> = Vec::new();
    let mut strain: Vec<(String, Vec<f64>)> = Vec::new();
    let add = |list: &mut Vec<(String, Vec<f64>)>, name: String, i: usize, v: f64| {
        let at = match list.iter().position(|(n, _)| *n == name) {
            Some(p) => p,
            None => {
                list.push((name, vec![0.0; modes.len()]));
                list.len() - 1
            }
        };
        list[at].1[i] += v;
    };
    for (i, m) in modes.iter().enumerate() {
        for sh in &m.shares {
            let grp = component_group(&sh.component);
            if sh.kinetic > 0.0 {
                add(&mut kinetic, grp.clone(), i, sh.kinetic);
            }
            if let Some(v) = sh.strain.filter(|v| *v > 0.0) {
                add(&mut strain, grp, i, v);
            }
        }
    }
    let keep = |list: Vec<(String, Vec<f64>)>| -> Vec<(String, Vec<f64>)> {
        list.into_iter()
            .filter(|(_, v)| v.iter().any(|x| *x > 1e-4))
            .collect()
    };
    let freqs: Vec<String> = modes
        .iter()
        .map(|m| format!("{} {:.1} Hz", m.number, m.frequency_hz))
        .collect();
    vec![
        (
            "energy-kinetic".into(),
            "Kinetic energy per mode".into(),
            format!(
                "Share of each mode's kinetic energy per component (fractions adding up to 1), \
                 planets and bearings summed over the {} planets. Modes: {}.",
                r.gearbox.planet_count(),
                freqs.join(", ")
            ),
            BarPlot {
                title: "Kinetic energy per mode".into(),
                categories: categories.clone(),
                y_label: "share of kinetic energy (1)".into(),
                stacks: keep(kinetic),
            },
        ),
        (
            "energy-strain".into(),
            "Strain energy per mode".into(),
            "Share of each mode's strain energy per component (fractions adding up to 1; the \
             rigid-body mode stores none)."
                .into(),
            BarPlot {
                title: "Strain energy per mode".into(),
                categories,
                y_label: "share of strain energy (1)".into(),
                stacks: keep(strain),
            },
        ),
    ]
}

fn stiffness(r: &Results) -> (String, String, XyPlot, (f64, f64)) {
    let rev = &r.stiffness;
    // Per kind of mesh, the first one the damage reaches (or the first one).
    let mut chosen = Vec::new();
    for kind in ["sun-planet", "ring-planet"] {
        let of_kind: Vec<_> = rev
            .meshes
            .iter()
            .filter(|(l, _, _)| l.starts_with(kind))
            .collect();
        let hit = of_kind
            .iter()
            .find(|(_, h, d)| d.as_ref().is_some_and(|d| d != h))
            .or(of_kind.first());
        if let Some(m) = hit {
            chosen.push(*m);
        }
    }
    let mut series = Vec::new();
    for (k, (label, healthy, damaged)) in chosen.iter().enumerate() {
        let pts = |v: &[f64]| -> Vec<(f64, f64)> {
            rev.tau.iter().zip(v).map(|(&t, &y)| (t, y / 1e6)).collect()
        };
        series.push(Series {
            name: format!("{label}, healthy"),
            points: pts(healthy),
            colour: 2 * k,
            mark: Mark::Line,
        });
        if let Some(d) = damaged.as_ref().filter(|d| *d != healthy) {
            series.push(Series {
                name: format!("{label}, damaged"),
                points: pts(d),
                colour: 2 * k + 1,
                mark: Mark::Dashed,
            });
        }
    }
    // The detail: a few mesh periods around the first damaged contact.
    let first = chosen
        .iter()
        .filter_map(|(_, h, d)| {
            let d = d.as_ref()?;
            h.iter().zip(d).position(|(a, b)| a != b)
        })
        .min()
        .map(|i| rev.tau[i])
        .unwrap_or(0.0);
    let end = rev.tau.last().copied().unwrap_or(1.0);
    let window = ((first - 3.0).max(0.0), (first + 5.0).min(end));
    let (d, _) = r.damage;
    let mv = &r.settings.mesh_variation;
    let caption = format!(
        "Mesh stiffness k(t) of a sun-planet and a ring-planet mesh (the first the damage \
         reaches) over one carrier \
         revolution ({} mesh periods, 20 samples per period), healthy and with a damaged tooth \
         ({}; {}). Waveform {}, \
         eps = {}, {} harmonics, phasing {:?}; contact ratios: sun-planet {:.4}, ring-planet \
         {:.4}. At the report's {:.1} rpm one mesh period lasts {:.3} ms (mesh frequency \
         {:.2} Hz). The analogue of the paper's Fig. 6.",
        r.gearbox.ring.teeth,
        d.describe(),
        r.damage_origin,
        mv.waveform.name(),
        mv.amplitude,
        mv.harmonics,
        mv.phasing,
        rev.contact_ratios.sun_planet,
        rev.contact_ratios.ring_planet,
        r.simulation_settings.speed.max_rpm(),
        1000.0 / r.mesh_hz,
        r.mesh_hz
    );
    (
        "Mesh stiffness, healthy and damaged".into(),
        caption,
        XyPlot::linear(
            "Mesh stiffness over one carrier revolution",
            "time (mesh periods)",
            "mesh stiffness (MN/m)",
            series,
        ),
        window,
    )
}

/// The sun-planet mesh over a damaged sun tooth's engagement, from the potential-energy
/// method: healthy, with a root crack and with a spall (physical units; the report's
/// analogue of the stiffness curves of Chen & Shao and Liang et al.).
fn tooth_damage(r: &Results) -> Option<(String, XyPlot)> {
    let (_, first) = r.tooth_damage.first()?;
    let mut series = vec![Series {
        name: "healthy".into(),
        points: first
            .u
            .iter()
            .zip(&first.healthy)
            .map(|(&u, &k)| (u, k / 1e6))
            .collect(),
        colour: 0,
        mark: Mark::Line,
    }];
    let mut described = Vec::new();
    for (i, (name, w)) in r.tooth_damage.iter().enumerate() {
        series.push(Series {
            name: name.split(" (").next().unwrap_or(name).to_string(),
            points: w
                .u
                .iter()
                .zip(&w.damaged)
                .map(|(&u, &k)| (u, k / 1e6))
                .collect(),
            colour: i + 1,
            mark: Mark::Dashed,
        });
        described.push(format!(
            "{name}: {:.2} % of the stiffness-time integral lost, at worst {:.1} % of the healthy stiffness",
            100.0 * w.mean_loss,
            100.0 * w.min_ratio
        ));
    }
    let caption = format!(
        "Mesh stiffness of a sun-planet pair from the file's tooth geometry ([gears];          potential-energy method: bending, shear and axial energy of each tooth on its          involute-and-fillet outline, the fillet foundation and the Hertzian contact, pairs          in parallel over the contact ratio {:.4}) over the {} mesh periods from the instant          a damaged sun tooth enters contact, healthy and with one defect on that tooth: {}.          These exact shapes become, in the analyses, windows of the same loss          (--fault sun-tooth:crack=1mm; see the mesh stiffness figure).",
        first.contact_ratio,
        first.extent,
        described.join("; ")
    );
    Some((
        caption,
        XyPlot::linear(
            "Sun-planet mesh stiffness over a damaged tooth's engagement",
            "time from the damaged tooth's first contact (mesh periods)",
            "mesh stiffness (MN/m)",
            series,
        ),
    ))
}

fn resonances(r: &Results) -> (String, String, XyPlot) {
    let a = &r.resonances;
    let realised: Vec<f64> = {
        let mut v: Vec<f64> = a.realised_hz.iter().flat_map(|(_, l)| l.clone()).collect();
        v.sort_by(f64::total_cmp);
        v.dedup_by(|x, y| (*x - *y).abs() <= 1e-9 * x.abs().max(1.0));
        v
    };
    let possible: Vec<(f64, f64)> = a
        .possible_hz
        .iter()
        .enumerate()
        .map(|(i, &f)| ((i + 1) as f64, f))
        .collect();
    let crosses: Vec<(f64, f64)> = possible
        .iter()
        .filter(|(_, f)| {
            realised
                .iter()
                .any(|x| (x - f).abs() <= 1e-6 * f.abs().max(1.0))
        })
        .copied()
        .collect();
    let caption = format!(
        "The {} possible resonance frequencies of the time-varying mesh stiffness (sums and \
         differences of natural frequencies met by a mesh harmonic, circles, ascending) and \
         the {} realised for at least one component (crosses): realised when a component's \
         first-order amplitude is within [{}, 1] of its largest. Settings: {} waveform, eps = \
         {}, {} harmonics, damping ratio {}, zeroth order {}. The analogue of the paper's \
         Fig. 5.",
        possible.len(),
        crosses.len(),
        a.threshold,
        a.waveform,
        a.eps,
        a.harmonics,
        a.damping_ratio,
        a.zeroth_order
    );
    (
        "Possible and realised resonances".into(),
        caption,
        XyPlot {
            title: "Possible (o) and realised (x) resonance frequencies".into(),
            x_label: "resonance, ascending (1)".into(),
            y_label: "frequency (Hz)".into(),
            log_y: true,
            series: vec![
                Series {
                    name: "possible".into(),
                    points: possible,
                    colour: 0,
                    mark: Mark::Circle,
                },
                Series {
                    name: "realised".into(),
                    points: crosses,
                    colour: 1,
                    mark: Mark::Cross,
                },
            ],
            labels: Vec::new(),
            x_range: None,
            y_range: None,
        },
    )
}

fn responses(r: &Results) -> Vec<(String, String, String, XyPlot)> {
    let resp = &r.response;
    let paper = crate::is_paper_case(&r.gearbox);
    let paper_fig = |g: &str| -> String {
        let (fig, hz) = match crate::PAPER_FIGS_7_TO_11_HZ
            .iter()
            .find(|(k, _, _)| *k == g)
        {
            Some((_, fig, hz)) => (*fig, *hz),
            None => return String::new(),
        };
        if paper {
            let list: Vec<String> = hz.iter().map(|f| format!("{f:.0}")).collect();
            format!(
                ". The paper's Fig. {fig} shows this component's resonances at {} Hz",
                list.join(", ")
            )
        } else {
            format!(" (the analogue of the paper's Fig. {fig})")
        }
    };
    let mut out = Vec::new();
    for (gi, group) in resp.groups.iter().enumerate() {
        let points: Vec<(f64, f64)> = resp
            .mesh_hz
            .iter()
            .zip(&resp.amplitudes)
            .map(|(&f, a)| (f, a[gi]))
            .collect();
        let realised: Vec<&epicycle_core::perturbation::Resonance> = r
            .resonances
            .resonances
            .iter()
            .filter(|x| x.realised_for.iter().any(|c| c == group))
            .collect();
        let marks: Vec<(f64, f64)> = realised
            .iter()
            .map(|x| (x.mesh_hz, x.amplitudes[gi]))
            .collect();
        let labels: Vec<Label> = realised
            .iter()
            .take(12)
            .map(|x| Label {
                at: (x.mesh_hz, x.amplitudes[gi] * 1.15),
                text: format!("{:.1} Hz", x.excitation_hz),
            })
            .collect();
        let list: Vec<String> = realised
            .iter()
            .map(|x| {
                format!(
                    "{:.1} Hz (mesh order {}, at mesh {:.1} Hz, sun {:.0} rpm)",
                    x.excitation_hz, x.mesh_order, x.mesh_hz, x.sun_rpm
                )
            })
            .collect();
        let caption = format!(
            "First-order amplitude of the {group} (largest over its members) against the mesh \
             frequency, on {} points up to {:.1} Hz, with the resonances realised for it \
             (crosses, labelled with the excitation frequency): {}{}.",
            resp.mesh_hz.len(),
            resp.mesh_hz.last().copied().unwrap_or(0.0),
            if list.is_empty() {
                "none".to_string()
            } else {
                list.join("; ")
            },
            paper_fig(group)
        );
        let name = format!("response-{}", group.replace(' ', "-"));
        let title = format!("Response of the {group}");
        out.push((
            name,
            title.clone(),
            caption,
            XyPlot {
                title,
                x_label: "mesh frequency (Hz)".into(),
                y_label: "first-order amplitude (m)".into(),
                log_y: true,
                series: vec![
                    Series {
                        name: group.clone(),
                        points,
                        colour: 0,
                        mark: Mark::Line,
                    },
                    Series {
                        name: "realised".into(),
                        points: marks,
                        colour: 1,
                        mark: Mark::Cross,
                    },
                ],
                labels,
                x_range: None,
                y_range: None,
            },
        ));
    }
    out
}

fn stability(r: &Results, s: &Settings) -> (String, String, Heatmap) {
    let m = &r.stability;
    let unstable = m.unstable_count();
    let total = m.sun_rpm.len() * m.eps.len();
    let caption = format!(
        "Floquet growth rate ln(rho)/T (1/s) on a {} x {} grid: sun speed {:.0} to {:.0} rpm \
         (mesh frequency {:.1} to {:.1} Hz), eps {} to {}; grey where stable or neutral \
         (spectral radius at most 1 plus its rounding bound, at most {:.1e} on this grid). \
         Black dots: where the first-order perturbation prediction is unstable. \
         {unstable} of {total} points unstable; Floquet and perturbation agree at {:.1} % of \
         them. Model {}, {} waveform, damping ratio {}. Change the grid with --grid, the \
         speeds with --range, eps with --eps.",
        s.grid.0,
        s.grid.1,
        s.stability_rpm.0,
        s.stability_rpm.1,
        m.mesh_hz.first().copied().unwrap_or(0.0),
        m.mesh_hz.last().copied().unwrap_or(0.0),
        s.eps.0,
        s.eps.1,
        m.spectral_radius_rounding
            .iter()
            .flatten()
            .fold(0.0, |a: f64, &b| a.max(b)),
        100.0 * m.agreement(),
        m.model,
        m.waveform,
        m.damping_ratio
    );
    let marks = m
        .perturbation_growth_rate
        .iter()
        .map(|row| row.iter().map(|&x| x > 0.0).collect())
        .collect();
    (
        "Stability map".into(),
        caption,
        Heatmap {
            title: "Stability map (Floquet)".into(),
            x_label: "sun speed (rpm)".into(),
            y_label: "eps (1)".into(),
            x: m.sun_rpm.clone(),
            y: m.eps.clone(),
            // Neutral points (within the rounding bound of 1) are drawn as stable.
            values: m
                .growth_rate
                .iter()
                .zip(&m.floquet_unstable)
                .map(|(g, u)| {
                    g.iter()
                        .zip(u)
                        .map(|(&g, &u)| if u { g } else { g.min(0.0) })
                        .collect()
                })
                .collect(),
            marks,
            value_label: "growth rate (1/s)".into(),
        },
    )
}

/// The natural frequencies in the carrier frame against carrier speed, with the unstable
/// speeds and the divergence boundaries.
fn carrier_speed(r: &Results) -> Option<(String, String, XyPlot)> {
    use epicycle_core::modal::rotating::Motion;
    let c = r.carrier_sweep.as_ref()?;
    let n = c.modes.first()?.modes.len();
    let top_hz = c
        .modes
        .iter()
        .flat_map(|m| m.modes.iter().map(|x| x.frequency_hz))
        .fold(0.0, f64::max)
        .max(1.0);
    let x_max = *c.speeds_rpm.last()?;
    let mut series = Vec::new();
    for k in 0..n {
        let points: Vec<(f64, f64)> = c
            .speeds_rpm
            .iter()
            .zip(&c.modes)
            .filter(|(_, m)| m.modes[k].motion == Motion::Stable)
            .map(|(w, m)| (*w, m.modes[k].frequency_hz))
            .collect();
        series.push(Series {
            name: if k == 0 {
                "natural frequencies (carrier frame)".into()
            } else {
                String::new()
            },
            points,
            colour: 0,
            mark: Mark::Dot,
        });
    }
    let unstable: Vec<(f64, f64)> = c
        .speeds_rpm
        .iter()
        .zip(&c.modes)
        .flat_map(|(w, m)| {
            m.modes
                .iter()
                .filter(|x| x.motion.is_unstable() && x.growth_rate > 0.0)
                .map(move |x| (*w, x.frequency_hz))
        })
        .collect();
    series.push(Series {
        name: "unstable (flutter; divergence at 0 Hz)".into(),
        points: unstable,
        colour: 3,
        mark: Mark::Cross,
    });
    let (lo, hi) = c.operating_rpm;
    for (k, x) in [lo, hi].into_iter().enumerate() {
        series.push(Series {
            name: if k == 0 {
                "operating range (carrier)".into()
            } else {
                String::new()
            },
            points: vec![(x, 0.0), (x, 1.05 * top_hz)],
            colour: 2,
            mark: Mark::Dashed,
        });
    }
    let mut drawn = Vec::new();
    for b in &c.critical.divergence_boundaries_rpm {
        if *b > x_max || drawn.iter().any(|d: &f64| (d - b).abs() < 1e-6 * b) {
            continue;
        }
        series.push(Series {
            name: if drawn.is_empty() {
                "divergence boundary".into()
            } else {
                String::new()
            },
            points: vec![(*b, 0.0), (*b, 1.05 * top_hz)],
            colour: 9,
            mark: Mark::Dashed,
        });
        drawn.push(*b);
    }
    let mut ranges: Vec<String> = c
        .critical
        .instabilities
        .iter()
        .map(|u| match u.to_rpm {
            Some(t) => format!("{} from {:.0} to {:.0} rpm", u.kind.name(), u.from_rpm, t),
            None => format!("{} from {:.0} rpm on", u.kind.name(), u.from_rpm),
        })
        .collect();
    if ranges.is_empty() {
        ranges.push(format!(
            "none up to {:.0} rpm",
            c.critical.swept_to / epicycle_core::modal::rotating::RAD_S_PER_RPM
        ));
    }
    let caption = format!(
        "The {} model's natural frequencies as seen from the carrier, against carrier speed          (ring fixed), with the Coriolis and centripetal terms of the turning carrier          (`epicycle modes --carrier-speed`; undamped). Translational pairs split into forward          and backward whirl; the centripetal softening lowers frequencies until one reaches          zero at a divergence boundary. Unstable carrier speeds: {}. The operating range is          the report's sun-speed range turned into carrier speed.",
        r.model.kind.name(),
        ranges.join("; ")
    );
    Some((
        "Natural frequencies against carrier speed".into(),
        caption,
        XyPlot {
            title: "Natural frequencies against carrier speed (carrier frame)".into(),
            x_label: "carrier speed (rpm)".into(),
            y_label: "frequency (Hz)".into(),
            log_y: false,
            series,
            labels: Vec::new(),
            x_range: Some((0.0, x_max)),
            y_range: Some((0.0, 1.05 * top_hz)),
        },
    ))
}

type Titled = (String, String, XyPlot);

/// The dynamic factor against speed, and the labelled peaks on the Campbell diagram.
fn forced_response(r: &Results) -> Option<(Titled, Titled)> {
    let f = r.forced.as_ref().ok()?;
    let (lo, hi) = (*f.sun_rpm.first()?, *f.sun_rpm.last()?);
    // The worst mesh of each family at each speed.
    let family = |ring: bool| -> Vec<(f64, f64)> {
        (0..f.sun_rpm.len())
            .map(|j| {
                let k = f
                    .meshes
                    .iter()
                    .filter(|m| m.name.starts_with("ring") == ring)
                    .map(|m| m.dynamic_factor[j])
                    .fold(f64::NEG_INFINITY, f64::max);
                (f.sun_rpm[j], k)
            })
            .collect()
    };
    let sun = family(false);
    let ring = family(true);
    // The orbits with contact loss, in branch order (a fold turns the line back).
    let contact = match &r.contact {
        Some(Ok(c)) => Some(c),
        _ => None,
    };
    let branch: Vec<(f64, f64)> = contact
        .map(|c| {
            c.sun_rpm
                .iter()
                .zip(&c.dynamic_factor)
                .map(|(s, k)| (*s, *k))
                .collect()
        })
        .unwrap_or_default();
    let (bottom, top) = sun
        .iter()
        .chain(&ring)
        .chain(&branch)
        .fold((1.0f64, 1.0f64), |(lo, hi), p| (lo.min(p.1), hi.max(p.1)));
    let pad = 0.08 * (top - bottom).max(1e-6);
    let mut series = vec![
        Series {
            name: "sun-planet meshes (largest)".into(),
            points: sun,
            colour: 0,
            mark: Mark::Line,
        },
        Series {
            name: "ring-planet meshes (largest)".into(),
            points: ring,
            colour: 1,
            mark: Mark::Line,
        },
    ];
    if let Some(c) = contact {
        series.push(Series {
            name: "with contact loss (largest mesh)".into(),
            points: branch,
            colour: 4,
            mark: Mark::Line,
        });
        if !c.folds.is_empty() {
            series.push(Series {
                name: "folds (a sweep jumps)".into(),
                points: c
                    .folds
                    .iter()
                    .map(|x| (x.sun_rpm, x.dynamic_factor))
                    .collect(),
                colour: 5,
                mark: Mark::Dot,
            });
        }
    }
    if let Some(u) = &f.unstable {
        let points: Vec<(f64, f64)> = f
            .sun_rpm
            .iter()
            .zip(u)
            .filter(|(_, x)| **x)
            .map(|(s, _)| (*s, 1.0))
            .collect();
        if !points.is_empty() {
            series.push(Series {
                name: "Floquet unstable".into(),
                points,
                colour: 3,
                mark: Mark::Cross,
            });
        }
    }
    let shown: Vec<&epicycle_core::response::Peak> = {
        let mut p: Vec<_> = f.peaks.iter().collect();
        p.sort_by(|a, b| b.dynamic_factor.total_cmp(&a.dynamic_factor));
        p.truncate(6);
        p
    };
    series.push(Series {
        name: "labelled peaks".into(),
        points: f
            .peaks
            .iter()
            .map(|p| (p.sun_rpm, p.dynamic_factor))
            .collect(),
        colour: 2,
        mark: Mark::Circle,
    });
    let labels = shown
        .iter()
        .map(|p| Label {
            at: (p.sun_rpm, p.dynamic_factor),
            text: format!("mode {} x {}", p.mode_group, order_text(p.order)),
        })
        .collect();
    let caption = format!(
        "The largest dynamic factor K_v (largest dynamic mesh force over the static force) of \
         the sun-planet and of the ring-planet meshes against sun speed, under {} N m \
         (`epicycle response`: harmonic balance of the time-varying mesh stiffness, {} mesh \
         harmonics, {} waveform, eps {}, damping ratio {}). Each labelled peak names the mode \
         group and the mesh order that carry most of its dynamic deflection.{}",
        f.torque_nm,
        f.harmonics,
        f.waveform,
        f.eps,
        f.damping_ratio,
        if contact.is_some() {
            " The linear response loses contact, so the periodic orbits with the contact law \
             (a mesh carries force only in compression; `epicycle response --contact`) are \
             drawn too, in branch order: where the branch folds back, an up-sweep and a \
             down-sweep jump at different speeds."
        } else {
            ""
        }
    );
    let first = (
        "Dynamic factor against speed".into(),
        caption,
        XyPlot {
            title: "Dynamic mesh factor against sun speed".into(),
            x_label: "sun speed (rpm)".into(),
            y_label: "dynamic factor K_v".into(),
            log_y: false,
            series,
            labels,
            x_range: Some((lo, hi)),
            y_range: Some((bottom - pad, top + pad)),
        },
    );
    // Campbell: natural frequencies, the mesh orders of the peaks, and each peak where
    // its order meets its mode.
    let f_top = f.mode_hz.iter().copied().fold(0.0, f64::max).max(1.0);
    let y_top = 1.1 * f_top;
    let mut series: Vec<Series> = f
        .mode_hz
        .iter()
        .enumerate()
        .map(|(k, &hz)| Series {
            name: if k == 0 {
                "natural frequencies".into()
            } else {
                String::new()
            },
            points: vec![(lo, hz), (hi, hz)],
            colour: 9,
            mark: Mark::Dashed,
        })
        .collect();
    let mut orders: Vec<f64> = f.peaks.iter().map(|p| p.order).collect();
    orders.sort_by(f64::total_cmp);
    orders.dedup();
    for (k, order) in orders.iter().enumerate() {
        let mesh_per_rpm = f.mesh_hz[0] / f.sun_rpm[0];
        let end = (y_top / (order * mesh_per_rpm)).min(hi);
        series.push(Series {
            name: if k == 0 {
                "mesh orders of the peaks".into()
            } else {
                String::new()
            },
            points: vec![
                (lo, order * mesh_per_rpm * lo),
                (end, order * mesh_per_rpm * end),
            ],
            colour: 0,
            mark: Mark::Line,
        });
    }
    series.push(Series {
        name: "peaks".into(),
        points: f
            .peaks
            .iter()
            .map(|p| (p.sun_rpm, p.excitation_hz))
            .collect(),
        colour: 3,
        mark: Mark::Circle,
    });
    let labels = shown
        .iter()
        .map(|p| Label {
            at: (p.sun_rpm, p.excitation_hz),
            text: format!("K_v {:.3}", p.dynamic_factor),
        })
        .collect();
    let second = (
        "Forced-response peaks on the Campbell diagram".into(),
        "The natural frequencies (dashed), the mesh orders that drive the forced-response \
         peaks (lines: order times the mesh frequency) and each peak at its speed and \
         excitation frequency: a peak sits where its order crosses its mode."
            .to_string(),
        XyPlot {
            title: "Forced-response peaks on the Campbell diagram".into(),
            x_label: "sun speed (rpm)".into(),
            y_label: "frequency (Hz)".into(),
            log_y: false,
            series,
            labels,
            x_range: Some((lo, hi)),
            y_range: Some((0.0, y_top)),
        },
    );
    Some((first, second))
}

/// A mesh order for a label: an integer as such, a fraction to three decimals.
fn order_text(order: f64) -> String {
    if (order - order.round()).abs() < 1e-9 {
        format!("{:.0} f_mesh", order)
    } else {
        format!("{order:.3} f_mesh")
    }
}

fn campbell(r: &Results, s: &Settings) -> (String, String, XyPlot) {
    let c = &r.campbell;
    let (lo, hi) = (c.speed_range_rpm[0], c.speed_range_rpm[1]);
    let naturals: Vec<f64> = c
        .targets
        .iter()
        .filter(|t| t.kind == TargetKind::Natural)
        .map(|t| t.hz)
        .collect();
    let top_target = c.targets.iter().map(|t| t.hz).fold(0.0, f64::max);
    let ymax = 1.08 * top_target.max(1.0);
    let mut series = Vec::new();
    // The lines of the fault families, many and close together, are drawn dashed in one
    // colour per family with one legend entry each.
    let mut families_drawn: Vec<&str> = Vec::new();
    let mut colour = 0;
    for l in &c.lines {
        // Clip the straight line f = order rpm / 60 to the plotted frequencies.
        let end = if l.hz[1] > ymax && l.order > 0.0 {
            60.0 * ymax / l.order
        } else {
            hi
        };
        let points = vec![(lo, l.order * lo / 60.0), (end, l.order * end / 60.0)];
        let family = c
            .fault_families
            .iter()
            .position(|f| l.excitation.starts_with(&format!("{f}:")));
        match family {
            Some(k) => {
                let f = c.fault_families[k].as_str();
                let first = !families_drawn.contains(&f);
                if first {
                    families_drawn.push(f);
                }
                let count = c
                    .lines
                    .iter()
                    .filter(|x| x.excitation.starts_with(&format!("{f}:")))
                    .count();
                series.push(Series {
                    name: if first {
                        format!("{f} family ({count} lines passed)")
                    } else {
                        String::new()
                    },
                    points,
                    colour: 8 - k.min(8),
                    mark: Mark::Dashed,
                });
            }
            None => {
                series.push(Series {
                    name: l.excitation.clone(),
                    points,
                    colour: colour % 9,
                    mark: Mark::Line,
                });
                colour += 1;
            }
        }
    }
    for (k, &f) in naturals.iter().enumerate() {
        series.push(Series {
            name: if k == 0 {
                "natural frequencies".into()
            } else {
                String::new()
            },
            points: vec![(lo, f), (hi, f)],
            colour: 9,
            mark: Mark::Dashed,
        });
    }
    let natural_x: Vec<(f64, f64)> = c
        .crossings
        .iter()
        .filter(|x| x.target_kind == TargetKind::Natural)
        .map(|x| (x.sun_rpm, x.target_hz))
        .collect();
    let realised_x: Vec<(f64, f64)> = c
        .crossings
        .iter()
        .filter(|x| x.target_kind != TargetKind::Natural)
        .map(|x| (x.sun_rpm, x.target_hz))
        .collect();
    series.push(Series {
        name: "crosses a natural frequency".into(),
        points: natural_x.clone(),
        colour: 4,
        mark: Mark::Dot,
    });
    series.push(Series {
        name: "crosses a realised resonance".into(),
        points: realised_x.clone(),
        colour: 1,
        mark: Mark::Cross,
    });
    let operating = match c.operating {
        Some(o) => {
            let (a, b) = o.window();
            format!("the operating window {a:.0} to {b:.0} rpm")
        }
        None => "no operating speed in the file".into(),
    };
    let caption = format!(
        "Campbell (interference) diagram from {lo:.0} to {hi:.0} rpm (sun): every excitation \
         proportional to the speed ({} mesh harmonics, tooth-fault frequencies, planet \
         pass{}{}) against the natural frequencies (dashed) and the realised resonance \
         frequencies. {} crossings with natural frequencies (dots) and {} with realised \
         resonances (crosses) inside the range; {operating}. Frequencies above {:.0} Hz are \
         not drawn. Change the range with --range and the harmonics with --harmonics ({} \
         here).",
        c.mesh_harmonics,
        if c.bearing_geometry {
            ", bearing defects"
        } else {
            ""
        },
        if c.fault_families.is_empty() {
            String::new()
        } else {
            format!(
                "; dashed, the lines of the {} family that the planets' sum lets through to \
                 a ring sensor, first sideband group",
                c.fault_families.join(", ")
            )
        },
        natural_x.len(),
        realised_x.len(),
        ymax,
        s.harmonics
    );
    (
        "Campbell diagram".into(),
        caption,
        XyPlot {
            title: "Campbell diagram: excitations against resonances".into(),
            x_label: "sun speed (rpm)".into(),
            y_label: "frequency (Hz)".into(),
            log_y: false,
            series,
            labels: Vec::new(),
            x_range: Some((lo, hi)),
            y_range: Some((0.0, ymax)),
        },
    )
}

fn spectrum(r: &Results, s: &Settings) -> (String, String, XyPlot) {
    let sp = &r.spectrum;
    let fs = r.simulation_settings.sample_rate;
    let top_peak = r.peaks.iter().map(|p| p.hz).fold(0.0, f64::max);
    let fmax = (1.15 * top_peak).max(3.0 * r.mesh_hz).min(0.5 * fs);
    // At most ~3000 points: the largest amplitude of each run of bins.
    let bins: Vec<(f64, f64)> = sp
        .freq_hz
        .iter()
        .zip(&sp.amplitude)
        .filter(|(f, _)| **f > 0.0 && **f <= fmax)
        .map(|(&f, &a)| (f, a))
        .collect();
    let step = (bins.len() / 3000).max(1);
    let points: Vec<(f64, f64)> = bins
        .chunks(step)
        .map(|c| {
            c.iter()
                .copied()
                .fold((c[0].0, 0.0), |acc, p| if p.1 > acc.1 { p } else { acc })
        })
        .collect();
    let labels = spread(&r.peaks, fmax)
        .into_iter()
        .map(|p| Label {
            at: (p.hz, p.amplitude * 1.15),
            text: match &p.label {
                Some((n, _)) => format!("{} Hz {n}", tick(p.hz)),
                None => format!("{} Hz", tick(p.hz)),
            },
        })
        .collect();
    let pk: Vec<(f64, f64)> = r.peaks.iter().map(|p| (p.hz, p.amplitude)).collect();
    // The ring-sensor mesh family of the first three mesh harmonics, k up to the planet
    // count each side, marked at the spectrum's level there: the lines the planets'
    // phasing lets through and those it cancels (the planetary sideband rule).
    let fc = r.mesh_hz / f64::from(r.gearbox.ring.teeth);
    let level = |f: f64| {
        let df = sp.freq_hz.get(1).copied().unwrap_or(1.0);
        let i = (f / df).round() as usize;
        let lo = i.saturating_sub(1);
        let hi = (i + 1).min(sp.amplitude.len().saturating_sub(1));
        sp.amplitude
            .get(lo..=hi)
            .map_or(0.0, |a| a.iter().copied().fold(0.0, f64::max))
    };
    // The fault families are dense (a line every few hertz): each is marked at its own
    // bin, where a cancelled line shows the floor beside its present neighbours.
    let bin_level = |f: f64| {
        let df = sp.freq_hz.get(1).copied().unwrap_or(1.0);
        sp.amplitude
            .get((f / df).round() as usize)
            .copied()
            .unwrap_or(0.0)
    };
    let lines = ring_mesh_family(
        &r.gearbox,
        &r.settings.mesh_variation.phasing,
        3,
        r.gearbox.planet_count(),
    );
    let family = |present: bool| -> Vec<(f64, f64)> {
        lines
            .iter()
            .filter(|l| l.present == present)
            .map(|l| l.carrier_order as f64 * fc)
            .filter(|&hz| hz <= fmax)
            .map(|hz| (hz, level(hz)))
            .filter(|p| p.1 > 0.0)
            .collect()
    };
    let (passed, cut) = (family(true), family(false));
    let ss = &r.simulation_settings;
    // The families in the simulated signal (Feng & Zuo's tooth-fault families, the
    // planet-bearing families; the file's own damaged tooth too), from the same list as
    // the peak labels: each line marked at the spectrum's level, present or cancelled by
    // the planets' sum.
    let fault_families = &r.signal_families;
    let fault_lines = |present: bool| -> Vec<(f64, f64)> {
        r.characteristic
            .iter()
            .filter(|c| fault_families.iter().any(|f| frequencies::in_family(c, f)))
            .filter(|c| c.present == Some(present) && c.hz <= fmax)
            .map(|c| (c.hz, bin_level(c.hz)))
            .filter(|p| p.1 > 0.0)
            .collect()
    };
    let (fault_present, fault_cut) = (fault_lines(true), fault_lines(false));
    let families_text = if fault_families.is_empty() {
        String::new()
    } else {
        format!(
            " Further dots and crosses mark the lines of the {} famil{} (Feng & Zuo's \
             tooth-fault families, the planet-bearing families; `epicycle frequencies` lists \
             them) that the planets' sum lets through and those it cancels ({} and {} lines \
             up to {:.0} Hz).",
            fault_families.join(", "),
            if fault_families.len() == 1 {
                "y"
            } else {
                "ies"
            },
            fault_present.len(),
            fault_cut.len(),
            fmax
        )
    };
    let mut faults: Vec<String> = ss.faults.iter().map(|f| f.describe()).collect();
    // The file's damaged tooth is in the signal unless a simulated tooth fault replaces it.
    let (d, own) = r.damage;
    if own
        && !ss
            .faults
            .iter()
            .any(|f| matches!(f, epicycle_core::simulate::Fault::Tooth(_)))
    {
        faults.insert(0, format!("the file's damaged {}", d.describe()));
    }
    let caption = format!(
        "Amplitude spectrum (Hann window, mean removed) of the simulated accelerometer signal on \
         the ring housing: {:.1} rpm (sun, {}), {} s at {} Hz ({} samples, integration step \
         {:.3e} s), input torque {} N m, {:?} damping (ratio {}), faults: {}, no noise; RMS \
         {:.4e} m/s². The {} strongest peaks are labelled with the characteristic frequency \
         each matches (within a quarter bin). Dots mark the ring-sensor mesh family \
         h f_m + k f_c (h = 1 to 3, |k| up to the planet count) that the planets' phasing \
         ({:?}) lets through to a sensor on the ring, crosses those it cancels (the \
         planetary sideband rule), each at the spectrum's level there.{} Change with \
         --speed, --duration, --fault.",
        s.speed_rpm,
        s.speed_source,
        ss.duration,
        ss.sample_rate,
        r.simulation.samples,
        r.simulation.step_s,
        ss.input_torque,
        ss.damping,
        r.gearbox.damping_ratio,
        if faults.is_empty() {
            "none".into()
        } else {
            faults.join(" + ")
        },
        r.simulation.rms,
        r.peaks.len(),
        r.settings.mesh_variation.phasing,
        families_text
    );
    (
        "Simulated spectrum".into(),
        caption,
        XyPlot {
            title: "Simulated accelerometer spectrum".into(),
            x_label: "frequency (Hz)".into(),
            y_label: "amplitude (m/s²)".into(),
            log_y: true,
            series: vec![
                Series {
                    name: "spectrum".into(),
                    points,
                    colour: 0,
                    mark: Mark::Line,
                },
                Series {
                    name: "labelled peaks".into(),
                    points: pk,
                    colour: 1,
                    mark: Mark::Circle,
                },
                Series {
                    name: "mesh family: passed".into(),
                    points: passed,
                    colour: 2,
                    mark: Mark::Dot,
                },
                Series {
                    name: "mesh family: cancelled".into(),
                    points: cut,
                    colour: 3,
                    mark: Mark::Cross,
                },
            ]
            .into_iter()
            .chain(
                (!fault_families.is_empty())
                    .then_some([
                        Series {
                            name: "fault family: passed".into(),
                            points: fault_present,
                            colour: 4,
                            mark: Mark::Dot,
                        },
                        Series {
                            name: "fault family: cancelled".into(),
                            points: fault_cut,
                            colour: 5,
                            mark: Mark::Cross,
                        },
                    ])
                    .into_iter()
                    .flatten(),
            )
            .collect(),
            labels,
            x_range: Some((0.0, fmax)),
            y_range: None,
        },
    )
}

/// Ends a sentence with a full stop.
fn sentence(s: &str) -> String {
    let t = s.trim_end();
    if t.ends_with('.') {
        t.to_string()
    } else {
        format!("{t}.")
    }
}

/// The peaks to label, strongest first, leaving out those whose label would overlap a
/// stronger one's (every peak is still in the table).
fn spread(peaks: &[crate::compute::Peak], fmax: f64) -> Vec<&crate::compute::Peak> {
    let mut order: Vec<&crate::compute::Peak> = peaks.iter().collect();
    order.sort_by(|a, b| b.amplitude.total_cmp(&a.amplitude));
    let mut kept: Vec<&crate::compute::Peak> = Vec::new();
    for p in order {
        let clash = kept.iter().any(|k| {
            (k.hz - p.hz).abs() < 0.12 * fmax
                && (k.amplitude.log10() - p.amplitude.log10()).abs() < 0.3
        });
        if !clash {
            kept.push(p);
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::component_group;

    #[test]
    fn components_are_grouped_without_their_planet_number() {
        assert_eq!(component_group("sun"), "sun");
        assert_eq!(component_group("planet 2"), "planets");
        assert_eq!(component_group("planet bearing 3"), "planet bearings");
        assert_eq!(component_group("sun-planet mesh 1"), "sun-planet meshes");
        assert_eq!(component_group("ring support"), "ring support");
    }
}
