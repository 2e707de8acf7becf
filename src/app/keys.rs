//! The keyboard map, as data: the frame loop reads held keys and presses through it, the
//! help overlay (F1 or H) lists it, and autotest scripts name keys the same way (egui key
//! names: `Q`, `Space`, `ArrowUp`, `F1`, ...). MuJoCo viewer habits: Space pauses, the
//! right arrow single-steps, `-` and `=` halve and double the speed, Backspace resets.

use super::core::{Command, HeldKeys, Mode};
use super::error::AppError;
use egui::Key;

/// Keys held down that drive the robot: (key, tendon or axis, pull = true).
const HOLD: [(Key, Hold); 10] = [
    (Key::Q, Hold::Pull(0)),
    (Key::A, Hold::Release(0)),
    (Key::W, Hold::Pull(1)),
    (Key::S, Hold::Release(1)),
    (Key::E, Hold::Pull(2)),
    (Key::D, Hold::Release(2)),
    (Key::R, Hold::Pull(3)),
    (Key::F, Hold::Release(3)),
    (Key::ArrowUp, Hold::Insert),
    (Key::ArrowDown, Hold::Retract),
];

#[derive(Clone, Copy)]
enum Hold {
    Pull(usize),
    Release(usize),
    Insert,
    Retract,
}

/// The held keys' effect, given which keys are down.
pub fn held(is_down: impl Fn(Key) -> bool) -> HeldKeys {
    let mut keys = HeldKeys::default();
    for (key, what) in HOLD {
        if is_down(key) {
            match what {
                Hold::Pull(k) => keys.pull[k] = true,
                Hold::Release(k) => keys.release[k] = true,
                Hold::Insert => keys.insert = true,
                Hold::Retract => keys.retract = true,
            }
        }
    }
    keys
}

/// The command a key press gives, if any.
pub fn pressed(key: Key) -> Option<Command> {
    Some(match key {
        Key::Space => Command::TogglePause,
        Key::ArrowRight => Command::SingleStep,
        Key::Equals | Key::Plus => Command::Faster,
        Key::Minus => Command::Slower,
        Key::Backspace => Command::ResetRobot,
        Key::V => Command::CycleView,
        Key::Home | Key::Num0 => Command::ResetCamera,
        Key::B => Command::FrameRobot,
        Key::I => Command::ToggleTipView,
        Key::F1 | Key::H => Command::ToggleHelp,
        Key::P | Key::F12 => Command::Screenshot,
        Key::Num1 => Command::SetMode(Mode::Teleop),
        Key::Num2 => Command::SetMode(Mode::Policy),
        Key::Num3 => Command::SetMode(Mode::Training),
        Key::N => Command::RandomTarget,
        Key::C => Command::Circle,
        Key::T => Command::StartTraining { from_policy: true },
        Key::Y => Command::ToggleTraining,
        _ => return None,
    })
}

/// Every key and what it does, for the help overlay and the README.
pub const HELP: [(&str, &str); 25] = [
    ("Q / A", "pull / release tendon 0 (+x)"),
    ("W / S", "pull / release tendon 1 (-y)"),
    ("E / D", "pull / release tendon 2 (-x)"),
    ("R / F", "pull / release tendon 3 (+y)"),
    ("Up / Down", "insert / retract the robot"),
    ("Backspace", "reset the robot to rest"),
    ("Space", "pause / resume"),
    ("Right", "single step (pauses)"),
    ("= / -", "simulation speed x2 / x0.5"),
    ("1 / 2 / 3", "mode: teleoperation / policy / training"),
    (
        "click",
        "set the target (the policy drives to it in policy mode)",
    ),
    (
        "Shift+click",
        "add a waypoint: the policy follows them in order",
    ),
    ("drag / right-drag", "orbit / pan the camera"),
    ("Ctrl+drag", "pull the robot with a spring (force in N)"),
    ("wheel", "zoom"),
    ("Home or 0", "reset the camera"),
    ("B", "frame the whole robot"),
    ("V", "view: surface / tets / cut"),
    ("I", "the tip camera's picture (the endoscope's view)"),
    ("N", "random target, driven by the policy"),
    ("C", "the Fig. 8 circle with the policy"),
    ("T", "train, starting from the loaded policy"),
    ("Y", "pause / resume training"),
    ("P or F12", "save a screenshot"),
    ("F1 or H", "this help"),
];

/// Parses a key name of an autotest script (egui's names, e.g. `Q`, `Space`, `ArrowUp`).
pub fn parse(name: &str) -> Result<Key, AppError> {
    Key::from_name(name).ok_or_else(|| AppError::Input(format!("unknown key '{name}'")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_tendon_has_a_pull_and_a_release_key() {
        for k in 0..4 {
            let pulls = HOLD
                .iter()
                .filter(|(_, h)| matches!(h, Hold::Pull(j) if *j == k))
                .count();
            let releases = HOLD
                .iter()
                .filter(|(_, h)| matches!(h, Hold::Release(j) if *j == k))
                .count();
            assert_eq!((pulls, releases), (1, 1));
        }
        let keys = held(|k| k == Key::W || k == Key::ArrowUp);
        assert_eq!(keys.action(), [0.0, 1.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn held_and_pressed_keys_do_not_clash() {
        for (key, _) in HOLD {
            assert!(pressed(key).is_none(), "{key:?} is both held and pressed");
        }
        assert_eq!(parse("Space").ok(), Some(Key::Space));
        assert!(parse("Spacebar").is_err());
    }
}
