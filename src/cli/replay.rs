//! `endonav replay FILE [--out DIR] [--gif] [--json]`: replays a recording (see
//! [`crate::rl::recording`]) headless and says whether it reproduced the recorded tip
//! trajectory bit for bit, and if not, by how much it strayed; on another commit, platform
//! or CPU feature set it names what differs, since bit-for-bit holds only on the
//! recording's. With `--out` it draws the replay as the app does: one PNG per step (every
//! `--every`th), or with `--gif` one animated GIF.

use super::CliError;
use crate::app::frames::Frames;
use crate::rl::NavEnv;
use crate::rl::recording::{self, ReplayReport};
use std::path::PathBuf;

/// Options of `endonav replay`.
#[derive(Clone, Debug, clap::Args)]
pub struct ReplayArgs {
    /// The recording (from `eval --record`, the app or an autotest).
    pub file: PathBuf,
    /// Folder for the frames (PNGs, or replay.gif with --gif).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the frames as one animated GIF (DIR/replay.gif) instead of PNGs.
    #[arg(long)]
    pub gif: bool,
    /// Draw every Nth step.
    #[arg(long, default_value_t = 1)]
    pub every: usize,
    /// Frame width in pixels.
    #[arg(long = "width", default_value_t = 640)]
    pub width_px: u32,
    /// Frame height in pixels.
    #[arg(long = "height", default_value_t = 480)]
    pub height_px: u32,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Where the frames go.
enum Sink {
    None,
    Pngs(PathBuf),
    Gif(gif::Encoder<std::io::BufWriter<std::fs::File>>),
}

/// Runs the command and returns what to print.
pub fn run(args: &ReplayArgs) -> Result<String, CliError> {
    if args.every == 0 {
        return Err(CliError::input("--every must be at least 1"));
    }
    if args.gif && args.out.is_none() {
        return Err(CliError::input("--gif needs --out DIR"));
    }
    let (w, h) = (args.width_px, args.height_px);
    if !(16..=4096).contains(&w) || !(16..=4096).contains(&h) {
        return Err(CliError::input(
            "--width and --height must be 16..4096 pixels",
        ));
    }
    let rec = recording::load(&args.file)?;
    let mut sink = match &args.out {
        None => Sink::None,
        Some(dir) => {
            super::create_out_dir(dir)?;
            if args.gif {
                let path = dir.join("replay.gif");
                let file = std::fs::File::create(&path)
                    .map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
                let mut enc =
                    gif::Encoder::new(std::io::BufWriter::new(file), w as u16, h as u16, &[])
                        .map_err(|e| CliError::run(format!("gif: {e}")))?;
                enc.set_repeat(gif::Repeat::Infinite)
                    .map_err(|e| CliError::run(format!("gif: {e}")))?;
                Sink::Gif(enc)
            } else {
                Sink::Pngs(dir.clone())
            }
        }
    };
    let mut frames: Option<Frames> = None;
    let mut step = 0usize;
    // The GIF's frame delay, in its unit of 1/100 s.
    let delay = (rec.world.control_dt_s * args.every as f64 * 100.0)
        .round()
        .max(1.0) as u16;
    let policy_for = |name: &str| {
        crate::app::scenes::policy_named(name, rec.task)
            .map_err(|e| crate::rl::RlError::Policy(e.to_string()))
    };
    let report = recording::replay(&rec, &policy_for, |env: &NavEnv| -> Result<(), CliError> {
        step += 1;
        if matches!(sink, Sink::None) || !(step - 1).is_multiple_of(args.every) {
            return Ok(());
        }
        if frames.is_none() {
            frames = Some(Frames::new(env).map_err(crate::app::AppError::from)?);
        }
        let rgba = frames
            .as_mut()
            .expect("made above")
            .draw(env, w, h)
            .map_err(crate::app::AppError::from)?;
        match &mut sink {
            Sink::None => {}
            Sink::Pngs(dir) => {
                crate::app::save_png(&dir.join(format!("frame-{step:05}.png")), w, h, &rgba)?;
            }
            Sink::Gif(enc) => {
                let rgb: Vec<u8> = rgba
                    .chunks_exact(4)
                    .flat_map(|p| [p[0], p[1], p[2]])
                    .collect();
                let mut frame = gif::Frame::from_rgb_speed(w as u16, h as u16, &rgb, 10);
                frame.delay = delay;
                enc.write_frame(&frame)
                    .map_err(|e| CliError::run(format!("gif: {e}")))?;
            }
        }
        Ok(())
    })?;
    Ok(text(&report, args.json))
}

fn text(r: &ReplayReport, json: bool) -> String {
    if json {
        return serde_json::to_string_pretty(r).unwrap_or_default();
    }
    let mut out = format!(
        "{} steps replayed; final tip ({:.3}, {:.3}, {:.3}) mm\n",
        r.steps, r.final_tip_mm[0], r.final_tip_mm[1], r.final_tip_mm[2]
    );
    if r.training_frames > 0 {
        out += &format!(
            "{} frames of live training replayed by their slice schedule\n",
            r.training_frames
        );
    }
    if r.matches_recording {
        out += "matches the recording bit for bit";
    } else {
        out += &format!(
            "differs from the recording: largest tip deviation {:.3e} mm",
            r.max_tip_deviation_mm
        );
    }
    if !r.differences.is_empty() {
        out += &format!(
            "\n(bit for bit holds on the recording's machine kind; here: {})",
            r.differences.join("; ")
        );
    }
    out
}
