//! Which columns a points file has: its format (a CSV with a header, or a Radiance `.pts`
//! sensor file chosen by the extension) and, for a CSV, where each column stands, read from
//! the header by name (contract in `docs/SCENE_FORMAT.md`, "Points files").

use std::path::Path;

/// The most columns a CSV header may name (the six, an `id` and 57 others): a bound on the
/// work per row and on what is echoed, far above what a designer's sheet carries.
pub(crate) const COLUMNS_MAX: usize = 64;

/// The names of the fields of a `.pts` line, for messages (Radiance calls the normal the
/// direction `dx dy dz`).
pub(crate) const PTS_FIELDS: [&str; 6] = ["x", "y", "z", "dx", "dy", "dz"];

/// Column names the outputs of `points`, `vsc` and `sunlight` write: an extra column of
/// that name would make the output's header ambiguous, so the header refuses it.
const OUTPUT_NAMES: [&str; 8] = [
    "direct_lux",
    "indirect_lux",
    "total_lux",
    "df_percent",
    "vsc_percent",
    "window",
    "sun_hours",
    "level",
];

/// The format of a points file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Format {
    /// A CSV with a header naming `x,y,z,nx,ny,nz` (any case), an optional `id`, others.
    Csv,
    /// A Radiance sensor file: no header, each non-blank line `x y z dx dy dz`.
    Pts,
}

impl Format {
    /// `.pts` in any case is a Radiance sensor file; every other name (none, `.csv`,
    /// `/dev/stdin`) is a CSV, as before `.pts` was read.
    pub(crate) fn of(path: &Path) -> Format {
        match path.extension() {
            Some(e) if e.eq_ignore_ascii_case("pts") => Format::Pts,
            _ => Format::Csv,
        }
    }
}

/// Where each column of a row stands, from the header (or the fixed order of `.pts`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Layout {
    /// The positions in a row of x, y, z, nx, ny, nz.
    coords: [usize; 6],
    /// The position of the `id` column, if there is one.
    id: Option<usize>,
    /// The positions of the other columns, in file order.
    extras: Vec<usize>,
    /// The header's text for each of `extras` (trimmed, case kept).
    extra_names: Vec<String>,
    /// How many fields every row has.
    width: usize,
    /// The header's names joined by commas, as written (for messages).
    names: String,
}

impl Layout {
    /// The six columns in order and nothing else: a `.pts` line, or a CSV headed
    /// `x,y,z,nx,ny,nz`.
    pub(crate) fn plain() -> Layout {
        Layout {
            coords: [0, 1, 2, 3, 4, 5],
            id: None,
            extras: Vec::new(),
            extra_names: Vec::new(),
            width: 6,
            names: super::INPUT_COLUMNS.join(","),
        }
    }

    /// The layout a CSV header (its comma-separated, trimmed fields) names, or why it
    /// names none (the caller adds the file, the line and the header's text).
    pub(crate) fn from_header(fields: &[&str]) -> Result<Layout, String> {
        if fields.len() > COLUMNS_MAX {
            return Err(format!("{} columns, at most {COLUMNS_MAX}", fields.len()));
        }
        let mut coords = [usize::MAX; 6];
        let (mut id, mut extras, mut extra_names) = (None, Vec::new(), Vec::new());
        let mut seen: Vec<String> = Vec::with_capacity(fields.len());
        for (k, name) in fields.iter().enumerate() {
            let lower = name.to_ascii_lowercase();
            check_name(name, &lower, k, &seen)?;
            if let Some(c) = super::INPUT_COLUMNS.iter().position(|&c| c == lower) {
                coords[c] = k;
            } else if lower == "id" {
                id = Some(k);
            } else {
                extras.push(k);
                extra_names.push(name.to_string());
            }
            seen.push(lower);
        }
        check_coords(&coords)?;
        Ok(Layout {
            coords,
            id,
            extras,
            extra_names,
            width: fields.len(),
            names: fields.join(","),
        })
    }

    /// How many fields each row must have.
    pub(crate) fn width(&self) -> usize {
        self.width
    }

    /// The header's names joined by commas, as written (`x,y,z,nx,ny,nz` for `.pts`).
    pub(crate) fn names(&self) -> &str {
        &self.names
    }

    /// True when rows carry an id or other columns to write back.
    pub(crate) fn passes_through(&self) -> bool {
        self.id.is_some() || !self.extras.is_empty()
    }

    /// The six coordinate fields of a row (of [`Layout::width`] fields), x … nz.
    pub(crate) fn coords<'a>(&self, fields: &[&'a str]) -> [&'a str; 6] {
        self.coords.map(|k| fields[k])
    }

    /// What a row writes before and after its command's columns: `"ID,"` and
    /// `",EXTRA1,EXTRA2"` (both empty for a plain file).
    pub(crate) fn passed(&self, fields: &[&str]) -> super::Passed {
        super::Passed {
            lead: self
                .id
                .map(|k| format!("{},", fields[k]))
                .unwrap_or_default(),
            tail: self
                .extras
                .iter()
                .map(|&k| format!(",{}", fields[k]))
                .collect(),
        }
    }

    /// The output header: `id,` (when the file has an id), `command_header`, then the
    /// other columns' names as the input wrote them.
    pub(crate) fn output_header(&self, command_header: &str) -> String {
        let lead = if self.id.is_some() { "id," } else { "" };
        let tail: String = self.extra_names.iter().map(|n| format!(",{n}")).collect();
        format!("{lead}{command_header}{tail}")
    }
}

/// Refuses a header name that is empty, given twice or one the outputs write.
fn check_name(name: &str, lower: &str, k: usize, seen: &[String]) -> Result<(), String> {
    if name.is_empty() {
        return Err(format!("column {} has no name", k + 1));
    }
    if let Some(j) = seen.iter().position(|s| s == lower) {
        return Err(format!(
            "column `{lower}` appears twice (columns {} and {})",
            j + 1,
            k + 1
        ));
    }
    if OUTPUT_NAMES.contains(&lower) {
        return Err(format!(
            "`{lower}` is a column the output writes: rename it"
        ));
    }
    Ok(())
}

/// Every coordinate column present and in the order x, y, z, nx, ny, nz. The order is kept
/// from the first contract: a file headed `x,y,z,nz,ny,nx` is more likely rows written
/// x … nz under a mistyped header than a deliberate order, and reading it by name would
/// turn every normal silently; the id and other columns may stand anywhere.
fn check_coords(coords: &[usize; 6]) -> Result<(), String> {
    let missing: Vec<&str> = super::INPUT_COLUMNS
        .iter()
        .zip(coords)
        .filter(|(_, &k)| k == usize::MAX)
        .map(|(c, _)| *c)
        .collect();
    if !missing.is_empty() {
        return Err(format!("no column {}", missing.join(", ")));
    }
    if coords.windows(2).any(|w| w[0] > w[1]) {
        return Err("x,y,z,nx,ny,nz out of order".into());
    }
    Ok(())
}

/// A hint for a first line that is data, not a header: six numbers separated by commas
/// (a header is missing) or by whitespace (a Radiance sensor file under another name).
pub(crate) fn headerless_hint(line: &str) -> Option<&'static str> {
    let numbers = |fields: Vec<&str>| {
        fields.len() == 6 && fields.iter().all(|f| f.trim().parse::<f64>().is_ok())
    };
    if numbers(line.split(',').collect()) {
        Some("this line is a row of numbers: put the header `x,y,z,nx,ny,nz` before it")
    } else if numbers(line.split_whitespace().collect()) {
        Some(
            "this line is six numbers separated by spaces, like a Radiance sensor file \
             (`x y z dx dy dz`): name the file `.pts`",
        )
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_extension_chooses_the_format() {
        for (name, f) in [
            ("a.pts", Format::Pts),
            ("dir/a.PTS", Format::Pts),
            ("a.Pts", Format::Pts),
            ("a.csv", Format::Csv),
            ("pts", Format::Csv),
            ("a.pts.csv", Format::Csv),
            ("/dev/stdin", Format::Csv),
        ] {
            assert_eq!(Format::of(Path::new(name)), f, "{name}");
        }
    }

    #[test]
    fn header_names_in_any_case_with_id_and_extras_anywhere() {
        let l =
            Layout::from_header(&["room", "X", "Id", "y", "Z", "Note", "nX", "NY", "nz"]).unwrap();
        assert_eq!(l.coords, [1, 3, 4, 6, 7, 8]);
        assert_eq!(l.id, Some(2));
        assert_eq!(l.extras, [0, 5]);
        assert_eq!(l.output_header("x,y,v"), "id,x,y,v,room,Note");
        let row = ["r1", "1", "p7", "2", "3", "n", "0", "0", "1"];
        assert_eq!(l.coords(&row), ["1", "2", "3", "0", "0", "1"]);
        let p = l.passed(&row);
        assert_eq!((p.lead.as_str(), p.tail.as_str()), ("p7,", ",r1,n"));
        let plain = Layout::from_header(&super::super::INPUT_COLUMNS).unwrap();
        assert_eq!(plain, Layout::plain());
        assert_eq!(l.names(), "room,X,Id,y,Z,Note,nX,NY,nz");
        assert!(!plain.passes_through());
        assert_eq!(plain.output_header("x,v"), "x,v");
    }

    #[test]
    fn bad_headers_say_why() {
        let e = |h: &[&str]| Layout::from_header(h).unwrap_err();
        assert!(e(&["x", "y", "z", "nx", "ny"]).contains("no column nz"));
        assert!(e(&["x", "X", "y", "z", "nx", "ny", "nz"]).contains("`x` appears twice"));
        assert!(e(&["id", "x", "y", "z", "nx", "ny", "nz", "ID"]).contains("`id` appears twice"));
        assert!(e(&["x", "y", "z", "nz", "ny", "nx"]).contains("out of order"));
        assert!(e(&["x", "y", "z", "nx", "ny", "nz", ""]).contains("column 7 has no name"));
        assert!(e(&["x", "y", "z", "nx", "ny", "nz", "Total_Lux"]).contains("output writes"));
        let wide: Vec<String> = (0..COLUMNS_MAX - 5).map(|k| format!("c{k}")).collect();
        let mut h: Vec<&str> = super::super::INPUT_COLUMNS.to_vec();
        h.extend(wide.iter().map(String::as_str));
        assert!(e(&h).contains("at most 64"), "{}", e(&h));
        h.pop();
        assert_eq!(Layout::from_header(&h).unwrap().width(), COLUMNS_MAX);
    }

    #[test]
    fn hints_for_data_in_place_of_a_header() {
        assert!(headerless_hint("1,2,3,0,0,1").unwrap().contains("header"));
        assert!(headerless_hint(" 1\t2  3 0 0 1").unwrap().contains(".pts"));
        assert_eq!(headerless_hint("x,y,z,nz,ny,nx"), None);
        assert_eq!(headerless_hint("1,2,3,0,0"), None);
    }
}
