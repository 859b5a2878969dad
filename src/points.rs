//! Sample points: the `points` command's input CSV, the computation at each point and the
//! output CSV (contract in `docs/SCENE_FORMAT.md`).
//!
//! Input: a header line `x,y,z,nx,ny,nz` (these six names, in this order; spaces around
//! them allowed), then one point per line. Whitespace around fields is tolerated, blank
//! lines are skipped. Every problem is an [`Error::Input`] whose location is
//! **`line N`: the 1-based line number in the file** (the header is line 1, blank lines
//! count), so an editor jumps straight to it. A row is rejected for a wrong number of
//! columns, a field that is not a number, a NaN or infinite value, a zero normal, or a
//! point outside the room.
//!
//! Output: the input columns echoed as parsed, then `direct_lux,indirect_lux,total_lux,
//! df_percent`, every number printed with Rust's `{}` for `f64`, the shortest text that
//! reads back to the same `f64`.

use crate::direct::{direct_illuminance, Breakdown, DirectScene};
use crate::scene::Scene;
use crate::{Error, Result};
use glam::DVec3;
use rayon::prelude::*;
use std::path::Path;

/// The input header, column by column.
pub(crate) const INPUT_COLUMNS: [&str; 6] = ["x", "y", "z", "nx", "ny", "nz"];

/// The output header.
pub(crate) const OUTPUT_HEADER: &str =
    "x,y,z,nx,ny,nz,direct_lux,indirect_lux,total_lux,df_percent";

/// A point on a receiving surface and that surface's normal (not necessarily unit length;
/// the computation normalises it, the output echoes it as given).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SamplePoint {
    /// The point.
    pub p: DVec3,
    /// The normal of the receiving surface.
    pub n: DVec3,
}

/// Points read from a CSV file, with the line each came from (for messages).
#[derive(Clone, Debug, PartialEq, Default)]
pub(crate) struct PointsFile {
    /// The file name used in messages.
    pub file: String,
    /// The points, in file order.
    pub points: Vec<SamplePoint>,
    /// `lines[i]`: 1-based line number of `points[i]`.
    pub lines: Vec<usize>,
}

/// The result at one point (lux, and percent for the daylight factor).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointResult {
    /// Direct illuminance split by source.
    pub direct: Breakdown,
    /// Direct illuminance (sky + ground + exterior objects).
    pub direct_lux: f64,
    /// Interreflected illuminance (0 until interreflection is computed).
    pub indirect_lux: f64,
    /// Direct + indirect.
    pub total_lux: f64,
    /// Daylight factor, 100 · total / E_h.
    pub df_percent: f64,
}

impl PointResult {
    /// The result from a direct breakdown, an indirect value and E_h (the DF denominator).
    pub(crate) fn new(direct: Breakdown, indirect_lux: f64, e_h: f64) -> Self {
        let direct_lux = direct.total();
        let total_lux = direct_lux + indirect_lux;
        let df_percent = if e_h > 0.0 {
            100.0 * total_lux / e_h
        } else {
            0.0
        };
        PointResult {
            direct,
            direct_lux,
            indirect_lux,
            total_lux,
            df_percent,
        }
    }
}

fn input_error(file: &str, line: usize, message: impl Into<String>) -> Error {
    Error::Input {
        file: file.to_string(),
        location: format!("line {line}"),
        message: message.into(),
    }
}

/// The longest line a points file may have, in bytes (newline excluded): a row of six
/// numbers needs under 200; the cap keeps a file without newlines (`/dev/zero`) from
/// growing a line without bound.
pub(crate) const LINE_BYTES_MAX: usize = 65_536;

/// The most points one file may hold (`points` streams them, so memory does not grow with
/// the count; the cap bounds the run time and the output's size, ~16 GB of CSV).
pub(crate) const POINTS_MAX: usize = 100_000_000;

/// Points computed and written per batch: bounds the memory of `points` whatever the
/// file's length (about 100 bytes a point while it is computed, 2.5 kB for the text).
pub(crate) const BATCH_POINTS: usize = 65_536;

/// Reads a points file row by row, checking each as it comes (the rules of
/// [`parse_points`]); memory stays bounded by one line.
pub(crate) struct PointsReader<R> {
    file: String,
    input: R,
    /// 1-based number of the last line read.
    line: usize,
    header_seen: bool,
    /// Points read so far.
    count: usize,
    buf: Vec<u8>,
}

impl PointsReader<std::io::BufReader<std::fs::File>> {
    /// Opens a points file. A file that cannot be opened is an [`Error::Input`] (exit
    /// status 2: the argument names no readable file), and so is a directory.
    pub(crate) fn open(path: &Path) -> Result<Self> {
        let file = path.display().to_string();
        let cannot = |e: String| Error::Input {
            file: file.clone(),
            location: "file".into(),
            message: format!("cannot read points file: {e}"),
        };
        if path.is_dir() {
            return Err(cannot("it is a directory".into()));
        }
        let f = std::fs::File::open(path).map_err(|e| cannot(e.to_string()))?;
        Ok(PointsReader::new(std::io::BufReader::new(f), &file))
    }
}

impl<R: std::io::BufRead> PointsReader<R> {
    /// A reader of `input`; `file` names it in messages.
    pub(crate) fn new(input: R, file: &str) -> Self {
        PointsReader {
            file: file.to_string(),
            input,
            line: 0,
            header_seen: false,
            count: 0,
            buf: Vec::new(),
        }
    }

    /// The next line's text without its line ending, or `None` at the end of the file.
    fn next_line(&mut self) -> Result<Option<String>> {
        use std::io::{BufRead, Read};
        self.buf.clear();
        self.line += 1;
        let limit = LINE_BYTES_MAX as u64 + 2; // the text, "\r\n"
        let n = (&mut self.input)
            .take(limit)
            .read_until(b'\n', &mut self.buf)
            .map_err(|e| input_error(&self.file, self.line, format!("cannot read: {e}")))?;
        if n == 0 {
            return Ok(None);
        }
        if self.buf.last() == Some(&b'\n') {
            self.buf.pop();
        }
        if self.buf.last() == Some(&b'\r') {
            self.buf.pop();
        }
        if self.buf.len() > LINE_BYTES_MAX {
            return Err(input_error(
                &self.file,
                self.line,
                format!(
                    "the line is longer than {LINE_BYTES_MAX} bytes: is this a points CSV file?"
                ),
            ));
        }
        let bytes = std::mem::take(&mut self.buf);
        match String::from_utf8(bytes) {
            Ok(mut text) => {
                if self.line == 1 && text.starts_with('\u{feff}') {
                    text.remove(0);
                }
                Ok(Some(text))
            }
            Err(e) => Err(input_error(
                &self.file,
                self.line,
                format!(
                    "the line is not valid UTF-8 text (byte {})",
                    e.utf8_error().valid_up_to() + 1
                ),
            )),
        }
    }

    /// The next point and its line number, or `None` at the end of the file (an error if
    /// the header never came).
    pub(crate) fn next_point(&mut self) -> Result<Option<(SamplePoint, usize)>> {
        while let Some(raw) = self.next_line()? {
            if raw.trim().is_empty() {
                continue;
            }
            let fields: Vec<&str> = raw.split(',').map(str::trim).collect();
            if !self.header_seen {
                if fields != INPUT_COLUMNS {
                    return Err(input_error(
                        &self.file,
                        self.line,
                        format!(
                            "expected the header `{}`, found `{}`",
                            INPUT_COLUMNS.join(","),
                            crate::output::number::printable(
                                raw.trim(),
                                crate::output::number::ECHO_CHARS
                            )
                        ),
                    ));
                }
                self.header_seen = true;
                continue;
            }
            if self.count == POINTS_MAX {
                return Err(input_error(
                    &self.file,
                    self.line,
                    format!("more than {POINTS_MAX} points: split the file"),
                ));
            }
            let point = parse_row(&fields, &self.file, self.line)?;
            self.count += 1;
            return Ok(Some((point, self.line)));
        }
        if !self.header_seen {
            return Err(input_error(
                &self.file,
                1,
                format!("missing header `{}`", INPUT_COLUMNS.join(",")),
            ));
        }
        Ok(None)
    }

    /// Up to `n` more points (empty at the end of the file).
    pub(crate) fn next_batch(&mut self, n: usize) -> Result<PointsFile> {
        let mut out = PointsFile {
            file: self.file.clone(),
            ..Default::default()
        };
        while out.points.len() < n {
            match self.next_point()? {
                Some((p, line)) => {
                    out.points.push(p);
                    out.lines.push(line);
                }
                None => break,
            }
        }
        Ok(out)
    }
}

/// One data row's six fields → a point, or the problem with the row.
fn parse_row(fields: &[&str], file: &str, line: usize) -> Result<SamplePoint> {
    use crate::output::number::{printable, ECHO_CHARS};
    if fields.len() != INPUT_COLUMNS.len() {
        return Err(input_error(
            file,
            line,
            format!(
                "expected {} columns (x,y,z,nx,ny,nz), found {}",
                INPUT_COLUMNS.len(),
                fields.len()
            ),
        ));
    }
    let mut v = [0.0f64; 6];
    for (k, f) in fields.iter().enumerate() {
        let x: f64 = f.parse().map_err(|_| {
            input_error(
                file,
                line,
                format!(
                    "column {}: `{}` is not a number",
                    INPUT_COLUMNS[k],
                    printable(f, ECHO_CHARS)
                ),
            )
        })?;
        if !x.is_finite() {
            return Err(input_error(
                file,
                line,
                format!(
                    "column {}: `{}` is not finite",
                    INPUT_COLUMNS[k],
                    printable(f, ECHO_CHARS)
                ),
            ));
        }
        v[k] = x;
    }
    let p = DVec3::new(v[0], v[1], v[2]);
    let n = DVec3::new(v[3], v[4], v[5]);
    // Any magnitude is a direction (1e300 and 1e-300 too): only all zeros is refused.
    if crate::geometry::unit_direction(n).is_none() {
        return Err(input_error(file, line, "the normal (nx, ny, nz) is zero"));
    }
    Ok(SamplePoint { p, n })
}

/// Parses a whole points CSV text; `file` names it in messages. The header is a line
/// `x,y,z,nx,ny,nz`, blank lines are skipped, every row is checked (see the module
/// documentation). The commands stream ([`PointsReader`]); this is the whole-text form.
#[cfg(test)]
pub(crate) fn parse_points(text: &str, file: &str) -> Result<PointsFile> {
    PointsReader::new(text.as_bytes(), file).next_batch(usize::MAX)
}

/// Checks that every point lies inside the room or on its boundary, and not inside an
/// interior object (on its surface is fine: a desk top), with the tolerance
/// 1e-6 · max(1, scene scale); the first one that does not is an [`Error::Input`] naming
/// its line (and the object).
pub(crate) fn check_inside_room(scene: &Scene, pts: &PointsFile) -> Result<()> {
    let tol = 1e-6 * scene.scale().max(1.0);
    for (pt, &line) in pts.points.iter().zip(&pts.lines) {
        let d = scene.room.solid.plane_distance(pt.p);
        let at = format!("({}, {}, {})", pt.p.x, pt.p.y, pt.p.z);
        if d > tol {
            return Err(input_error(
                &pts.file,
                line,
                format!("point lies outside the room: {at} is {d:.6e} m beyond a room face"),
            ));
        }
        // Inside a solid object no light arrives: a value there would be a wrong number.
        let inside = scene
            .objects
            .iter()
            .find(|o| !o.solid.flat && o.solid.plane_distance(pt.p) < -tol);
        if let Some(o) = inside {
            return Err(input_error(
                &pts.file,
                line,
                format!(
                    "point lies inside object \"{}\": {at} is {:.6e} m below its surface",
                    o.name,
                    -o.solid.plane_distance(pt.p)
                ),
            ));
        }
    }
    Ok(())
}

/// Computes every point on the CPU (f64 reference), in parallel.
pub fn compute_points(scene: &Scene, pts: &[SamplePoint]) -> Vec<PointResult> {
    compute_points_with(scene, pts, || {})
}

/// As [`compute_points`], calling `done` once after each point (for a progress bar).
pub(crate) fn compute_points_with<F: Fn() + Sync>(
    scene: &Scene,
    pts: &[SamplePoint],
    done: F,
) -> Vec<PointResult> {
    compute_packed(
        &DirectScene::new(scene),
        scene.sky.horizontal_illuminance(),
        pts,
        done,
    )
}

/// As [`compute_points_with`] with the scene already packed (a stream of batches packs it
/// once) and E_h given.
pub(crate) fn compute_packed<F: Fn() + Sync>(
    packed: &DirectScene,
    e_h: f64,
    pts: &[SamplePoint],
    done: F,
) -> Vec<PointResult> {
    pts.par_iter()
        .map(|pt| {
            let r = PointResult::new(direct_illuminance(packed, pt.p, pt.n), 0.0, e_h);
            done();
            r
        })
        .collect()
}

/// Adds the interreflection solution's indirect illuminance at each point (the exact
/// gather Σ_j M_j C_j(P) with occlusion, in parallel) and updates totals and daylight
/// factors. Does nothing for an inactive solution.
pub(crate) fn add_indirect(
    solution: &crate::radiosity::Solution,
    e_h: f64,
    pts: &[(glam::DVec3, glam::DVec3)],
    results: &mut [PointResult],
) {
    if !solution.is_active() {
        return;
    }
    results
        .par_iter_mut()
        .zip(pts.par_iter())
        .for_each(|(r, (p, n))| {
            *r = PointResult::new(r.direct, solution.indirect_exact(*p, *n), e_h);
        });
}

/// The output CSV: header, then one line per point (`pts` and `results` in the same order).
/// Results print with enough digits to round-trip an f64 (CPU), or an f32 when `single`
/// (GPU results carry f32 precision; more digits would pretend otherwise). The command
/// streams the header and [`format_rows`]; this is the whole-table form.
#[cfg(test)]
pub(crate) fn format_results(pts: &[SamplePoint], results: &[PointResult], single: bool) -> String {
    let mut s = format!("{OUTPUT_HEADER}\n");
    format_rows(pts, results, single, &mut s);
    s
}

/// Appends one output line per point to `s` (the rows of [`format_results`]).
pub(crate) fn format_rows(
    pts: &[SamplePoint],
    results: &[PointResult],
    single: bool,
    s: &mut String,
) {
    use std::fmt::Write;
    assert_eq!(pts.len(), results.len(), "one result per point");
    s.reserve(160 * pts.len());
    for (pt, r) in pts.iter().zip(results) {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{}",
            pt.p.x,
            pt.p.y,
            pt.p.z,
            pt.n.x,
            pt.n.y,
            pt.n.z,
            Num(r.direct_lux, single),
            Num(r.indirect_lux, single),
            Num(r.total_lux, single),
            Num(r.df_percent, single)
        );
    }
}

/// A number printed with the shortest digits that round-trip at its precision.
struct Num(f64, bool);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.1 {
            write!(f, "{}", self.0 as f32)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err_of(text: &str) -> (String, String) {
        match parse_points(text, "p.csv") {
            Err(Error::Input {
                file,
                location,
                message,
            }) => {
                assert_eq!(file, "p.csv");
                (location, message)
            }
            other => panic!("expected an input error, got {other:?}"),
        }
    }

    #[test]
    fn parses_with_spaces_and_blank_lines() {
        let f = parse_points(
            "\n x , y,z,nx,ny,nz\n1, 2 ,3,0,0,1\n\n  4,5,6,1e0,0,-0.5 \n",
            "p.csv",
        )
        .unwrap();
        assert_eq!(f.points.len(), 2);
        assert_eq!(f.lines, vec![3, 5]);
        assert_eq!(
            f.points[1],
            SamplePoint {
                p: DVec3::new(4.0, 5.0, 6.0),
                n: DVec3::new(1.0, 0.0, -0.5)
            }
        );
    }

    #[test]
    fn header_only_is_empty_and_crlf_is_fine() {
        assert!(parse_points("x,y,z,nx,ny,nz\r\n", "p.csv")
            .unwrap()
            .points
            .is_empty());
        assert_eq!(
            parse_points("x,y,z,nx,ny,nz\r\n1,2,3,0,0,1\r\n", "p.csv")
                .unwrap()
                .points
                .len(),
            1
        );
    }

    #[test]
    fn bad_rows_name_their_line() {
        let h = "x,y,z,nx,ny,nz\n";
        let (l, m) = err_of(&format!("{h}1,2,3,0,0,1\n1,2,3,0,0\n"));
        assert_eq!(l, "line 3");
        assert!(m.contains("columns"), "{m}");
        let (l, m) = err_of(&format!("{h}1,2,abc,0,0,1\n"));
        assert_eq!(l, "line 2");
        assert!(m.contains("not a number") && m.contains("column z"), "{m}");
        let (_, m) = err_of(&format!("{h}1,2,NaN,0,0,1\n"));
        assert!(m.contains("not finite"), "{m}");
        let (_, m) = err_of(&format!("{h}1,2,3,0,inf,1\n"));
        assert!(m.contains("not finite"), "{m}");
        let (_, m) = err_of(&format!("{h}1,2,3,0,0,0\n"));
        assert!(m.contains("normal"), "{m}");
        let (_, m) = err_of(&format!("{h}1,2,3,0,0,-0\n"));
        assert!(m.contains("normal") && m.contains("zero"), "{m}");
        let (_, m) = err_of(&format!("{h}1,2,3,0,0,\n"));
        assert!(m.contains("not a number"), "{m}");
    }

    #[test]
    fn normals_of_any_magnitude_are_directions() {
        let f = parse_points(
            "x,y,z,nx,ny,nz\n1,2,3,0,0,1e-300\n1,2,3,1e300,1e300,0\n1,2,3,0,0,5e-324\n",
            "p.csv",
        )
        .unwrap();
        let units: Vec<DVec3> = f
            .points
            .iter()
            .map(|p| crate::geometry::unit_direction(p.n).unwrap())
            .collect();
        assert_eq!(units[0], DVec3::Z);
        assert!((units[1] - DVec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-15);
        assert_eq!(units[2], DVec3::Z);
    }

    #[test]
    fn long_lines_and_binary_input_are_refused_by_line() {
        // /dev/zero: no newline ever comes; the reader stops at the cap.
        let zeros = std::io::Read::take(std::io::repeat(0), 10 * LINE_BYTES_MAX as u64);
        let e = PointsReader::new(std::io::BufReader::new(zeros), "zero")
            .next_point()
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1") && e.contains("longer than"), "{e}");
        let (l, m) = err_of(&format!(
            "x,y,z,nx,ny,nz\n1,2,3,0,0,1\n{}\n",
            "9".repeat(LINE_BYTES_MAX + 1)
        ));
        assert_eq!(l, "line 3");
        assert!(m.contains("longer than"), "{m}");
        // Exactly at the cap is a line (a bad number, not a long line).
        let (_, m) = err_of(&format!("x,y,z,nx,ny,nz\n{}\n", "9".repeat(LINE_BYTES_MAX)));
        assert!(m.contains("columns"), "{m}");
        let bad_utf8 = b"x,y,z,nx,ny,nz\n1,2,\xff,0,0,1\n";
        let e = PointsReader::new(&bad_utf8[..], "p.csv")
            .next_point()
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2") && e.contains("UTF-8"), "{e}");
    }

    #[test]
    fn batches_keep_order_and_line_numbers() {
        let mut text = String::from("x,y,z,nx,ny,nz\n");
        for i in 0..10 {
            text.push_str(&format!("{i},0,0,0,0,1\n\n"));
        }
        let mut r = PointsReader::new(text.as_bytes(), "p.csv");
        let sizes: Vec<usize> = std::iter::from_fn(|| {
            let b = r.next_batch(4).unwrap();
            (!b.points.is_empty()).then_some(b)
        })
        .map(|b| {
            assert_eq!(b.lines[0], 2 + 2 * b.points[0].p.x as usize);
            b.points.len()
        })
        .collect();
        assert_eq!(sizes, [4, 4, 2]);
    }

    #[test]
    fn missing_or_wrong_header() {
        let (l, m) = err_of("");
        assert_eq!(l, "line 1");
        assert!(m.contains("missing header"), "{m}");
        let (l, m) = err_of("\n1,2,3,0,0,1\n");
        assert_eq!(l, "line 2");
        assert!(m.contains("expected the header"), "{m}");
        let (_, m) = err_of("x,y,z,nz,ny,nx\n");
        assert!(m.contains("expected the header"), "{m}");
    }

    #[test]
    fn output_round_trips() {
        let pts = [SamplePoint {
            p: DVec3::new(0.1, 1.0 / 3.0, 2.0),
            n: DVec3::Z,
        }];
        let r = PointResult {
            direct: Breakdown::default(),
            direct_lux: std::f64::consts::PI * 1e3,
            indirect_lux: 0.0,
            total_lux: std::f64::consts::PI * 1e3,
            df_percent: 1e-20,
        };
        let s = format_results(&pts, &[r], false);
        let mut lines = s.lines();
        assert_eq!(lines.next(), Some(OUTPUT_HEADER));
        let vals: Vec<f64> = lines
            .next()
            .unwrap()
            .split(',')
            .map(|f| f.parse().unwrap())
            .collect();
        assert_eq!(
            vals,
            vec![
                0.1,
                1.0 / 3.0,
                2.0,
                0.0,
                0.0,
                1.0,
                r.direct_lux,
                0.0,
                r.total_lux,
                1e-20
            ]
        );
    }
}
