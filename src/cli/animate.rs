//! `slewlab animate FILE.h5`: the GIF of a run's stored shapes ([`crate::animate`]).

use super::input::{refuse_existing, CliError};
use crate::animate::{write_gif, Frame, Options};
use crate::io::shapes::Shapes;
use clap::Args;
use std::path::PathBuf;

/// Options of `animate`.
#[derive(Args, Debug, Clone)]
pub struct AnimateArgs {
    /// A run file with stored shapes (`slewlab run SCENARIO --save-shapes DT`).
    pub file: PathBuf,
    /// `hub` (the hub fixed) or `inertial` (the hub turning by theta).
    #[arg(long, default_value = "inertial")]
    pub frame: String,
    /// Frames per second of the GIF, 1 to 50.
    #[arg(long, default_value_t = 25)]
    pub fps: u32,
    /// Playback speed: simulated seconds per second of the GIF, > 0.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Deflection scale factor, > 0.
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// Width x height in pixels, each 64 to 4096.
    #[arg(long, default_value = "800x450")]
    pub size: String,
    /// The GIF [default: the file's name with .gif].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite an existing GIF.
    #[arg(long)]
    pub force: bool,
    /// Print only errors.
    #[arg(long, short)]
    pub quiet: bool,
}

pub fn run(a: &AnimateArgs) -> Result<(), CliError> {
    let frame = match a.frame.as_str() {
        "hub" => Frame::Hub,
        "inertial" => Frame::Inertial,
        other => {
            return Err(CliError::Input(format!(
                "`--frame` = {other}: must be `hub` or `inertial`"
            )))
        }
    };
    if !(1..=50).contains(&a.fps) {
        return Err(CliError::Input(format!(
            "`--fps` = {}: must be 1 to 50",
            a.fps
        )));
    }
    for (key, v) in [("--speed", a.speed), ("--scale", a.scale)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(CliError::Input(format!(
                "`{key}` = {v}: must be a number > 0"
            )));
        }
    }
    let size = a
        .size
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse::<u32>().ok()?, h.parse::<u32>().ok()?)))
        .filter(|&(w, h)| (64..=4096).contains(&w) && (64..=4096).contains(&h))
        .ok_or_else(|| {
            CliError::Input(format!(
                "`--size` = {}: must be WIDTHxHEIGHT, each 64 to 4096 pixels",
                a.size
            ))
        })?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| a.file.with_extension("gif"));
    refuse_existing(&[&out], a.force)?;
    let shapes = Shapes::read(&a.file).map_err(CliError::Input)?;
    let frames = crate::animate::frame_count(&shapes.time, a.fps, a.speed);
    if frames > crate::animate::MAX_FRAMES as f64 {
        return Err(CliError::Input(format!(
            "`--speed` = {}: {} s at {} fps take {frames:.0} frames; at most {} (raise --speed or lower --fps)",
            crate::short(a.speed),
            crate::short(shapes.time.last().unwrap_or(&0.0) - shapes.time[0]),
            a.fps,
            crate::animate::MAX_FRAMES
        )));
    }
    let o = Options {
        frame,
        fps: a.fps,
        speed: a.speed,
        scale: a.scale,
        size,
    };
    let t0 = std::time::Instant::now();
    let frames = write_gif(&out, &shapes, &o).map_err(|e| CliError::Run(e.to_string()))?;
    if !a.quiet {
        println!(
            "wrote {} ({frames} frames, {}x{}, {} fps, {}x real time, in {:.1} s)",
            out.display(),
            size.0,
            size.1,
            crate::short(crate::animate::frame_delay(a.fps).1),
            crate::short(a.speed),
            t0.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
