//! EULUMDAT photometric files (`.ldt`): one field a line, in order: company, type,
//! symmetry Isym, the number Mc of C planes and their spacing, the number Ng of gamma angles
//! and their spacing, report number, luminaire name and number, file name, date, six sizes,
//! four heights of the luminous area, the downward flux fraction, the light output ratio, the
//! conversion factor, the tilt, the number n of lamp sets with six lines for each (lamps,
//! type, total flux, colour, rendering, watts), ten direct ratios, the Mc C angles, the Ng
//! gamma angles, then the intensities in cd per 1000 lm for the C planes the symmetry keeps
//! (Isym 0: all Mc; 1: one; 2: C0 to C180; 3: C90 to C270; 4: C0 to C90), Ng values each.
//! Intensities are the values times the first lamp set's total flux / 1000 (the sets are
//! alternative fittings) times the conversion factor; the symmetry is unfolded as for IES files ([`crate::light::goniometric`]), C90
//! to C270 mirrored about that plane.

use std::path::Path;

use crate::error::{Error, Place, Result};
use crate::light::goniometric::{Intensities, MAX_ANGLES};

/// The lines of a file, read one field at a time with the line each came from.
struct Fields<'a> {
    lines: Vec<&'a str>,
    at: usize,
    path: &'a Path,
}

impl<'a> Fields<'a> {
    fn text(&mut self, what: &str) -> Result<&'a str> {
        let line = self.lines.get(self.at).copied().ok_or_else(|| {
            Error::parse(
                self.path,
                Place::Line(self.at),
                format!("the file ends before {what}"),
            )
        })?;
        self.at += 1;
        Ok(line.trim())
    }

    fn number(&mut self, what: &str) -> Result<f64> {
        let line = self.at + 1;
        let text = self.text(what)?;
        super::finite_number(self.path, line, what, &text.replace(',', "."))
    }

    fn count(&mut self, what: &str, min: usize) -> Result<usize> {
        let line = self.at + 1;
        let v = self.number(what)?;
        super::whole_count(self.path, line, what, v, min, MAX_ANGLES)
    }

    fn numbers(&mut self, n: usize, what: &str) -> Result<Vec<f64>> {
        (0..n).map(|_| self.number(what)).collect()
    }
}

/// The table of an EULUMDAT file's text (`path` names it in errors).
pub fn parse(text: &str, path: &Path) -> Result<Intensities> {
    let mut f = Fields {
        lines: text.lines().collect(),
        at: 0,
        path,
    };
    f.text("the company")?;
    f.number("the type indicator")?;
    let symmetry_line = f.at + 1;
    let symmetry = f.count("the symmetry indicator", 0)?;
    if symmetry > 4 {
        return Err(Error::parse(
            path,
            Place::Line(symmetry_line),
            format!("symmetry indicator {symmetry}: 0 to 4"),
        ));
    }
    let planes = f.count("the number of C planes", 1)?;
    f.number("the C planes' spacing")?;
    let gammas = f.count("the number of gamma angles", 1)?;
    f.number("the gamma angles' spacing")?;
    for what in [
        "the report number",
        "the luminaire's name",
        "its number",
        "the file name",
        "the date",
    ] {
        f.text(what)?;
    }
    for what in [
        "the luminaire's length",
        "its width",
        "its height",
        "the luminous area's length",
        "its width",
        "its height at C0",
        "at C90",
        "at C180",
        "at C270",
        "the downward flux fraction",
        "the light output ratio",
    ] {
        f.number(what)?;
    }
    let conversion = f.number("the conversion factor")?;
    f.number("the tilt")?;
    let sets = f.count("the number of lamp sets", 1)?;
    // The sets are alternative fittings: the intensities are for the first.
    let mut flux = 0.0;
    for set in 0..sets {
        f.text("a lamp set's number of lamps")?;
        f.text("its lamp type")?;
        let total = f.number("its total luminous flux")?;
        if set == 0 {
            flux = total;
        }
        for what in ["its colour", "its colour rendering", "its wattage"] {
            f.text(what)?;
        }
    }
    f.numbers(10, "a direct ratio")?;
    let c_angles = f.numbers(planes, "a C angle")?;
    let gamma = f.numbers(gammas, "a gamma angle")?;
    let (first, kept) = match symmetry {
        0 => (0, planes),
        1 => (0, 1),
        2 => (0, planes / 2 + 1),
        3 => (planes / 4, planes / 2 + 1),
        _ => (0, planes / 4 + 1),
    };
    if first + kept > planes || kept.saturating_mul(gammas) > MAX_ANGLES * 10 {
        return Err(Error::parse(
            path,
            Place::Line(symmetry_line),
            format!("symmetry {symmetry} keeps {kept} of {planes} C planes: too many"),
        ));
    }
    let factor = flux / 1000.0 * conversion;
    let values: Vec<f64> = f
        .numbers(kept * gammas, "an intensity")?
        .into_iter()
        .map(|v| v * factor)
        .collect();
    let stored: Vec<(f64, &[f64])> = (0..kept)
        .map(|k| (c_angles[first + k], &values[k * gammas..(k + 1) * gammas]))
        .collect();
    let (horizontal, candela): (Vec<f64>, Vec<f64>) = if symmetry == 3 {
        // C90 to C270, mirrored about that plane: I(C) = I(180 - C) for C < 90 and
        // I(540 - C) above 270; unfolded here to a full table.
        let at = |c: f64| {
            let k = stored.partition_point(|(a, _)| *a < c - 1e-9);
            stored
                .get(k)
                .filter(|(a, _)| (a - c).abs() < 1e-9)
                .map(|(_, v)| v.to_vec())
        };
        let mut h = Vec::new();
        let mut cd = Vec::new();
        let mut angles: Vec<f64> = stored
            .iter()
            .map(|(c, _)| 180.0 - c)
            .filter(|&c| c >= 0.0)
            .collect();
        angles.extend(stored.iter().map(|(c, _)| *c));
        angles.extend(
            stored
                .iter()
                .map(|(c, _)| 540.0 - c)
                .filter(|&c| c <= 360.0),
        );
        angles.sort_by(f64::total_cmp);
        angles.dedup();
        for c in angles {
            let source = if c < 90.0 {
                180.0 - c
            } else if c > 270.0 {
                540.0 - c
            } else {
                c
            };
            let column = at(source).ok_or_else(|| {
                Error::parse(
                    path,
                    Place::File,
                    format!("no C plane at {source} for C = {c}"),
                )
            })?;
            h.push(c);
            cd.extend(column);
        }
        (h, cd)
    } else {
        (
            stored.iter().map(|(c, _)| *c).collect(),
            stored.iter().flat_map(|(_, v)| v.iter().copied()).collect(),
        )
    };
    Intensities::new(gamma, horizontal, candela)
        .map_err(|e| Error::parse(path, Place::File, e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An EULUMDAT file of 4 C planes (0, 90, 180, 270) and 3 gamma angles, symmetry `isym`,
    /// 2000 lm, the values given (cd/klm) for the planes the symmetry keeps.
    fn ldt(isym: usize, values: &[f64]) -> String {
        let mut lines = vec![
            "meshhaze".to_string(),
            "1".into(),
            isym.to_string(),
            "4".into(),
            "90".into(),
            "3".into(),
            "45".into(),
            "report".into(),
            "test luminaire".into(),
            "1".into(),
            "test.ldt".into(),
            "2026-12-24".into(),
        ];
        lines.extend(
            [
                "100", "100", "50", "80", "80", "0", "0", "0", "0", "100", "80", "1", "0", "1",
            ]
            .map(String::from),
        );
        lines.extend(["1", "LED", "2000", "3000K", "1A", "20"].map(String::from));
        lines.extend((0..10).map(|_| "0.5".to_string()));
        lines.extend(["0", "90", "180", "270"].map(String::from));
        lines.extend(["0", "45", "90"].map(String::from));
        lines.extend(values.iter().map(|v| v.to_string()));
        lines.join("\r\n")
    }

    #[test]
    fn each_symmetry_unfolds_to_the_same_table() {
        // I(C, gamma) cd/klm: C0 (100, 50, 0), C90 (80, 40, 0), C180 (60, 30, 0), C270 = C90.
        let full = parse(
            &ldt(
                0,
                &[100., 50., 0., 80., 40., 0., 60., 30., 0., 80., 40., 0.],
            ),
            Path::new("a.ldt"),
        )
        .unwrap();
        // 2000 lm: twice the values.
        assert_eq!(full.candela(0.0, 0.0), 200.0);
        assert_eq!(full.candela(45.0, 90.0), 80.0);
        assert_eq!(full.candela(45.0, 180.0), 60.0);
        let bilateral = parse(
            &ldt(2, &[100., 50., 0., 80., 40., 0., 60., 30., 0.]),
            Path::new("b.ldt"),
        )
        .unwrap();
        for (g, c) in [(0.0, 0.0), (20.0, 45.0), (45.0, 270.0), (60.0, 300.0)] {
            assert!(
                (bilateral.candela(g, c) - full.candela(g, c)).abs() < 1e-12,
                "{g} {c}"
            );
        }
        let rotational = parse(&ldt(1, &[100., 50., 0.]), Path::new("c.ldt")).unwrap();
        assert_eq!(rotational.candela(45.0, 123.0), 100.0);
        // Symmetric about C90-C270: stored C90, C180, C270; C0 mirrors C180.
        let mirrored = parse(
            &ldt(3, &[80., 40., 0., 60., 30., 0., 80., 40., 0.]),
            Path::new("d.ldt"),
        )
        .unwrap();
        assert_eq!(mirrored.candela(0.0, 0.0), 120.0);
        assert_eq!(mirrored.candela(45.0, 0.0), 60.0);
        assert_eq!(mirrored.candela(45.0, 90.0), 80.0);
    }

    #[test]
    fn bad_files_are_refused_at_their_line() {
        let text = ldt(0, &[100., 50., 0., 80., 40., 0., 60., 30., 0., 80., 40.]);
        let error = parse(&text, Path::new("short.ldt"))
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("short.ldt") && error.contains("ends before an intensity"),
            "{error}"
        );
        let text = ldt(7, &[]);
        let error = parse(&text, Path::new("sym.ldt")).unwrap_err().to_string();
        assert!(
            error.contains("line 3") && error.contains("symmetry indicator 7"),
            "{error}"
        );
        let text = ldt(
            0,
            &[100., 50., 0., 80., 40., 0., 60., 30., 0., 80., 40., 0.],
        )
        .replace("\r\n2000\r\n", "\r\nmany\r\n");
        let error = parse(&text, Path::new("flux.ldt")).unwrap_err().to_string();
        assert!(
            error.contains("line 29") && error.contains("'many'"),
            "{error}"
        );
    }
}
