//! `slewlab animate`: an animated GIF of the hub and every beam's deflected shape from the
//! shapes a run stored (`run --save-shapes DT`, [`crate::io::shapes`]), with a deflection
//! scale factor and the time on each frame (issue 28).
//!
//! Frame k shows the stored shape nearest to `t = k speed / fps`, so frames are skipped (or
//! repeated) to play at `speed` times real time. In the hub frame the hub is fixed and each
//! beam lies along its root angle; in the inertial frame everything turns by theta. A point
//! at `x` on a beam at angle `phi` with deflection `w` is drawn at `x e + K w n`, with
//! `e = (cos phi, sin phi)` and `n = (-sin phi, cos phi)`: `w` is counterclockwise in the
//! beam's frame, and `K` the scale. Each tip carries a dot of its beam's colour.

use crate::io::shapes::Shapes;
use crate::plot::{register_embedded_font, PlotError};
use plotters::prelude::*;
use std::path::Path;

/// Which frame the motion is drawn in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Frame {
    /// The hub fixed, the beams along their root angles.
    Hub,
    /// The hub turning by theta.
    Inertial,
}

/// How to draw.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    pub frame: Frame,
    pub fps: u32,
    pub speed: f64,
    /// Deflection scale factor `K`.
    pub scale: f64,
    pub size: (u32, u32),
}

/// Each beam's tip colour, beam 1 first (pure colours, which a GIF palette keeps).
pub const TIP_COLOURS: [RGBColor; 4] = [RED, BLUE, RGBColor(0, 160, 0), MAGENTA];

/// Most frames a GIF takes.
pub const MAX_FRAMES: usize = 20_000;

/// A GIF's frame delay in centiseconds for `fps`, and the rate it plays at: GIF delays are
/// whole centiseconds, so 40 fps plays at 100/3.
pub fn frame_delay(fps: u32) -> (u16, f64) {
    let cs = (100.0 / f64::from(fps.max(1))).round().max(1.0) as u16;
    (cs, 100.0 / f64::from(cs))
}

/// How many frames `time` takes at `fps` and `speed` (at the rate the GIF plays).
pub fn frame_count(time: &[f64], fps: u32, speed: f64) -> f64 {
    let (Some(&t0), Some(&t1)) = (time.first(), time.last()) else {
        return 0.0;
    };
    ((t1 - t0) * frame_delay(fps).1 / speed + 1e-9).floor() + 1.0
}

/// The stored shape each frame shows: the nearest to `k speed / rate`, with the rate the GIF
/// plays at ([`frame_delay`]). At most [`MAX_FRAMES`].
pub fn frame_indices(time: &[f64], fps: u32, speed: f64) -> Vec<usize> {
    let Some(&t0) = time.first() else {
        return Vec::new();
    };
    let step = speed / frame_delay(fps).1;
    let frames = (frame_count(time, fps, speed) as usize).min(MAX_FRAMES);
    let mut j = 0;
    (0..frames)
        .map(|k| {
            let t = t0 + k as f64 * step;
            while j + 1 < time.len() && (time[j + 1] - t).abs() <= (time[j] - t).abs() {
                j += 1;
            }
            j
        })
        .collect()
}

/// Where the drawing puts beam `b`'s node `i` of shape `s` (m, in the chosen frame).
pub fn node_position(sh: &Shapes, o: &Options, s: usize, b: usize, i: usize) -> (f64, f64) {
    let turn = match o.frame {
        Frame::Hub => 0.0,
        Frame::Inertial => sh.theta[s],
    };
    let phi = sh.root_angle[b] + turn;
    let (sn, cs) = phi.sin_cos();
    let first: usize = sh.beam_nodes[..b].iter().sum();
    let (x, w) = (sh.x[first + i], o.scale * sh.w[s][first + i]);
    let (hx, hy) = hub_centre(sh, o, s);
    (hx + x * cs - w * sn, hy + x * sn + w * cs)
}

/// Where the drawing puts the hub centre of shape `s`: a free hub's position in the
/// inertial frame (to scale: the deflection scale is the beams' alone), else the origin.
pub fn hub_centre(sh: &Shapes, o: &Options, s: usize) -> (f64, f64) {
    match (&sh.hub, o.frame) {
        (Some((x, y)), Frame::Inertial) => (x[s], y[s]),
        _ => (0.0, 0.0),
    }
}

/// The half-height of the square view (m): the longest beam with its largest scaled
/// deflection, and a margin.
pub fn view_radius(sh: &Shapes, scale: f64) -> f64 {
    let reach = sh.x.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
    let w = sh.w.iter().flatten().fold(0.0f64, |a, &w| a.max(w.abs()));
    let drift = sh.hub.as_ref().map_or(0.0, |(x, y)| {
        x.iter().zip(y).fold(0.0f64, |a, (x, y)| a.max(x.hypot(*y)))
    });
    1.12 * (reach + scale * w + drift).max(1e-9)
}

/// Writes the GIF to `path` and returns its number of frames.
pub fn write_gif(path: &Path, sh: &Shapes, o: &Options) -> Result<usize, PlotError> {
    let err = |e: &dyn std::fmt::Display| PlotError {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    register_embedded_font();
    let frames = frame_indices(&sh.time, o.fps, o.speed);
    // plotters takes milliseconds and writes whole centiseconds.
    let delay = 10 * u32::from(frame_delay(o.fps).0);
    let root = BitMapBackend::gif(path, o.size, delay)
        .map_err(|e| err(&e))?
        .into_drawing_area();
    let r = view_radius(sh, o.scale);
    let aspect = f64::from(o.size.0) / f64::from(o.size.1.max(1));
    let l0 = sh.x.first().copied().unwrap_or(0.0).abs();
    let frame_word = match o.frame {
        Frame::Hub => "hub frame",
        Frame::Inertial => "inertial frame",
    };
    for &s in &frames {
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .margin(10)
            .build_cartesian_2d(-r * aspect..r * aspect, -r..r)
            .map_err(|e| err(&e))?;
        // The hub: a disc of the first root's radius and a spoke along its x axis.
        let turn = if o.frame == Frame::Inertial {
            sh.theta[s]
        } else {
            0.0
        };
        let (cx, cy) = hub_centre(sh, o, s);
        let hub: Vec<(f64, f64)> = (0..=48)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 48.0;
                (cx + l0 * a.cos(), cy + l0 * a.sin())
            })
            .collect();
        chart
            .draw_series(std::iter::once(Polygon::new(
                hub,
                RGBColor(200, 200, 210).filled(),
            )))
            .map_err(|e| err(&e))?;
        chart
            .draw_series(LineSeries::new(
                [(cx, cy), (cx + l0 * turn.cos(), cy + l0 * turn.sin())],
                BLACK.stroke_width(2),
            ))
            .map_err(|e| err(&e))?;
        for (b, &n) in sh.beam_nodes.iter().enumerate() {
            let pts: Vec<(f64, f64)> = (0..n).map(|i| node_position(sh, o, s, b, i)).collect();
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), BLACK.stroke_width(3)))
                .map_err(|e| err(&e))?;
            let tip = pts[n - 1];
            let colour = TIP_COLOURS[b % TIP_COLOURS.len()];
            chart
                .draw_series(std::iter::once(Circle::new(tip, 6, colour.filled())))
                .map_err(|e| err(&e))?;
        }
        let label = format!(
            "t = {:.2} s   theta = {:+.4} rad   deflection x {}   ({frame_word})",
            sh.time[s],
            sh.theta[s],
            crate::short(o.scale)
        );
        root.draw_text(
            &label,
            &("sans-serif", 18).into_font().color(&BLACK),
            (14, 10),
        )
        .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(frames.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_follow_the_playback_speed() {
        let time: Vec<f64> = (0..=300).map(|k| k as f64 * 0.01).collect();
        // 3 s at 25 fps and twice real time: 1.5 s of playback, 38 frames, 0.08 s apart.
        let f = frame_indices(&time, 25, 2.0);
        assert_eq!(f.len(), 38);
        assert_eq!((f[0], f[1], f[37]), (0, 8, 296));
        // Slower than the stored shapes: frames repeat.
        let f = frame_indices(&time, 25, 0.1);
        assert_eq!(f.len(), 751);
        assert_eq!(&f[..3], &[0, 0, 1]);
    }

    // A free hub's beams are drawn from its moving centre in the inertial frame, and from the
    // origin in the hub's own.
    #[test]
    fn a_free_hub_carries_its_beams_in_the_inertial_frame() {
        let sh = Shapes {
            time: vec![0.0, 1.0],
            theta: vec![0.0, std::f64::consts::FRAC_PI_2],
            w: vec![vec![0.0; 4], vec![0.0, 0.0, 0.0, 0.1]],
            x: vec![0.1, 1.1, 0.1, 0.7],
            beam_nodes: vec![2, 2],
            root_angle: vec![0.0, std::f64::consts::PI],
            hub: Some((vec![0.0, 0.03], vec![0.0, -0.04])),
        };
        let mut o = Options {
            frame: Frame::Inertial,
            fps: 25,
            speed: 1.0,
            scale: 1.0,
            size: (100, 100),
        };
        // Beam 2's tip at t = 1: along -y (pi + pi/2), deflected 0.1 counterclockwise (+x),
        // from the hub at (0.03, -0.04).
        let (x, y) = node_position(&sh, &o, 1, 1, 1);
        assert!((x - (0.03 + 0.1)).abs() < 1e-12 && (y - (-0.04 - 0.7)).abs() < 1e-12);
        o.frame = Frame::Hub;
        let (x, y) = node_position(&sh, &o, 1, 1, 1);
        assert!(
            (x + 0.7).abs() < 1e-12 && (y + 0.1).abs() < 1e-12,
            "{x} {y}"
        );
        assert!(view_radius(&sh, 1.0) > 1.12 * (1.1 + 0.1));
    }
}
