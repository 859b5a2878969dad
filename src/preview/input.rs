//! What keys and mouse gestures do, independent of the window system: key names map to
//! [`Action`]s (the window's key events and a camera path's `keys = [...]` go through the
//! same [`action_for_key`]), held movement keys become a fly velocity, and a mouse press
//! becomes either a drag (camera move) or a click (pick).

/// Something the user asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Action {
    /// Daylight-factor bands on/off.
    ToggleBands,
    /// Direct light only / direct + interreflection.
    ToggleIndirect,
    /// Brighter picture (lower white luminance).
    ExposureUp,
    /// Darker picture.
    ExposureDown,
    /// Back to automatic exposure.
    ExposureAuto,
    /// Print the camera as a `[camera]` TOML block.
    PrintCamera,
    /// On-screen text on/off.
    ToggleHud,
    /// Back to the scene's camera.
    ResetCamera,
    /// Forget the picked point.
    ClearPick,
    /// Close the window.
    Quit,
}

/// The action of a key, by the text it types (case-insensitive) or its name
/// (`"Escape"`, `"F1"`, …). Movement keys (W A S D Q E) are not actions: see [`Held`].
pub(crate) fn action_for_key(key: &str) -> Option<Action> {
    Some(match key.to_ascii_lowercase().as_str() {
        "b" | "f" => Action::ToggleBands,
        "i" => Action::ToggleIndirect,
        "+" | "=" | "]" => Action::ExposureUp,
        "-" | "_" | "[" => Action::ExposureDown,
        "0" => Action::ExposureAuto,
        "c" | "p" => Action::PrintCamera,
        "h" | "f1" => Action::ToggleHud,
        "r" | "home" => Action::ResetCamera,
        "x" | "backspace" | "delete" => Action::ClearPick,
        "escape" => Action::Quit,
        _ => return None,
    })
}

/// The keys, for the on-screen help (shown when the window is wide enough).
pub(crate) const HELP: [&str; 3] = [
    "drag: orbit  right-drag: look  wheel: zoom  WASD QE: fly",
    "click: pick  B: DF bands  I: indirect  + - 0: exposure",
    "C: print camera  R: reset  H: hide text  Esc: quit",
];

/// A movement key.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum MoveKey {
    /// W.
    Forward,
    /// S.
    Back,
    /// A.
    Left,
    /// D.
    Right,
    /// E.
    Up,
    /// Q.
    Down,
    /// Shift (faster).
    Fast,
}

/// Which movement keys are held.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Held {
    forward: bool,
    back: bool,
    left: bool,
    right: bool,
    up: bool,
    down: bool,
    fast: bool,
}

impl Held {
    /// A key went down (`pressed`) or up.
    pub(crate) fn set(&mut self, key: MoveKey, pressed: bool) {
        match key {
            MoveKey::Forward => self.forward = pressed,
            MoveKey::Back => self.back = pressed,
            MoveKey::Left => self.left = pressed,
            MoveKey::Right => self.right = pressed,
            MoveKey::Up => self.up = pressed,
            MoveKey::Down => self.down = pressed,
            MoveKey::Fast => self.fast = pressed,
        }
    }

    /// Everything released (the window lost focus).
    pub(crate) fn clear(&mut self) {
        *self = Held::default();
    }

    /// (forward, right, up) in units of the fly speed; zero when nothing is held.
    pub(crate) fn velocity(&self) -> (f64, f64, f64) {
        let axis = |p: bool, n: bool| (p as i32 - n as i32) as f64;
        let k = if self.fast { 3.0 } else { 1.0 };
        (
            k * axis(self.forward, self.back),
            k * axis(self.right, self.left),
            k * axis(self.up, self.down),
        )
    }

    /// Whether any movement key is held.
    pub(crate) fn moving(&self) -> bool {
        self.velocity() != (0.0, 0.0, 0.0)
    }
}

/// Mouse buttons the preview uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Button {
    /// Left: orbit, or pick on a click.
    Left,
    /// Right (or middle): look around.
    Right,
}

/// How far (pixels) the pointer may travel between press and release for a click.
pub(crate) const CLICK_SLOP: f64 = 4.0;

/// The pointer and the press in progress.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Mouse {
    /// Last pointer position (window pixels), if known.
    pub pos: Option<(f64, f64)>,
    press: Option<(Button, (f64, f64), bool)>,
}

/// What a pointer event amounts to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Gesture {
    /// Nothing to do.
    None,
    /// Drag by (dx, dy) pixels with this button held.
    Drag(Button, f64, f64),
    /// A click (press and release without moving) at this position.
    Click(f64, f64),
}

impl Mouse {
    /// The pointer moved to `pos`.
    pub(crate) fn moved(&mut self, pos: (f64, f64)) -> Gesture {
        let prev = self.pos.replace(pos);
        let Some((button, start, dragging)) = self.press.as_mut() else {
            return Gesture::None;
        };
        if !*dragging && ((pos.0 - start.0).powi(2) + (pos.1 - start.1).powi(2)).sqrt() > CLICK_SLOP
        {
            *dragging = true;
        }
        match (prev, *dragging) {
            (Some(p), true) => Gesture::Drag(*button, pos.0 - p.0, pos.1 - p.1),
            _ => Gesture::None,
        }
    }

    /// A button went down.
    pub(crate) fn pressed(&mut self, button: Button) {
        if let Some(pos) = self.pos {
            self.press = Some((button, pos, false));
        }
    }

    /// A button went up.
    pub(crate) fn released(&mut self, button: Button) -> Gesture {
        match self.press.take() {
            Some((b, start, false)) if b == button && button == Button::Left => {
                Gesture::Click(start.0, start.1)
            }
            _ => Gesture::None,
        }
    }

    /// Whether a drag is in progress.
    pub(crate) fn dragging(&self) -> bool {
        matches!(self.press, Some((_, _, true)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_map_case_insensitively() {
        assert_eq!(action_for_key("B"), Some(Action::ToggleBands));
        assert_eq!(action_for_key("b"), Some(Action::ToggleBands));
        assert_eq!(action_for_key("+"), Some(Action::ExposureUp));
        assert_eq!(action_for_key("Escape"), Some(Action::Quit));
        assert_eq!(action_for_key("w"), None);
    }

    #[test]
    fn held_keys_give_velocity() {
        let mut h = Held::default();
        assert!(!h.moving());
        h.set(MoveKey::Forward, true);
        h.set(MoveKey::Left, true);
        assert_eq!(h.velocity(), (1.0, -1.0, 0.0));
        h.set(MoveKey::Fast, true);
        assert_eq!(h.velocity(), (3.0, -3.0, 0.0));
        h.set(MoveKey::Back, true);
        assert_eq!(h.velocity().0, 0.0);
        h.clear();
        assert!(!h.moving());
    }

    #[test]
    fn click_versus_drag() {
        let mut m = Mouse::default();
        m.moved((10.0, 10.0));
        m.pressed(Button::Left);
        assert_eq!(m.moved((11.0, 10.0)), Gesture::None);
        assert_eq!(m.released(Button::Left), Gesture::Click(10.0, 10.0));
        m.pressed(Button::Left);
        assert_eq!(m.moved((20.0, 10.0)), Gesture::Drag(Button::Left, 9.0, 0.0));
        assert!(m.dragging());
        assert_eq!(m.moved((21.0, 12.0)), Gesture::Drag(Button::Left, 1.0, 2.0));
        assert_eq!(m.released(Button::Left), Gesture::None);
        m.pressed(Button::Right);
        assert_eq!(m.released(Button::Right), Gesture::None);
    }
}
