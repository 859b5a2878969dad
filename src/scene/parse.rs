//! TOML text → validated [`Scene`].
//!
//! The file is first read into raw `serde` structs that mirror it one to one
//! (`deny_unknown_fields`: an unknown key is an error, nothing is silently dropped), then
//! converted entry by entry, checking every rule of `SCENE_FORMAT.md`; the geometric rules
//! live in [`super::validate`]. Every failure is an [`Error::Scene`] naming the file, the
//! entry (`room`, `window[0]`, `object "desk"`, `exterior[1]`, ...) and the problem.
//!
//! Defaults and additions to the format (also listed at the end of `docs/SCENE_FORMAT.md`):
//! - no `[sky]` section: a uniform sky of 1000 cd/m²; with `[sky]`, exactly one of
//!   `luminance` (cd/m², ≥ 0) and `horizontal_illuminance` (E_h in lux, > 0, at most
//!   1e6) is required and `model` defaults to `"uniform"`; E_h is stored as the luminance
//!   it implies (L0 = E_h/π uniform, Lz = 9 E_h/(7π) CIE overcast);
//! - no `[ground]`: no ground (nothing is seen below the horizon);
//! - `window.transmittance` defaults to 1;
//! - no `[interreflection]`: `bounces = 0`, `patch_size = 0.25`; inside the section both
//!   keys are optional with the same defaults; `bounces` is an integer ≥ 0 or `"converge"`,
//!   `patch_size` a finite number > 0;
//! - `[camera]`: `eye` and `look_at` are required; `up` defaults to `[0, 0, 1]`, `fov_deg`
//!   to 60 (0 < fov < 180), `width`/`height` to 512 (integers 1..=16384); `eye` must be
//!   strictly inside the room and not inside an interior object, `look_at` must differ
//!   from `eye` and `up` must not be parallel to the view direction;
//! - room `reflectance` is a number or a table `{ floor, ceiling, walls }` for box and
//!   polyhedron rooms alike; a face is a floor when its outward normal has z < -0.7, a
//!   ceiling when z > 0.7, otherwise a wall;
//! - with `[ground]`, the room and every object and exterior must lie on or above the
//!   ground plane z = 0 (within the tolerance);
//! - windows of one scene must not overlap each other, interior objects must not share
//!   volume (touching is allowed), exterior objects must not overlap;
//! - object and exterior names default to `object[i]` / `exterior[i]` (0-based, file order);
//! - `[site]` is optional: `latitude` (−90 … 90) and `longitude` (−180 … 180) are
//!   required in it, `north_deg` (true north clockwise from +y, −360 … 360) defaults to 0;
//! - the tolerance of all geometric tests is 1e-6 × max(1 m, room diameter); window
//!   vertices are projected onto the plane of their room face;
//! - `[[window]] frame` cuts a window into panes and `[room] wall_thickness` gives it
//!   reveals (exterior objects); both are built in [`super::openings`];
//! - `mesh = "PATH.obj"` (with `units`) is a shape key of `[room]`, `[[object]]` and
//!   `[[exterior]]`, relative to the scene file's directory: an object or exterior mesh
//!   becomes one entry per convex face piece ([`expand_mesh`], [`super::mesh`]), a room
//!   mesh must be convex.

use super::mesh;
use super::model::*;
use super::openings::{self, Frame, MAX_BARS};
use super::plan;
use super::validate::{self, Msg};
use crate::geometry::{check_convex_polygon, ConvexSolid};
use crate::{Error, Result};
use glam::{DVec2, DVec3};
use serde::Deserialize;
use std::collections::HashMap;
use std::path::Path;

/// The largest scene file read, in bytes: a scene of 10 000 objects is under 2 MiB; the
/// cap keeps `/dev/zero` or a wrong file from growing without bound.
pub const SCENE_BYTES_MAX: u64 = 16 << 20;

/// Reads and validates a scene file. A file that cannot be read is an [`Error::Io`];
/// anything wrong with its contents (including invalid UTF-8, or more than
/// [`SCENE_BYTES_MAX`] bytes) is an [`Error::Scene`].
pub fn load(path: &Path) -> Result<Scene> {
    use std::io::Read;
    let io_err = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(SCENE_BYTES_MAX + 1).read_to_end(&mut bytes))
        .map_err(io_err)?;
    if bytes.len() as u64 > SCENE_BYTES_MAX {
        return Err(Error::scene(
            path.display(),
            "toml",
            format!(
                "the file is larger than {} MiB: is it a scene file?",
                SCENE_BYTES_MAX >> 20
            ),
        ));
    }
    parse_bytes(&bytes, path)
}

/// Parses and validates a scene from a file's bytes; invalid UTF-8 is an [`Error::Scene`]
/// naming the first bad byte. `source` names the file in messages.
pub fn parse_bytes(bytes: &[u8], source: &Path) -> Result<Scene> {
    match std::str::from_utf8(bytes) {
        Ok(text) => parse_str(text, source),
        Err(e) => Err(Error::scene(
            source.display(),
            "toml",
            format!(
                "the file is not valid UTF-8 text (byte {})",
                e.valid_up_to()
            ),
        )),
    }
}

/// Parses and validates a scene from TOML text; `source` names the file in messages and
/// becomes [`Scene::source`]. Never panics; every problem is an [`Error::Scene`].
///
/// Without a `[sky]` section the sky is uniform with L0 = 1000 cd/m²; the other defaults
/// and the rules added to the format are listed in this module's documentation.
pub fn parse_str(text: &str, source: &Path) -> Result<Scene> {
    let file = source.display().to_string();
    let err = |entry: &str, msg: String| Error::scene(&file, entry, msg);
    let raw: RawScene = toml::from_str(text).map_err(|e| toml_error(text, &file, &e))?;

    // The sky: absent = uniform 1000 cd/m².
    let sky = match raw.sky {
        None => Sky {
            model: SkyModel::Uniform,
            luminance: 1000.0,
        },
        Some(s) => convert_sky(s).map_err(|m| err("sky", m))?,
    };
    let ground_reflectance = match raw.ground {
        None => None,
        Some(g) => Some(convert_ground(g).map_err(|m| err("ground", m))?),
    };

    let raw_room = raw.room.ok_or_else(|| {
        err(
            "room",
            "the scene has no [room] section; every scene needs one".into(),
        )
    })?;
    let raw_thickness = raw_room.wall_thickness.clone();
    let raw_facade = raw_room.facade_reflectance;
    // Mesh paths are relative to the scene file's directory (`<string>`: the current one).
    let base = source.parent().unwrap_or(Path::new(""));
    let mut room = convert_room(raw_room, base, &err)?;
    if let Some(r) = raw_facade {
        let r = in_unit("facade_reflectance", r).map_err(|m| err("room", m))?;
        match &mut room.plan {
            Some(plan) => plan.facade_reflectance = Some(r),
            None => {
                return Err(err(
                    "room",
                    "`facade_reflectance` is the outer side of a non-convex room's notch \
                     walls (seen through a window in one of them); this room is convex"
                        .into(),
                ))
            }
        }
    }
    let tol = validate::tolerance(&room.solid);
    let face_thickness = wall_thickness(raw_thickness, &room).map_err(|m| err("room", m))?;

    // Counts are bounded before any geometry is built from them.
    for (what, entry, n, max) in [
        ("windows", "window", raw.window.len(), MAX_WINDOWS),
        ("interior objects", "object", raw.object.len(), MAX_OBJECTS),
        (
            "exterior objects",
            "exterior",
            raw.exterior.len(),
            MAX_EXTERIORS,
        ),
    ] {
        if n > max {
            return Err(err(
                &format!("{entry}[{max}]"),
                format!("the scene has {n} {what}; at most {max} are allowed"),
            ));
        }
    }
    let (windows, reveals) = convert_windows(raw.window, &room, &face_thickness, tol, &err)?;
    if raw.exterior.len() + reveals.len() > MAX_EXTERIORS {
        return Err(err(
            "room.wall_thickness",
            format!(
                "the scene has {} exterior objects and its thick walls add {} reveals; at most \
                 {MAX_EXTERIORS} exterior objects are allowed",
                raw.exterior.len(),
                reveals.len()
            ),
        ));
    }

    let mut objects = Vec::with_capacity(raw.object.len());
    let mut object_entries = Vec::with_capacity(raw.object.len());
    let mut count = Count::new("interior objects", raw.object.len(), MAX_OBJECTS);
    for (i, o) in raw.object.into_iter().enumerate() {
        let (entry, name) = entry_and_name("object", i, o.name.as_deref());
        for (o, name, entry) in expand_mesh(o, entry, name, base, tol, &mut count, &err)? {
            let object = convert_object(o, name, &room, tol).map_err(|m| err(&entry, m))?;
            objects.push(object);
            object_entries.push(entry);
        }
    }
    // A window in a notch wall: the notch blocks are cut at its wall's plane (once per
    // such wall, so their number is bounded first).
    check_notch_window_walls(&room, &windows, &err)?;
    let windowed = super::model::windowed_notch_walls(&windows);
    // At the reach `Scene::object_hides_notch_wall` allows, not at the (larger) length
    // tolerance: a block reaching across by less than that but more than the reach would
    // be kept whole and hide the window with all of it.
    let reach = room.notch_plane_reach();
    if let Some(plan) = room.plan.as_mut().filter(|_| !windowed.is_empty()) {
        plan::cut_notches(plan, &windowed, reach).map_err(|m| err("room", m))?;
    }
    // A non-convex room's notches are opaque interior objects (see `plan`), after the
    // file's own so that those keep their indices; checked first, so that an object
    // reaching into a notch is the one named.
    let notches = notch_objects(&room);
    let object_solids: Vec<&ConvexSolid> =
        notches.iter().chain(&objects).map(|o| &o.solid).collect();
    let entries: Vec<String> = notches
        .iter()
        .map(|o| o.name.clone())
        .chain(object_entries.iter().cloned())
        .collect();
    disjoint(
        &object_solids,
        &entries,
        validate::objects_overlap,
        tol,
        &err,
    )?;
    // An object reaching across the plane of a notch wall that holds a window is cut
    // there: the part on the room's side may hide that window, the part beyond cannot.
    if let Some(plan) = room.plan.as_ref().filter(|_| !windowed.is_empty()) {
        (objects, object_entries) =
            plan::cut_objects(plan, &windowed, objects, object_entries, reach)
                .map_err(|(entry, m)| err(&entry, m))?;
        if objects.len() + notches.len() > MAX_OBJECTS {
            return Err(err(
                "object",
                format!(
                    "cut at the planes of the notch walls that hold windows, the interior \
                     objects and the notch blocks are {} pieces; at most {MAX_OBJECTS} are \
                     allowed",
                    objects.len() + notches.len()
                ),
            ));
        }
    }
    objects.extend(notches);

    let mut exteriors = Vec::with_capacity(raw.exterior.len());
    let mut exterior_entries = Vec::with_capacity(raw.exterior.len());
    let mut count = Count::new("exterior objects", raw.exterior.len(), MAX_EXTERIORS);
    for (i, x) in raw.exterior.into_iter().enumerate() {
        let (entry, name) = entry_and_name("exterior", i, x.name.as_deref());
        for (x, name, entry) in expand_mesh(x, entry, name, base, tol, &mut count, &err)? {
            let exterior = convert_exterior(x, name, &room, tol).map_err(|m| err(&entry, m))?;
            exteriors.push(exterior);
            exterior_entries.push(entry);
        }
    }
    // The reveals of thick walls are exterior objects too: after the file's own, so that an
    // exterior reaching into an opening is named against the reveal it enters.
    for exterior in reveals {
        exterior_entries.push(exterior.name.clone());
        exteriors.push(exterior);
    }

    let exterior_solids: Vec<&ConvexSolid> = exteriors.iter().map(|x| &x.solid).collect();
    disjoint(
        &exterior_solids,
        &exterior_entries,
        validate::exteriors_overlap,
        tol,
        &err,
    )?;
    if ground_reflectance.is_some() {
        let solids = std::iter::once((&room.solid, "room"))
            .chain(
                objects
                    .iter()
                    .map(|o| &o.solid)
                    .zip(object_entries.iter().map(|e| e.as_str())),
            )
            .chain(
                exteriors
                    .iter()
                    .map(|x| &x.solid)
                    .zip(exterior_entries.iter().map(|e| e.as_str())),
            );
        above_ground(solids, tol, &err)?;
    }

    let camera = match raw.camera {
        None => None,
        Some(c) => Some(convert_camera(c, &room, &objects, tol).map_err(|m| err("camera", m))?),
    };

    let interreflection = match raw.interreflection {
        None => Interreflection {
            bounces: Bounces::Fixed(0),
            patch_size: 0.25,
        },
        Some(r) => convert_interreflection(r).map_err(|m| err("interreflection", m))?,
    };

    if interreflection.bounces != Bounces::Fixed(0) {
        validate::patch_budget(&room, &objects, interreflection.patch_size)
            .map_err(|m| err("interreflection", m))?;
    }

    let site = match raw.site {
        None => None,
        Some(s) => Some(convert_site(s).map_err(|m| err("site", m))?),
    };

    // Reflectance exteriors get their luminances once every exterior exists.
    crate::exterior_light::resolve(Scene {
        source: source.to_path_buf(),
        name: raw.name,
        sky,
        ground_reflectance,
        room,
        windows,
        objects,
        exteriors,
        camera,
        interreflection,
        site,
        warnings: Vec::new(),
    })
}

/// The windows, each converted and placed in its room face; then the added rule that
/// windows do not overlap; then each framed window cut into its panes, and the reveals of
/// every window in a thick wall (as exterior objects, with their entry names).
fn convert_windows(
    raw: Vec<RawWindow>,
    room: &Room,
    face_thickness: &[f64],
    tol: f64,
    err: &impl Fn(&str, String) -> Error,
) -> Result<(Vec<Window>, Vec<Exterior>)> {
    let mut openings = Vec::with_capacity(raw.len());
    let mut frames = Vec::with_capacity(raw.len());
    for (i, mut w) in raw.into_iter().enumerate() {
        let entry = format!("window[{i}]");
        let frame = match w.frame.take() {
            None => None,
            Some(f) => Some(convert_frame(f).map_err(|m| err(&entry, m))?),
        };
        let mut opening = convert_window(w, room, tol).map_err(|m| err(&entry, m))?;
        if opening.notch_wall.is_none() {
            plan::window_clear_of_notches(room, &opening.polygon, tol)
                .map_err(|m| err(&entry, m))?;
        } else if room
            .plan
            .as_ref()
            .is_some_and(|p| p.facade_reflectance.is_none())
            && facade_seen_through(room, opening.notch_wall)
        {
            return Err(err(
                &entry,
                "lies in a notch wall of the non-convex room, so through it the room's own \
                 facade is seen: give its reflectance as `[room] facade_reflectance` (the \
                 luminance is then computed from the sky and ground light the facade \
                 receives)"
                    .into(),
            ));
        }
        opening.opening = i;
        opening.depth = match opening.notch_wall {
            None => face_thickness[opening.room_face],
            Some(k) => block_face_value(room, k, face_thickness),
        };
        openings.push(opening);
        frames.push(frame);
    }
    if let Some((i, j, area)) = validate::find_window_overlap(&openings, tol) {
        return Err(err(
            &format!("window[{j}]"),
            format!(
                "overlaps window[{i}] (shared area {} m²); windows must not overlap",
                fmt_num(area)
            ),
        ));
    }
    // Panes are counted before any is built.
    let panes: usize = frames
        .iter()
        .map(|f| openings::pane_budget(f.as_ref()))
        .sum();
    openings::check_window_budget(panes).map_err(|m| err("window", m))?;
    let mut windows = Vec::with_capacity(panes);
    let mut reveals = Vec::new();
    for (i, (opening, frame)) in openings.into_iter().zip(frames).enumerate() {
        let entry = format!("window[{i}]");
        if opening.depth > 0.0 {
            let outward = -opening.plane.normal;
            let solids = openings::reveals(&opening.polygon, outward, opening.depth)
                .map_err(|m| err(&entry, m))?;
            let reflectance = match opening.notch_wall {
                None => room.face_reflectance[opening.room_face],
                Some(k) => block_face_value(room, k, &room.face_reflectance),
            };
            for (k, solid) in solids.into_iter().enumerate() {
                reveals.push(Exterior {
                    name: format!("{entry} reveal {k}"),
                    solid,
                    luminance: 0.0,
                    luminance_back: 0.0,
                    reflectance: Some(reflectance),
                });
            }
        }
        match frame {
            None => windows.push(opening),
            Some(f) => {
                windows.extend(openings::panes(&opening, &f, tol).map_err(|m| err(&entry, m))?)
            }
        }
    }
    Ok((windows, reveals))
}

/// Added rules: exterior objects are pairwise disjoint, interior objects share no volume.
/// The later one of the first overlapping pair is the entry; `message` names the earlier.
fn disjoint(
    solids: &[&ConvexSolid],
    entries: &[String],
    message: fn(&str, f64) -> String,
    tol: f64,
    err: &impl Fn(&str, String) -> Error,
) -> Result<()> {
    match validate::first_overlap(solids, tol) {
        None => Ok(()),
        Some((i, j, depth)) => Err(err(&entries[j], message(&entries[i], depth))),
    }
}

/// Added rule: with a ground, nothing may reach below z = 0 (the room, then the objects,
/// then the exterior objects, each with its entry name).
fn above_ground<'a>(
    solids: impl Iterator<Item = (&'a ConvexSolid, &'a str)>,
    tol: f64,
    err: &impl Fn(&str, String) -> Error,
) -> Result<()> {
    for (solid, entry) in solids {
        validate::above_ground(solid, tol).map_err(|m| err(entry, m))?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Raw structs: the file as written.

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    name: Option<String>,
    sky: Option<RawSky>,
    ground: Option<RawGround>,
    room: Option<RawRoom>,
    #[serde(default)]
    window: Vec<RawWindow>,
    #[serde(default)]
    object: Vec<RawObject>,
    #[serde(default)]
    exterior: Vec<RawExterior>,
    camera: Option<RawCamera>,
    interreflection: Option<RawInterreflection>,
    site: Option<RawSite>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSky {
    model: Option<String>,
    luminance: Option<f64>,
    horizontal_illuminance: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGround {
    reflectance: Option<f64>,
}

#[derive(Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBox {
    min: Vec<f64>,
    max: Vec<f64>,
}

#[derive(Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPolyhedron {
    vertices: Vec<Vec<f64>>,
    faces: Vec<Vec<i64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRoom {
    #[serde(rename = "box")]
    boxed: Option<RawBox>,
    polyhedron: Option<RawPolyhedron>,
    polygon: Option<Vec<Vec<f64>>>,
    mesh: Option<String>,
    units: Option<String>,
    plan: Option<Vec<Vec<f64>>>,
    height: Option<f64>,
    elevation: Option<f64>,
    reflectance: Option<toml::Value>,
    wall_thickness: Option<toml::Value>,
    facade_reflectance: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWindow {
    polygon: Option<Vec<Vec<f64>>>,
    transmittance: Option<f64>,
    frame: Option<RawFrame>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFrame {
    width: Option<f64>,
    mullions: Option<i64>,
    transoms: Option<i64>,
}

#[derive(Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObject {
    name: Option<String>,
    #[serde(rename = "box")]
    boxed: Option<RawBox>,
    polyhedron: Option<RawPolyhedron>,
    polygon: Option<Vec<Vec<f64>>>,
    mesh: Option<String>,
    units: Option<String>,
    /// One convex piece of a mesh's face, standing for the shape (set by [`expand_mesh`]).
    #[serde(skip)]
    piece: Option<ConvexSolid>,
    /// The mesh the piece belongs to.
    #[serde(skip)]
    volume: Option<std::sync::Arc<MeshVolume>>,
    reflectance: Option<f64>,
}

#[derive(Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawExterior {
    name: Option<String>,
    #[serde(rename = "box")]
    boxed: Option<RawBox>,
    polyhedron: Option<RawPolyhedron>,
    polygon: Option<Vec<Vec<f64>>>,
    mesh: Option<String>,
    units: Option<String>,
    /// One convex piece of a mesh's face, standing for the shape (set by [`expand_mesh`]).
    #[serde(skip)]
    piece: Option<ConvexSolid>,
    luminance: Option<f64>,
    reflectance: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCamera {
    eye: Option<Vec<f64>>,
    look_at: Option<Vec<f64>>,
    up: Option<Vec<f64>>,
    fov_deg: Option<f64>,
    width: Option<i64>,
    height: Option<i64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInterreflection {
    bounces: Option<toml::Value>,
    patch_size: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSite {
    latitude: Option<f64>,
    longitude: Option<f64>,
    north_deg: Option<f64>,
}

// ---------------------------------------------------------------------------------------
// TOML errors.

/// A TOML syntax or type error as a scene error: the entry is the dotted key path at the
/// error's position (`room.box.min`, `window[1].polygon`) or `toml`, the message has the
/// line and column and the toml crate's message.
fn toml_error(text: &str, file: &str, e: &toml::de::Error) -> Error {
    let message = e.message().trim().replace('\n', "; ");
    match e.span() {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            // A syntax error (the text is not TOML at all) gets the entry `toml`.
            let entry = if toml::from_str::<toml::Table>(text).is_err() {
                "toml".to_string()
            } else {
                key_path_at(text, span.start)
            };
            Error::scene(
                file,
                entry,
                format!("line {line}, column {column}: {message}"),
            )
        }
        None => Error::scene(file, "toml", message),
    }
}

/// 1-based line and column (in characters) of byte offset `pos`.
fn line_column(text: &str, pos: usize) -> (usize, usize) {
    let bytes = text.as_bytes();
    let prefix = &bytes[..pos.min(bytes.len())];
    let line = 1 + prefix.iter().filter(|&&b| b == b'\n').count();
    let line_start = prefix
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |p| p + 1);
    let column = 1 + prefix[line_start..]
        .iter()
        .filter(|&&b| b & 0xC0 != 0x80)
        .count();
    (line, column)
}

/// Index just past the string starting at `i` (a `"` or `'`, single- or multi-line).
fn skip_string(b: &[u8], i: usize) -> usize {
    let q = b[i];
    let basic = q == b'"';
    if b.len() >= i + 3 && b[i + 1] == q && b[i + 2] == q {
        let mut j = i + 3;
        while j < b.len() {
            if basic && b[j] == b'\\' {
                j += 2;
                continue;
            }
            if b.len() >= j + 3 && b[j] == q && b[j + 1] == q && b[j + 2] == q {
                j += 3;
                // A closing delimiter may be followed by up to two more quotes of content.
                while j < b.len() && b[j] == q {
                    j += 1;
                }
                return j;
            }
            j += 1;
        }
        return b.len();
    }
    let mut j = i + 1;
    while j < b.len() && b[j] != b'\n' {
        if basic && b[j] == b'\\' {
            j += 2;
            continue;
        }
        if b[j] == q {
            return j + 1;
        }
        j += 1;
    }
    j.min(b.len())
}

fn is_bare_key_byte(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_' || c == b'-'
}

/// Reads a (possibly dotted, possibly quoted) key starting at `i`; returns the key and the
/// index after it.
fn read_key(b: &[u8], mut i: usize) -> (String, usize) {
    let mut parts: Vec<String> = Vec::new();
    loop {
        while i < b.len() && (b[i] == b' ' || b[i] == b'\t') {
            i += 1;
        }
        if i >= b.len() {
            break;
        }
        if b[i] == b'"' || b[i] == b'\'' {
            let end = skip_string(b, i);
            let lo = (i + 1).min(end);
            let hi = if end > lo && b[end - 1] == b[i] {
                end - 1
            } else {
                end
            };
            let inner = &b[lo..hi];
            parts.push(String::from_utf8_lossy(inner).into_owned());
            i = end;
        } else if is_bare_key_byte(b[i]) {
            let start = i;
            while i < b.len() && is_bare_key_byte(b[i]) {
                i += 1;
            }
            parts.push(String::from_utf8_lossy(&b[start..i]).into_owned());
        } else {
            break;
        }
        while i < b.len() && (b[i] == b' ' || b[i] == b'\t') {
            i += 1;
        }
        if i < b.len() && b[i] == b'.' {
            i += 1;
        } else {
            break;
        }
    }
    (parts.join("."), i)
}

/// Reads a table header `[name]` or `[[name]]` at `i`: the table path (an array of
/// tables gets its index, counted in `counts`) and the index after the closing brackets.
fn read_header(b: &[u8], i: usize, counts: &mut HashMap<String, usize>) -> (Vec<String>, usize) {
    let array = b.get(i + 1) == Some(&b'[');
    let start = i + if array { 2 } else { 1 };
    let (name, mut end) = read_key(b, start.min(b.len()));
    let mut table = if name.is_empty() {
        Vec::new()
    } else {
        vec![name]
    };
    if array {
        let n = counts.entry(table.join(".")).or_insert(0);
        if let Some(last) = table.last_mut() {
            *last = format!("{last}[{n}]");
        }
        *n += 1;
    }
    while end < b.len() && b[end] == b']' {
        end += 1;
    }
    (table, end)
}

/// The dotted key path (with `[i]` for arrays of tables) at byte offset `pos` of a
/// syntactically valid TOML text, or `toml` at the top level.
fn key_path_at(text: &str, pos: usize) -> String {
    let b = text.as_bytes();
    let mut table: Vec<String> = Vec::new();
    let mut counts: HashMap<String, usize> = HashMap::new();
    let mut keys: Vec<String> = Vec::new();
    let mut stack: Vec<u8> = Vec::new();
    let mut expect_key = true;
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let at_header = stack.is_empty() && expect_key && c == b'[';
        if i >= pos && !at_header {
            break;
        }
        if at_header {
            (table, i) = read_header(b, i, &mut counts);
            keys.clear();
            expect_key = false;
            if i > pos {
                break;
            }
            continue;
        }
        match c {
            b'\n' => {
                if stack.is_empty() {
                    expect_key = true;
                    keys.clear();
                }
                i += 1;
            }
            b' ' | b'\t' | b'\r' => i += 1,
            b'#' => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            _ if expect_key && (is_bare_key_byte(c) || c == b'"' || c == b'\'') => {
                let (key, end) = read_key(b, i);
                i = end.max(i + 1);
                let depth = stack.iter().filter(|&&s| s == b'{').count();
                keys.truncate(depth);
                keys.push(key);
                expect_key = false;
            }
            b'"' | b'\'' => i = skip_string(b, i),
            b'{' => {
                stack.push(b'{');
                expect_key = true;
                i += 1;
            }
            b'}' => {
                if stack.last() == Some(&b'{') {
                    stack.pop();
                }
                let depth = stack.iter().filter(|&&s| s == b'{').count();
                keys.truncate(depth + 1);
                i += 1;
            }
            b'[' => {
                stack.push(b'[');
                i += 1;
            }
            b']' => {
                if stack.last() == Some(&b'[') {
                    stack.pop();
                }
                i += 1;
            }
            b',' => {
                if stack.last() == Some(&b'{') {
                    expect_key = true;
                }
                i += 1;
            }
            _ => i += 1,
        }
    }
    if expect_key {
        // The error points at a key (an unknown one): it belongs to the enclosing table.
        keys.truncate(stack.iter().filter(|&&s| s == b'{').count());
    }
    let path: Vec<String> = table
        .into_iter()
        .chain(keys)
        .filter(|k| !k.is_empty())
        .collect();
    if path.is_empty() {
        "toml".to_string()
    } else {
        path.join(".")
    }
}

// ---------------------------------------------------------------------------------------
// Values.

/// A number for messages: up to 6 decimals, trailing zeros dropped.
pub(super) fn fmt_num(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x != 0.0 && (x.abs() < 1e-4 || x.abs() >= 1e9) {
        return format!("{x:.3e}");
    }
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// A point for messages.
pub(super) fn fmt_point(p: DVec3) -> String {
    format!("({}, {}, {})", fmt_num(p.x), fmt_num(p.y), fmt_num(p.z))
}

fn required<T>(key: &str, v: Option<T>) -> Msg<T> {
    v.ok_or_else(|| format!("`{key}` is required"))
}

fn finite(key: &str, v: f64) -> Msg<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("`{key}` must be a finite number, found {v}"))
    }
}

fn in_unit(key: &str, v: f64) -> Msg<f64> {
    let v = finite(key, v)?;
    if (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("`{key}` must be in [0, 1], found {}", fmt_num(v)))
    }
}

fn non_negative(key: &str, v: f64) -> Msg<f64> {
    let v = finite(key, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("`{key}` must be ≥ 0, found {}", fmt_num(v)))
    }
}

/// A position: three finite numbers within ±[`MAX_LENGTH`] m (beyond it the squares of
/// lengths leave f64's range and every geometric test would fail with a misleading
/// message, such as "vertex repeats" for a box reaching 1e300).
fn point(key: &str, v: &[f64]) -> Msg<DVec3> {
    let p = vector(key, v)?;
    for (c, x) in ["x", "y", "z"].iter().zip(v) {
        if x.abs() > MAX_LENGTH {
            return Err(format!(
                "`{key}` {c} = {} m is beyond ±{MAX_LENGTH:e} m, the largest coordinate skylight resolves: check the units",
                fmt_num(*x)
            ));
        }
    }
    Ok(p)
}

/// Three finite numbers (a direction or a position).
fn vector(key: &str, v: &[f64]) -> Msg<DVec3> {
    if v.len() != 3 {
        return Err(format!(
            "`{key}` must be a point [x, y, z] with 3 numbers, found {}",
            v.len()
        ));
    }
    for (c, x) in ["x", "y", "z"].iter().zip(v) {
        if !x.is_finite() {
            return Err(format!("`{key}` must be finite, found {c} = {x}"));
        }
    }
    Ok(DVec3::new(v[0], v[1], v[2]))
}

fn points(key: &str, v: &[Vec<f64>]) -> Msg<Vec<DVec3>> {
    if v.len() > MAX_SHAPE_VERTICES {
        return Err(format!(
            "`{key}` lists {} vertices; at most {MAX_SHAPE_VERTICES} are allowed",
            v.len()
        ));
    }
    v.iter()
        .enumerate()
        .map(|(i, p)| point(&format!("{key}[{i}]"), p))
        .collect()
}

/// A number given as a TOML value (integer or float).
fn value_number(key: &str, v: &toml::Value) -> Msg<f64> {
    match v {
        toml::Value::Integer(i) => Ok(*i as f64),
        toml::Value::Float(x) => Ok(*x),
        other => Err(format!(
            "`{key}` must be a number, found a {}",
            other.type_str()
        )),
    }
}

// ---------------------------------------------------------------------------------------
// Entries.

/// The entry used in messages and the model name of the `i`-th object or exterior.
fn entry_and_name(kind: &str, i: usize, name: Option<&str>) -> (String, String) {
    match name {
        Some(n) => {
            let shown = crate::output::number::printable(n, crate::output::number::ECHO_CHARS);
            (format!("{kind} \"{shown}\""), n.to_string())
        }
        None => (format!("{kind}[{i}]"), format!("{kind}[{i}]")),
    }
}

fn convert_sky(s: RawSky) -> Msg<Sky> {
    let model = match s.model.as_deref() {
        None => SkyModel::Uniform,
        Some(name) => SkyModel::from_name(name).ok_or_else(|| {
            let names: Vec<String> = SkyModel::ALL
                .iter()
                .map(|m| format!("{:?}", m.name()))
                .collect();
            format!("`model` must be {}, found {name:?}", names.join(" or "))
        })?,
    };
    let luminance = match (s.luminance, s.horizontal_illuminance) {
        (Some(l), None) => non_negative("luminance", l)?,
        (None, Some(e)) => {
            let e = horizontal_illuminance(e)?;
            // E_h = f · π · L_ref (f = 1 uniform, 7/9 CIE overcast): the model's own
            // fraction, so `Sky::horizontal_illuminance` gives back the E_h written.
            e / (model.horizontal_fraction() * std::f64::consts::PI)
        }
        (Some(_), Some(_)) => {
            return Err(
                "give either `luminance` or `horizontal_illuminance`, not both".to_string(),
            )
        }
        (None, None) => {
            return Err(
                "`luminance` is required when [sky] is given, in cd/m² (or `horizontal_illuminance` instead, in lux)"
                    .to_string(),
            )
        }
    };
    Ok(Sky { model, luminance })
}

/// The largest `[sky] horizontal_illuminance` accepted, lux: ten times the brightest
/// daylight on Earth (about 1.2e5 lux in full sun), so a value beyond it is a unit or
/// typing mistake rather than a sky.
pub(crate) const MAX_HORIZONTAL_ILLUMINANCE: f64 = 1.0e6;

/// `[sky] horizontal_illuminance`: finite, > 0 (a zero sky has no daylight factor) and at
/// most [`MAX_HORIZONTAL_ILLUMINANCE`].
fn horizontal_illuminance(v: f64) -> Msg<f64> {
    let key = "horizontal_illuminance";
    let v = finite(key, v)?;
    if v > 0.0 && v <= MAX_HORIZONTAL_ILLUMINANCE {
        Ok(v)
    } else {
        Err(format!(
            "`{key}` must be > 0 and at most {} lux, found {}",
            fmt_num(MAX_HORIZONTAL_ILLUMINANCE),
            fmt_num(v)
        ))
    }
}

fn convert_ground(g: RawGround) -> Msg<f64> {
    in_unit("reflectance", required("reflectance", g.reflectance)?)
}

/// Builds the one shape of an entry: exactly one of `box`, `polyhedron`, `polygon`.
fn build_solid(
    boxed: Option<RawBox>,
    polyhedron: Option<RawPolyhedron>,
    polygon: Option<Vec<Vec<f64>>>,
    allow_polygon: bool,
) -> Msg<ConvexSolid> {
    let given = [boxed.is_some(), polyhedron.is_some(), polygon.is_some()]
        .iter()
        .filter(|&&g| g)
        .count();
    let choices = if allow_polygon {
        "`box`, `polyhedron`, `polygon` or `mesh`"
    } else {
        "`box`, `polyhedron` or `mesh`"
    };
    if given == 0 {
        return Err(format!("needs a shape: one of {choices}"));
    }
    if given > 1 {
        return Err(format!(
            "has more than one shape; give exactly one of {choices}"
        ));
    }
    if let Some(b) = boxed {
        let min = point("box.min", &b.min)?;
        let max = point("box.max", &b.max)?;
        return ConvexSolid::from_box(min, max).map_err(|e| format!("box: {e}"));
    }
    if let Some(p) = polyhedron {
        let vertices = points("polyhedron.vertices", &p.vertices)?;
        if p.faces.len() > MAX_SHAPE_VERTICES {
            return Err(format!(
                "`polyhedron.faces` lists {} faces; at most {MAX_SHAPE_VERTICES} are allowed",
                p.faces.len()
            ));
        }
        let mut faces = Vec::with_capacity(p.faces.len());
        for (fi, f) in p.faces.iter().enumerate() {
            if f.len() > MAX_SHAPE_VERTICES {
                return Err(format!(
                    "`polyhedron.faces[{fi}]` lists {} vertices; at most {MAX_SHAPE_VERTICES} are allowed",
                    f.len()
                ));
            }
            let mut face = Vec::with_capacity(f.len());
            for &k in f {
                if k < 0 || k as u64 >= vertices.len() as u64 {
                    return Err(format!(
                        "`polyhedron.faces[{fi}]` names vertex {k}, which does not exist (there are {} vertices, numbered from 0)",
                        vertices.len()
                    ));
                }
                face.push(k as u32);
            }
            faces.push(face);
        }
        return ConvexSolid::from_faces(vertices, faces).map_err(|e| format!("polyhedron: {e}"));
    }
    let pts = points("polygon", &polygon.unwrap_or_default())?;
    if !allow_polygon {
        return Err(
            "the room must be a `box` or a `polyhedron` (or a `mesh`); a polygon encloses no space"
                .into(),
        );
    }
    ConvexSolid::from_polygon(pts).map_err(|e| format!("polygon: {e}"))
}

fn face_kind(normal: DVec3) -> FaceKind {
    if normal.z < -0.7 {
        FaceKind::Floor
    } else if normal.z > 0.7 {
        FaceKind::Ceiling
    } else {
        FaceKind::Wall
    }
}

fn convert_room(r: RawRoom, base: &Path, err: &impl Fn(&str, String) -> Error) -> Result<Room> {
    let shapes = [
        r.boxed.is_some(),
        r.polyhedron.is_some(),
        r.polygon.is_some(),
        r.mesh.is_some(),
        r.plan.is_some(),
    ];
    if shapes.iter().filter(|&&given| given).count() > 1 {
        return Err(err("room", ONE_ROOM_SHAPE.into()));
    }
    if r.plan.is_none() && (r.height.is_some() || r.elevation.is_some()) {
        return Err(err("room", HEIGHT_NEEDS_PLAN.into()));
    }
    if r.mesh.is_none() && r.units.is_some() {
        return Err(err("room", UNITS_NEED_MESH.into()));
    }
    let shape = if let Some(path) = r.mesh {
        mesh_room(&path, r.units.as_deref(), base).map_err(|m| err("room.mesh", m))?
    } else if let Some(corners) = r.plan {
        plan_room(&corners, r.height, r.elevation).map_err(|m| err("room", m))?
    } else {
        let solid = room_solid(r.boxed, r.polyhedron, r.polygon).map_err(|m| err("room", m))?;
        plan::PlanShape {
            hull: solid,
            plan: None,
        }
    };
    room_faces(shape, r.reflectance).map_err(|m| err("room", m))
}

/// The rule for windows in a non-convex room's notch walls: the wall's number is below
/// [`crate::direct::MAX_WINDOWED_WALL`] (one bit per wall in the packed solids). Objects
/// reaching across such a wall's plane are cut there ([`plan::cut_objects`]).
fn check_notch_window_walls(
    room: &Room,
    windows: &[Window],
    err: &impl Fn(&str, String) -> Error,
) -> Result<()> {
    if room.plan.is_none() {
        return Ok(());
    }
    let mut walls: Vec<usize> = Vec::new();
    for w in windows {
        let Some(wall) = w.notch_wall else { continue };
        if !walls.contains(&wall) {
            walls.push(wall);
        }
        if walls.len() > crate::direct::MAX_WINDOWED_WALL {
            return Err(err(
                &format!("window[{}]", w.opening),
                format!(
                    "lies in notch wall {wall}, and the windows lie in {} of the room's faces \
                     inside its hull; at most {} are allowed",
                    walls.len(),
                    crate::direct::MAX_WINDOWED_WALL
                ),
            ));
        }
    }
    Ok(())
}

/// The value of `per_face` (one per room face) for the room's walls: a non-convex room's
/// notch walls are walls (the first wall's value; 0 if the room had none).
fn wall_value(room: &Room, per_face: &[f64]) -> f64 {
    kind_value(room, per_face, FaceKind::Wall).unwrap_or(0.0)
}

/// The value of `per_face` (one per room face) for the first face of kind `kind`.
fn kind_value(room: &Room, per_face: &[f64], kind: FaceKind) -> Option<f64> {
    room.face_kind
        .iter()
        .zip(per_face)
        .find(|(k, _)| **k == kind)
        .map(|(_, v)| *v)
}

/// The value of `per_face` (one per room face) for a window in notch wall `wall` (a
/// block's face): a vertical one's is the walls' value (a notch wall, a step's face), a
/// ceiling face's (a roof light) the ceiling's.
fn block_face_value(room: &Room, wall: usize, per_face: &[f64]) -> f64 {
    match &room.plan {
        Some(plan)
            if plan.walls[wall].solid.faces[0].plane.normal.z.abs()
                > super::model::VERTICAL_TOL =>
        {
            ceiling_value(room, per_face)
        }
        _ => wall_value(room, per_face),
    }
}

/// Whether some of the room's facade lies beyond the plane of notch wall `wall` (a
/// window there sees it).
fn facade_seen_through(room: &Room, wall: Option<usize>) -> bool {
    match (&room.plan, wall) {
        (Some(plan), Some(k)) => {
            (0..plan.walls.len()).any(|f| !super::model::facade_unseen_through(room, f, k))
        }
        _ => false,
    }
}

/// The value of `per_face` for the room's ceiling (the walls' if it has none).
fn ceiling_value(room: &Room, per_face: &[f64]) -> f64 {
    kind_value(room, per_face, FaceKind::Ceiling).unwrap_or_else(|| wall_value(room, per_face))
}

/// The opaque interior objects that fill a non-convex room's hull outside the room (none
/// for a convex room): the notch blocks, with the reflectance of the room's walls (their
/// sides are its notch walls), then the attic blocks, with the ceiling's (their bottoms
/// are its ceiling faces) and the walls' on their vertical faces (seen from the room
/// where the ceiling steps: a dormer's cheek).
fn notch_objects(room: &Room) -> Vec<Object> {
    let Some(plan) = &room.plan else {
        return Vec::new();
    };
    let wall = wall_value(room, &room.face_reflectance);
    let ceiling = ceiling_value(room, &room.face_reflectance);
    let block = |name: String, solid: &ConvexSolid, reflectance: f64, side: Option<f64>| Object {
        name,
        solid: solid.clone(),
        reflectance,
        mesh: None,
        whole: None,
        side_reflectance: side,
    };
    plan.notches
        .iter()
        .enumerate()
        .map(|(k, solid)| block(format!("room notch {k}"), solid, wall, None))
        .chain(
            plan.attics
                .iter()
                .enumerate()
                .map(|(k, solid)| block(format!("room attic {k}"), solid, ceiling, Some(wall))),
        )
        .collect()
}

/// `[room] plan`, `height` and `elevation` (the floor's z, default 0).
fn plan_room(
    corners: &[Vec<f64>],
    height: Option<f64>,
    elevation: Option<f64>,
) -> Msg<plan::PlanShape> {
    if corners.len() > MAX_SHAPE_VERTICES {
        return Err(format!(
            "plan: at most {MAX_SHAPE_VERTICES} corners are allowed, found {}",
            corners.len()
        ));
    }
    let mut xy = Vec::with_capacity(corners.len());
    for (i, c) in corners.iter().enumerate() {
        let key = format!("plan[{i}]");
        if c.len() != 2 {
            return Err(format!(
                "{key}: a plan corner is [x, y], found {} numbers",
                c.len()
            ));
        }
        xy.push(DVec2::new(finite(&key, c[0])?, finite(&key, c[1])?));
    }
    let height = finite("height", required("height", height)?)?;
    let floor = finite("elevation", elevation.unwrap_or(0.0))?;
    let (lo, hi) = crate::geometry::polygon::bounds(&xy);
    let size = (hi - lo).length().max(height.abs());
    let tol = 1e-6 * if size.is_finite() { size.max(1.0) } else { 1.0 };
    plan::from_corners(&xy, floor, (floor + height, DVec2::ZERO), tol)
}

/// The room's shape from `box`, `polyhedron` or `polygon` (refused: it encloses no space).
fn room_solid(
    boxed: Option<RawBox>,
    polyhedron: Option<RawPolyhedron>,
    polygon: Option<Vec<Vec<f64>>>,
) -> Msg<ConvexSolid> {
    if polygon.is_some() && boxed.is_none() && polyhedron.is_none() {
        return Err(
            "the room must be a `box` or a `polyhedron` (or a `mesh`); a polygon encloses no space"
                .into(),
        );
    }
    build_solid(boxed, polyhedron, polygon, false)
}

/// The room's faces: their kinds and reflectances (a number, or a table by kind).
fn room_faces(shape: plan::PlanShape, reflectance: Option<toml::Value>) -> Msg<Room> {
    let solid = shape.hull;
    let face_kind: Vec<FaceKind> = solid
        .faces
        .iter()
        .map(|f| face_kind(f.plane.normal))
        .collect();
    let value = required("reflectance", reflectance)?;
    let face_reflectance = per_face("reflectance", value, &face_kind, None, in_unit)?;
    Ok(Room {
        solid,
        face_kind,
        face_reflectance,
        plan: shape.plan,
    })
}

/// A per-face value given as a number (every face) or a table `{ floor, ceiling, walls }`
/// (faces by [`FaceKind`]), each value checked by `check`; a key missing from the table is
/// an error, or `default` when one is given.
fn per_face(
    key: &str,
    value: toml::Value,
    face_kind: &[FaceKind],
    default: Option<f64>,
    check: impl Fn(&str, f64) -> Msg<f64>,
) -> Msg<Vec<f64>> {
    match value {
        toml::Value::Table(t) => {
            for k in t.keys() {
                if !["floor", "ceiling", "walls"].contains(&k.as_str()) {
                    return Err(format!(
                        "unknown key `{key}.{k}`; the table has `floor`, `ceiling` and `walls`"
                    ));
                }
            }
            let get = |k: &str| -> Msg<f64> {
                let full = format!("{key}.{k}");
                match (t.get(k), default) {
                    (Some(v), _) => check(&full, value_number(&full, v)?),
                    (None, Some(d)) => Ok(d),
                    (None, None) => Err(format!(
                        "`{full}` is required (a {key} table needs `floor`, `ceiling` and `walls`)"
                    )),
                }
            };
            let (floor, ceiling, walls) = (get("floor")?, get("ceiling")?, get("walls")?);
            Ok(face_kind
                .iter()
                .map(|k| match k {
                    FaceKind::Floor => floor,
                    FaceKind::Ceiling => ceiling,
                    FaceKind::Wall => walls,
                })
                .collect())
        }
        v @ (toml::Value::Integer(_) | toml::Value::Float(_)) => {
            let r = check(key, value_number(key, &v)?)?;
            Ok(vec![r; face_kind.len()])
        }
        other => Err(format!(
            "`{key}` must be a number or a table {{ floor, ceiling, walls }}, found a {}",
            other.type_str()
        )),
    }
}

/// `[room] wall_thickness`: per room face, 0 when absent; each at least 0 and at most the
/// room's diameter (a wall thicker than the room is a unit mistake, not a building).
fn wall_thickness(value: Option<toml::Value>, room: &Room) -> Msg<Vec<f64>> {
    let Some(value) = value else {
        return Ok(vec![0.0; room.face_kind.len()]);
    };
    let most = crate::geometry::diameter(&room.solid.vertices);
    per_face(
        "wall_thickness",
        value,
        &room.face_kind,
        Some(0.0),
        |k, v| {
            let v = non_negative(k, v)?;
            if v > most {
                return Err(format!(
                    "`{k}` = {} m is thicker than the room is across ({} m)",
                    fmt_num(v),
                    fmt_num(most)
                ));
            }
            Ok(v)
        },
    )
}

/// `[[window]] frame = { width, mullions, transoms }`: width required (> 0), bar counts
/// 0 … [`MAX_BARS`] (default 0).
fn convert_frame(f: RawFrame) -> Msg<Frame> {
    let width = finite("frame.width", required("frame.width", f.width)?)?;
    if width <= 0.0 {
        return Err(format!(
            "`frame.width` must be greater than 0, found {}",
            fmt_num(width)
        ));
    }
    let bars = |key: &str, v: Option<i64>| -> Msg<u32> {
        let v = v.unwrap_or(0);
        if !(0..=MAX_BARS as i64).contains(&v) {
            return Err(format!(
                "`frame.{key}` must be an integer from 0 to {MAX_BARS}, found {v}"
            ));
        }
        Ok(v as u32)
    };
    Ok(Frame {
        width,
        mullions: bars("mullions", f.mullions)?,
        transoms: bars("transoms", f.transoms)?,
    })
}

fn convert_window(w: RawWindow, room: &Room, tol: f64) -> Msg<Window> {
    let pts = points("polygon", &required("polygon", w.polygon)?)?;
    check_convex_polygon(&pts).map_err(|p| format!("polygon: {p}"))?;
    let transmittance = in_unit("transmittance", w.transmittance.unwrap_or(1.0))?;
    let placed = validate::place_window(&room.solid, &pts, tol);
    let (polygon, plane, room_face, notch_wall) = match (placed, &room.plan) {
        (Ok((polygon, plane, face)), _) => (polygon, plane, face, None),
        (Err(m), None) => return Err(m),
        (Err(m), Some(plan)) => match plan::place_in_notch_wall(plan, &pts, tol) {
            Some((polygon, plane, wall)) => (polygon, plane, usize::MAX, Some(wall)),
            None if !plan.roof.is_empty() => {
                return Err(format!(
                    "{m}, nor in one of the room's faces inside its hull (a wall of a notch \
                     of the plan, a step's face, a ceiling face below the highest point; a \
                     window must lie in one of them, not across two)"
                ))
            }
            None => {
                return Err(format!(
                    "{m}, nor in a wall of one of the notches of the non-convex room's plan"
                ))
            }
        },
    };
    Ok(Window {
        polygon,
        plane,
        transmittance,
        room_face,
        notch_wall,
        opening: 0,
        depth: 0.0,
    })
}

fn convert_object(o: RawObject, name: String, room: &Room, tol: f64) -> Msg<Object> {
    let solid = match o.piece {
        Some(piece) => piece,
        None => build_solid(o.boxed, o.polyhedron, o.polygon, true)?,
    };
    let reflectance = in_unit("reflectance", required("reflectance", o.reflectance)?)?;
    validate::inside_room(&room.solid, &solid, tol)?;
    Ok(Object {
        name,
        solid,
        reflectance,
        mesh: o.volume,
        whole: None,
        side_reflectance: None,
    })
}

fn convert_exterior(x: RawExterior, name: String, room: &Room, tol: f64) -> Msg<Exterior> {
    let solid = match x.piece {
        Some(piece) => piece,
        None => build_solid(x.boxed, x.polyhedron, x.polygon, true)?,
    };
    // Exactly one of the two: a measured luminance, or a reflectance whose luminance
    // `exterior_light::resolve` computes once every exterior exists.
    let (luminance, reflectance) = match (x.luminance, x.reflectance) {
        (Some(l), None) => (non_negative("luminance", l)?, None),
        (None, Some(r)) => (0.0, Some(in_unit("reflectance", r)?)),
        (Some(_), Some(_)) => {
            return Err("give `luminance` or `reflectance`, not both".to_string());
        }
        (None, None) => return Err("`luminance` or `reflectance` is required".to_string()),
    };
    // A non-convex room is its plan's pieces as seen from outside: an exterior object may
    // stand in a notch (a courtyard, the yard in an L's corner). No window sees it there
    // (every window is on the hull, and the notch lies on the room's side of every hull
    // plane); it obstructs VSC points and the light of reflectance exteriors.
    for piece in room.outside_solids() {
        validate::outside_room(piece, &solid, tol)?;
    }
    Ok(Exterior {
        name,
        solid,
        luminance,
        luminance_back: luminance,
        reflectance,
    })
}

// ---------------------------------------------------------------------------------------
// Meshes (`mesh = "PATH.obj"`, see [`super::mesh`]).

const ONE_ROOM_SHAPE: &str = "has more than one shape; give exactly one of `box`, `polyhedron`, \
     `mesh` or `plan` (with `height`)";
const HEIGHT_NEEDS_PLAN: &str =
    "`height` and `elevation` apply to a `plan` only (they extrude it from floor to ceiling)";
const ONE_SHAPE: &str =
    "has more than one shape; give exactly one of `box`, `polyhedron`, `polygon` or `mesh`";
const UNITS_NEED_MESH: &str =
    "`units` applies to a `mesh` only (box, polyhedron and polygon coordinates are in metres)";

/// A running count of the objects (or exteriors) an array's entries make, against its
/// limit: a mesh entry makes one per convex face piece, counted before any is built.
struct Count {
    what: &'static str,
    made: usize,
    /// Entries not yet expanded (each makes at least one).
    left: usize,
    max: usize,
}

impl Count {
    fn new(what: &'static str, entries: usize, max: usize) -> Self {
        Count {
            what,
            made: 0,
            left: entries,
            max,
        }
    }

    /// Counts `n` more made by one entry; the message when the scene would pass the limit.
    fn add(&mut self, n: usize) -> Msg<()> {
        self.left = self.left.saturating_sub(1);
        self.made += n;
        let total = self.made + self.left;
        if total > self.max {
            return Err(format!(
                "its faces make {n} {} (convex face pieces), which brings the scene to at least {total}; at most {} are allowed",
                self.what, self.max
            ));
        }
        Ok(())
    }
}

/// The shape keys of an object or exterior entry, for [`expand_mesh`].
trait MeshEntry: Clone {
    /// Takes `mesh` and `units` out; says whether another shape key is given too.
    fn take_mesh(&mut self) -> (Option<String>, Option<String>, bool);
    /// The entry with `piece` of the mesh `volume` as its shape.
    fn with_piece(&self, piece: ConvexSolid, volume: &std::sync::Arc<MeshVolume>) -> Self;
}

impl MeshEntry for RawObject {
    fn take_mesh(&mut self) -> (Option<String>, Option<String>, bool) {
        let others = self.boxed.is_some() || self.polyhedron.is_some() || self.polygon.is_some();
        (self.mesh.take(), self.units.take(), others)
    }
    fn with_piece(&self, piece: ConvexSolid, volume: &std::sync::Arc<MeshVolume>) -> Self {
        RawObject {
            piece: Some(piece),
            volume: Some(volume.clone()),
            ..self.clone()
        }
    }
}

impl MeshEntry for RawExterior {
    fn take_mesh(&mut self) -> (Option<String>, Option<String>, bool) {
        let others = self.boxed.is_some() || self.polyhedron.is_some() || self.polygon.is_some();
        (self.mesh.take(), self.units.take(), others)
    }
    fn with_piece(&self, piece: ConvexSolid, _: &std::sync::Arc<MeshVolume>) -> Self {
        RawExterior {
            piece: Some(piece),
            ..self.clone()
        }
    }
}

/// An object or exterior entry as the entries it stands for, each with its model name and
/// its entry for messages: itself, or for a `mesh` one entry per convex piece of each face
/// (named `"{name}: face k"`, entry `{entry}: face k (line L)`), all with the entry's other
/// keys. `count` bounds the total before any piece is built.
fn expand_mesh<R: MeshEntry>(
    mut raw: R,
    entry: String,
    name: String,
    base: &Path,
    tol: f64,
    count: &mut Count,
    err: &impl Fn(&str, String) -> Error,
) -> Result<Vec<(R, String, String)>> {
    let (path, units, others) = raw.take_mesh();
    let Some(path) = path else {
        if units.is_some() {
            return Err(err(&entry, UNITS_NEED_MESH.into()));
        }
        count.add(1).map_err(|m| err(&entry, m))?;
        return Ok(vec![(raw, name, entry)]);
    };
    if others {
        return Err(err(&entry, ONE_SHAPE.into()));
    }
    let mesh_entry = format!("{entry}.mesh");
    let fail = |m: String| err(&mesh_entry, m);
    let (m, shown) = load_mesh(&path, units.as_deref(), base, tol).map_err(fail)?;
    let pieces = mesh::face_pieces(&m, &shown).map_err(fail)?;
    count
        .add(pieces.len())
        .map_err(|m| fail(format!("{shown}: {m}")))?;
    let polygons: Vec<Vec<DVec3>> = pieces.iter().map(|(_, p)| p.clone()).collect();
    let volume = std::sync::Arc::new(MeshVolume::new(name.clone(), &polygons));
    let mut out = Vec::with_capacity(pieces.len());
    for (k, pts) in pieces {
        let solid = ConvexSolid::from_polygon(pts)
            .map_err(|p| fail(format!("{shown}: {}: a convex piece: {p}", m.labels[k])))?;
        let label = m.labels[k].split(" (").next().unwrap_or("face");
        out.push((
            raw.with_piece(solid, &volume),
            format!("{name}: {label}"),
            format!("{entry}: {}", m.labels[k]),
        ));
    }
    Ok(out)
}

/// Reads and checks the mesh file `path` (relative to `base`) in `units`: a closed,
/// outward-oriented mesh, and the path as messages show it.
fn load_mesh(
    path: &str,
    units: Option<&str>,
    base: &Path,
    tol: f64,
) -> Msg<(mesh::ClosedMesh, String)> {
    let scale = mesh::unit_scale(units)?;
    let file = base.join(path);
    let shown = file.display().to_string();
    let obj = mesh::read(&file, &shown, scale)?;
    Ok((mesh::closed(obj, &shown, tol)?, shown))
}

/// `[room] mesh`: a convex closed mesh (see [`mesh::convex_room`]); its tolerance is the
/// scene's, 1e-6 × max(1 m, its size), from the mesh's bounding box.
fn mesh_room(path: &str, units: Option<&str>, base: &Path) -> Msg<plan::PlanShape> {
    let scale = mesh::unit_scale(units)?;
    let file = base.join(path);
    let shown = file.display().to_string();
    let obj = mesh::read(&file, &shown, scale)?;
    let (lo, hi) = obj.vertices.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), v| (lo.min(*v), hi.max(*v)),
    );
    let size = (hi - lo).length();
    let tol = 1e-6 * if size.is_finite() { size.max(1.0) } else { 1.0 };
    let m = mesh::closed(obj, &shown, tol)?;
    if mesh::convexity_violation(&m, tol).is_none() {
        return Ok(plan::PlanShape {
            hull: mesh::convex_room(&m, &shown, tol)?,
            plan: None,
        });
    }
    // Not convex: a prism over a non-convex plan (an L-shaped room), or refused.
    let (corners, floor, ceiling) = plan::mesh_plan(&m, &shown, tol)?;
    match ceiling {
        plan::MeshCeiling::Plane(height, slope) => {
            plan::from_corners(&corners, floor, (height, slope), tol)
        }
        plan::MeshCeiling::Faces(roof) => plan::from_roof(&corners, floor, roof, tol),
    }
    .map_err(|e| format!("{shown}: {e}"))
}

fn image_size(key: &str, v: Option<i64>) -> Msg<u32> {
    match v {
        None => Ok(512),
        Some(n) if (1..=16384).contains(&n) => Ok(n as u32),
        Some(n) => Err(format!(
            "`{key}` must be an integer from 1 to 16384, found {n}"
        )),
    }
}

fn convert_camera(c: RawCamera, room: &Room, objects: &[Object], tol: f64) -> Msg<Camera> {
    let eye = point("eye", &required("eye", c.eye)?)?;
    let look_at = point("look_at", &required("look_at", c.look_at)?)?;
    let up = match c.up {
        Some(u) => vector("up", &u)?,
        None => DVec3::Z,
    };
    let fov_deg = finite("fov_deg", c.fov_deg.unwrap_or(60.0))?;
    if !(fov_deg > 0.0 && fov_deg < 180.0) {
        return Err(format!(
            "`fov_deg` must be between 0 and 180 degrees (both excluded), found {}",
            fmt_num(fov_deg)
        ));
    }
    let width = image_size("width", c.width)?;
    let height = image_size("height", c.height)?;
    let view = look_at - eye;
    let view_len = view.length();
    if view_len.is_nan() || view_len <= tol {
        return Err("`look_at` must differ from `eye`".into());
    }
    // `up` is a direction: any magnitude (1e300, 1e-300) is one; only zero is not.
    let Some(up_dir) = crate::geometry::unit_direction(up) else {
        return Err(format!("`up` {} is zero: give a direction", fmt_point(up)));
    };
    let sine = view.normalize().cross(up_dir).length();
    if sine.is_nan() || sine < 1e-6 {
        return Err(format!(
            "`up` {} is parallel to the view direction look_at − eye",
            fmt_point(up)
        ));
    }
    validate::camera_eye(&room.solid, objects, eye, tol)?;
    Ok(Camera {
        eye,
        look_at,
        up: up_dir,
        fov_deg,
        width,
        height,
    })
}

fn convert_interreflection(r: RawInterreflection) -> Msg<Interreflection> {
    let bounces = match r.bounces {
        None => Bounces::Fixed(0),
        Some(toml::Value::Integer(n)) if (0..=MAX_BOUNCES as i64).contains(&n) => {
            Bounces::Fixed(n as u32)
        }
        Some(toml::Value::Integer(n)) if n > MAX_BOUNCES as i64 => {
            return Err(format!(
                "`bounces` = {n} is more than the limit of {MAX_BOUNCES}; use \"converge\" to \
                 iterate until the light is spent"
            ))
        }
        Some(toml::Value::String(s)) if s == "converge" => Bounces::Converge,
        Some(other) => {
            return Err(format!(
                "`bounces` must be an integer ≥ 0 or \"converge\", found {other}"
            ))
        }
    };
    let patch_size = finite("patch_size", r.patch_size.unwrap_or(0.25))?;
    if patch_size <= 0.0 {
        return Err(format!(
            "`patch_size` must be > 0, found {}",
            fmt_num(patch_size)
        ));
    }
    Ok(Interreflection {
        bounces,
        patch_size,
    })
}

/// A number in `[lo, hi]` degrees (finite), for the site's angles.
fn degrees_in(key: &str, v: f64, lo: f64, hi: f64, what: &str) -> Msg<f64> {
    let v = finite(key, v)?;
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "`{key}` must be from {} to {} degrees ({what}), found {}",
            fmt_num(lo),
            fmt_num(hi),
            fmt_num(v)
        ))
    }
}

/// `[site]`: `latitude` and `longitude` are required (a site without them places nothing);
/// `north_deg` defaults to 0 (+y is north).
fn convert_site(s: RawSite) -> Msg<Site> {
    let latitude_deg = degrees_in(
        "latitude",
        required("latitude", s.latitude)?,
        -90.0,
        90.0,
        "north positive",
    )?;
    let longitude_deg = degrees_in(
        "longitude",
        required("longitude", s.longitude)?,
        -180.0,
        180.0,
        "east positive",
    )?;
    let north_deg = degrees_in(
        "north_deg",
        s.north_deg.unwrap_or(0.0),
        -360.0,
        360.0,
        "true north measured clockwise from +y",
    )?;
    Ok(Site {
        latitude_deg,
        longitude_deg,
        north_deg,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_paths() {
        let t = "name = \"x\"\n[sky]\nluminance = 3\n[[window]]\npolygon = [[0, 0]]\n[[window]]\n# c\npolygon = [\n [1, 2, \"a\"],\n]\n[room]\nbox = { min = [0, 0, 0], max = [1, 1] }\n";
        assert_eq!(key_path_at(t, t.find("\"x\"").unwrap()), "name");
        assert_eq!(key_path_at(t, t.find("3").unwrap()), "sky.luminance");
        assert_eq!(
            key_path_at(t, t.find("[[0, 0]]").unwrap()),
            "window[0].polygon"
        );
        assert_eq!(
            key_path_at(t, t.find("\"a\"").unwrap()),
            "window[1].polygon"
        );
        assert_eq!(key_path_at(t, t.find("[1, 1]").unwrap()), "room.box.max");
        assert_eq!(key_path_at(t, t.find("[room]").unwrap()), "room");
        assert_eq!(key_path_at(t, 0), "toml");
        let u = "[room]\nbox = { min = [0, 0, 0], max = [1, 1, 1], mid = 3 }\n";
        assert_eq!(key_path_at(u, u.find("mid").unwrap()), "room.box");
    }

    /// `[sky] horizontal_illuminance` gives back exactly the E_h written (1e-12 relative)
    /// for every model, and is the same scene as the equivalent `luminance`.
    #[test]
    fn sky_by_horizontal_illuminance() {
        let room = "[room]\nbox = { min = [0, 0, 0], max = [1, 1, 1] }\nreflectance = 0.5\n";
        for model in SkyModel::ALL {
            for e_h in [12000.0, 1.0e-3, 31415.9, MAX_HORIZONTAL_ILLUMINANCE] {
                let by_e = format!(
                    "{room}[sky]\nmodel = \"{}\"\nhorizontal_illuminance = {e_h:?}\n",
                    model.name()
                );
                let s = parse_str(&by_e, Path::new("s.toml")).unwrap();
                assert_eq!(s.sky.model, model);
                let got = s.sky.horizontal_illuminance();
                assert!(
                    ((got - e_h) / e_h).abs() < 1e-12,
                    "{model:?}: {got} for {e_h}"
                );
                // Written independently of `horizontal_fraction`: L0 = E_h/π, Lz = 9 E_h/(7π).
                let l = match model {
                    SkyModel::Uniform => e_h / std::f64::consts::PI,
                    SkyModel::CieOvercast => 9.0 * e_h / (7.0 * std::f64::consts::PI),
                };
                assert!(((s.sky.luminance - l) / l).abs() < 1e-12, "{model:?}");
                // `{:?}` round-trips the f64, so the luminance scene is the same scene.
                let by_l = format!(
                    "{room}[sky]\nmodel = \"{}\"\nluminance = {:?}\n",
                    model.name(),
                    s.sky.luminance
                );
                assert_eq!(parse_str(&by_l, Path::new("s.toml")).unwrap(), s);
            }
        }
        for (body, phrase) in [
            (
                "luminance = 1000\nhorizontal_illuminance = 3000",
                "not both",
            ),
            ("model = \"uniform\"", "`luminance` is required"),
            ("horizontal_illuminance = 0", "must be > 0"),
            ("horizontal_illuminance = -5", "must be > 0"),
            ("horizontal_illuminance = 2e6", "at most 1000000 lux"),
            ("horizontal_illuminance = nan", "must be a finite number"),
            ("horizontal_illuminance = inf", "must be a finite number"),
        ] {
            let t = format!("{room}[sky]\n{body}\n");
            let e = parse_str(&t, Path::new("s.toml")).unwrap_err().to_string();
            assert!(
                e.contains("s.toml") && e.contains("sky") && e.contains(phrase),
                "{body}: {e}"
            );
        }
    }

    #[test]
    fn site_parses_with_defaults_and_refuses_bad_angles() {
        let room = "[room]\nbox = { min = [0, 0, 0], max = [1, 1, 1] }\nreflectance = 0.5\n";
        let s = parse_str(room, Path::new("s.toml")).unwrap();
        assert_eq!(s.site, None);
        let t = format!("{room}[site]\nlatitude = 51.5\nlongitude = -0.12\n");
        let s = parse_str(&t, Path::new("s.toml")).unwrap();
        let site = s.site.unwrap();
        assert_eq!(
            (site.latitude_deg, site.longitude_deg, site.north_deg),
            (51.5, -0.12, 0.0)
        );
        // north_deg = 90: north is +x and east is −y.
        let t = format!("{room}[site]\nlatitude = 0\nlongitude = 0\nnorth_deg = 90\n");
        let (n, e) = parse_str(&t, Path::new("s.toml"))
            .unwrap()
            .site
            .unwrap()
            .north_east();
        assert!((n - DVec3::X).length() < 1e-15 && (e - DVec3::NEG_Y).length() < 1e-15);
        for (body, phrase) in [
            (
                "latitude = 91\nlongitude = 0",
                "`latitude` must be from -90 to 90",
            ),
            (
                "latitude = 0\nlongitude = -180.5",
                "`longitude` must be from -180 to 180",
            ),
            (
                "latitude = 0\nlongitude = nan",
                "`longitude` must be a finite number",
            ),
            (
                "latitude = 0\nlongitude = 0\nnorth_deg = 400",
                "`north_deg`",
            ),
            ("longitude = 0", "`latitude` is required"),
            ("latitude = 0\nlongitude = 0\nelevation = 3", "elevation"),
        ] {
            let t = format!("{room}[site]\n{body}\n");
            let e = parse_str(&t, Path::new("s.toml")).unwrap_err();
            let shown = e.to_string();
            assert_eq!(e.exit_code(), 2, "{shown}");
            assert!(
                shown.contains("s.toml") && shown.contains("site"),
                "{shown}"
            );
            assert!(shown.contains(phrase), "{phrase:?} missing from {shown}");
        }
    }

    #[test]
    fn numbers_for_messages() {
        assert_eq!(fmt_num(0.30000000000000004), "0.3");
        assert_eq!(fmt_num(-2.0), "-2");
        assert_eq!(fmt_num(1.5e-7), "1.500e-7");
    }
}
