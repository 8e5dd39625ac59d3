//! IES LM-63 photometric files (`.ies`; the 1986, 1991, 1995 and 2002 editions): keyword
//! lines up to `TILT=`, then numbers separated by blanks, commas or line ends: the number of
//! lamps, lumens per lamp, the candela multiplier, the numbers of vertical and horizontal
//! angles, the photometric type (1 = C, the only one read), the units, the luminous
//! opening's three sizes, the ballast factor, the ballast-lamp photometric factor and the
//! input watts, then the vertical angles, the horizontal angles and the candela values
//! (for each horizontal angle, one per vertical angle). Intensities are the values times
//! the candela multiplier and the ballast factor, and, in the editions before 2002, the
//! ballast-lamp photometric factor (2002 left that field for future use, 2019 gives it to
//! the file generation type). `TILT=NONE` and
//! `TILT=INCLUDE` (its tilt table read and left unused: meshhaze lamps do not tilt their
//! lamp inside the luminaire) are read; a tilt in another file is refused.

use std::path::Path;

use crate::error::{Error, Place, Result};
use crate::light::goniometric::{Intensities, MAX_ANGLES};

/// The table of an IES file's text (`path` names it in errors).
pub fn parse(text: &str, path: &Path) -> Result<Intensities> {
    let bad = |line: usize, why: String| Error::parse(path, Place::Line(line), why);
    let lines: Vec<&str> = text.lines().collect();
    let tilt = lines
        .iter()
        .position(|l| l.trim_start().to_ascii_uppercase().starts_with("TILT"))
        .ok_or_else(|| Error::parse(path, Place::File, "no TILT= line: not an IES LM-63 file"))?;
    let tilt_value = lines[tilt].split_once('=').map_or("", |(_, v)| v.trim());
    let mut tokens = Tokens {
        tokens: lines[tilt + 1..]
            .iter()
            .enumerate()
            .flat_map(|(i, l)| {
                l.split(|c: char| c.is_whitespace() || c == ',')
                    .filter(|t| !t.is_empty())
                    .map(move |t| (tilt + 2 + i, t))
            })
            .collect(),
        at: 0,
        line: tilt + 1,
        path,
    };
    match tilt_value.to_ascii_uppercase().as_str() {
        "NONE" => {}
        "INCLUDE" => {
            let _geometry = tokens.number("the tilt's lamp-to-luminaire geometry")?;
            let pairs = tokens.count("the tilt's number of angles")?;
            for _ in 0..2 * pairs {
                tokens.number("the tilt's angles and factors")?;
            }
        }
        other => {
            return Err(bad(
                tilt + 1,
                format!("TILT={other}: a tilt in another file is not read (TILT=NONE or INCLUDE)"),
            ));
        }
    }
    let _lamps = tokens.number("the number of lamps")?;
    let _lumens = tokens.number("the lumens per lamp")?;
    let multiplier = tokens.number("the candela multiplier")?;
    let vertical_count = tokens.count("vertical angles")?;
    let horizontal_count = tokens.count("horizontal angles")?;
    let photometric_type = tokens.number("the photometric type")?;
    if photometric_type != 1.0 {
        return Err(bad(
            tokens.line,
            format!(
                "photometric type {photometric_type}: meshhaze reads type C (1), not A (3) or B (2)"
            ),
        ));
    }
    for what in ["the units type", "the width", "the length", "the height"] {
        tokens.number(what)?;
    }
    let ballast = tokens.number("the ballast factor")?;
    let ballast_lamp = tokens.number("the ballast-lamp photometric factor")?;
    let _watts = tokens.number("the input watts")?;
    if vertical_count.saturating_mul(horizontal_count) > MAX_ANGLES * 10 {
        return Err(bad(
            tokens.line,
            format!("{vertical_count} x {horizontal_count} intensities: too many"),
        ));
    }
    let vertical = tokens.numbers(vertical_count, "a vertical angle")?;
    let horizontal = tokens.numbers(horizontal_count, "a horizontal angle")?;
    let first = lines.first().map_or("", |l| l.trim()).to_ascii_uppercase();
    let modern = first.contains("LM-63-2002") || first.contains("LM-63-2019");
    let factor = multiplier * ballast * if modern { 1.0 } else { ballast_lamp };
    let candela: Vec<f64> = tokens
        .numbers(vertical_count * horizontal_count, "an intensity")?
        .into_iter()
        .map(|v| v * factor)
        .collect();
    Intensities::new(vertical, horizontal, candela)
        .map_err(|e| Error::parse(path, Place::File, e.to_string()))
}

/// The numbers after the TILT line, each with its line (1-based).
struct Tokens<'a> {
    tokens: Vec<(usize, &'a str)>,
    at: usize,
    /// The line of the last number read.
    line: usize,
    path: &'a Path,
}

impl Tokens<'_> {
    fn number(&mut self, what: &str) -> Result<f64> {
        let Some(&(line, token)) = self.tokens.get(self.at) else {
            return Err(Error::parse(
                self.path,
                Place::Line(self.line),
                format!("the file ends before {what}"),
            ));
        };
        self.at += 1;
        self.line = line;
        super::finite_number(self.path, line, what, token)
    }

    /// A count of angles: a whole number from 1 to [`MAX_ANGLES`].
    fn count(&mut self, what: &str) -> Result<usize> {
        let v = self.number(what)?;
        super::whole_count(self.path, self.line, what, v, 1, MAX_ANGLES)
    }

    fn numbers(&mut self, n: usize, what: &str) -> Result<Vec<f64>> {
        (0..n).map(|_| self.number(what)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPOT: &str = "IESNA:LM-63-2002\n[TEST] a test\n[MANUFAC] meshhaze\nTILT=NONE\n\
        1 1000 2.0 3 1 1 2 0.1 0.1 0.0\n1.0 1.0 40\n0 45 90\n0\n100 50 0\n";

    #[test]
    fn a_small_file_reads_as_its_table() {
        let table = parse(SPOT, Path::new("spot.ies")).unwrap();
        // Multiplier 2: 200 cd straight down, 100 at 45 degrees, 0 at 90 and beyond.
        assert_eq!(table.candela(0.0, 0.0), 200.0);
        assert_eq!(table.candela(45.0, 123.0), 100.0);
        assert!((table.candela(22.5, 300.0) - 150.0).abs() < 1e-12);
        assert_eq!(table.candela(120.0, 0.0), 0.0);
        let included = SPOT.replace("TILT=NONE\n", "TILT=INCLUDE\n1\n2\n0 90\n1 1\n");
        assert_eq!(parse(&included, Path::new("t.ies")).unwrap(), table);
    }

    #[test]
    fn bad_files_are_refused_at_their_line() {
        let path = Path::new("bad.ies");
        for (text, says) in [
            ("[TEST]\n1 2 3\n", "no TILT= line"),
            ("TILT=lamp.tlt\n", "a tilt in another file"),
            (
                "TILT=NONE\n1 1000 1 3 1 2 2 0 0 0\n1 1 40\n",
                "photometric type 2",
            ),
            (
                "TILT=NONE\n1 1000 1 2.5 1 1 2 0 0 0\n",
                "vertical angles 2.5",
            ),
            (
                "TILT=NONE\n1 1000 1 3 1 1 2 0 0 0\n1 1 40\n0 45 90\n0\n100 x 0\n",
                "line 6",
            ),
            (
                "TILT=NONE\n1 1000 1 3 1 1 2 0 0 0\n1 1 40\n0 45 90\n0\n100 50\n",
                "ends before",
            ),
            (
                "TILT=NONE\n1 1000 1 3 1 1 2 0 0 0\n1 1 40\n0 90 45\n0\n1 1 1\n",
                "increasing",
            ),
            (
                "TILT=NONE\n1 1000 1 1 2 1 2 0 0 0\n1 1 40\n0\n0 45\n1 1\n",
                "end at 45",
            ),
            (
                "TILT=NONE\n1 1000 1 1 1 1 2 0 0 0\n1 1 40\n0\n0\n-5\n",
                "negative",
            ),
        ] {
            let error = parse(text, path).unwrap_err().to_string();
            assert!(
                error.contains(says) && error.contains("bad.ies"),
                "{text}: {error}"
            );
        }
    }
}
