//! The set-up warning for a mode count that splits a group of equal frequencies: `modes = N`
//! keeps the first N columns of the body file's basis (stored in order of frequency), and when
//! column N and column N + 1 have the same frequency (a degenerate pair, e.g. the two bending
//! directions of a square section) the eigen solver's split of their common eigenspace into two
//! columns is arbitrary: a cut between them keeps one arbitrary combination, and the result of
//! the run depends on which (docs/scene-format.md, the `modes` key).

use flexbody_io::body::BodyReader;
use flexbody_io::results::significant;
use flexbody_io::scene::{BodyModel, Scene};

/// Two frequencies f₁ ≤ f₂ are equal when f₂ − f₁ ≤ this × f₂ \[-\]. Measured on the body files
/// of the bundled meshes: the degenerate pairs of the hex8 and hex20 blocks (square sections)
/// are equal to 1e-16 … 1.1e-10 (round-off of the eigen solve); the bending pairs of the tet10
/// blocks and beam, split by the mesh's asymmetry, are 1.0e-6 … 1.5e-4 apart, and the distinct
/// modes of a 300-mode basis from 5.7e-5. 1e-8 is 100× above the round-off and 100× below the
/// closest pair a mesh splits: a pair split by the mesh has definite modes and is not flagged.
pub const DEGENERATE_TOLERANCE: f64 = 1e-8;

/// True if frequencies `a` and `b` are equal to [`DEGENERATE_TOLERANCE`].
fn equal(a: f64, b: f64) -> bool {
    (a - b).abs() <= DEGENERATE_TOLERANCE * a.abs().max(b.abs())
}

/// The group of equal frequencies a cut after `n` columns splits: its first and last mode,
/// numbered from 1 (`first ≤ n < last`); `None` if the cut is between distinct frequencies or
/// keeps every column (or none).
pub fn split_group(frequencies_hz: &[f64], n: usize) -> Option<(usize, usize)> {
    if n == 0 || n >= frequencies_hz.len() || !equal(frequencies_hz[n - 1], frequencies_hz[n]) {
        return None;
    }
    let mut lo = n - 1;
    while lo > 0 && equal(frequencies_hz[lo - 1], frequencies_hz[lo]) {
        lo -= 1;
    }
    let mut hi = n;
    while hi + 1 < frequencies_hz.len() && equal(frequencies_hz[hi], frequencies_hz[hi + 1]) {
        hi += 1;
    }
    Some((lo + 1, hi + 1))
}

/// A body whose `modes` splits a group of equal frequencies.
#[derive(Debug, Clone, PartialEq)]
pub struct DegenerateCut {
    /// Body name.
    pub body: String,
    /// File name of its body file.
    pub file: String,
    /// Its mode count N.
    pub modes: usize,
    /// First and last mode of the group (from 1).
    pub group: (usize, usize),
    /// The group's frequencies \[Hz\].
    pub frequencies_hz: Vec<f64>,
}

impl DegenerateCut {
    /// The mode counts that keep the group whole or leave it out: `first − 1` (if ≥ 1) and
    /// `last`.
    pub fn instead(&self) -> Vec<usize> {
        let (first, last) = self.group;
        (first > 1)
            .then_some(first - 1)
            .into_iter()
            .chain([last])
            .collect()
    }
}

impl std::fmt::Display for DegenerateCut {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (first, last) = self.group;
        let n = last - first + 1;
        let kept = self.modes + 1 - first;
        let what = if n == 2 { "pair" } else { "group" };
        let freqs: Vec<String> = self
            .frequencies_hz
            .iter()
            .map(|x| format!("{} Hz", significant(*x, 10)))
            .collect();
        let spread = self.frequencies_hz.last().unwrap_or(&0.0)
            - self.frequencies_hz.first().unwrap_or(&0.0);
        let top = self.frequencies_hz.last().copied().unwrap_or(0.0);
        let relative = if top > 0.0 { spread / top } else { 0.0 };
        let instead: Vec<String> = self
            .instead()
            .iter()
            .map(|k| format!("`modes = {k}`"))
            .collect();
        write!(
            f,
            "body '{}': `modes = {}` keeps {kept} of the degenerate {what} of modes {first}–{last} \
             of {} ({}: equal to {:.1e} relative, within {DEGENERATE_TOLERANCE:e}), whose split \
             into columns is arbitrary, so the run depends on which combination was kept; use {}",
            self.body,
            self.modes,
            self.file,
            freqs.join(", "),
            relative,
            instead.join(" or ")
        )
    }
}

/// The bodies of `scene` whose `modes` splits a group of equal frequencies of their body file
/// (module docs), in scene order. Reads `/modes/frequencies_hz` of each ffrf, ffrf-lumped or
/// fncf body with `modes`; a file that cannot be read is skipped (building the body reports it).
pub fn degenerate_cuts(scene: &Scene) -> Vec<DegenerateCut> {
    let mut out = Vec::new();
    for body in &scene.bodies {
        let BodyModel::Ffrf(f) = &body.model else {
            continue;
        };
        let Some(modes) = f.modes.as_ref().map(|m| m.value) else {
            continue;
        };
        let Ok(Some(freqs)) = BodyReader::open(&f.file.value).and_then(|r| r.mode_frequencies_hz())
        else {
            continue;
        };
        if let Some(group) = split_group(&freqs, modes) {
            out.push(DegenerateCut {
                body: body.name.value.clone(),
                file: f.file.value.file_name().map_or_else(
                    || f.file.value.display().to_string(),
                    |n| n.to_string_lossy().to_string(),
                ),
                modes,
                group,
                frequencies_hz: freqs[group.0 - 1..group.1].to_vec(),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first columns of the clamped hex20 block of 1 × 0.1 × 0.1 m (Craig–Bampton on
    /// its end face): bending pairs equal to round-off, then distinct frequencies.
    const BLOCK: [f64; 8] = [
        83.73825238,
        83.73825238 * (1.0 + 2.5e-12),
        502.69470949,
        502.69470949 * (1.0 - 2.2e-13),
        745.28205011,
        1298.98935651,
        1326.02341946,
        1326.02341946,
    ];

    #[test]
    fn a_cut_inside_a_pair_is_found_and_others_are_not() {
        assert_eq!(split_group(&BLOCK, 1), Some((1, 2)));
        assert_eq!(split_group(&BLOCK, 3), Some((3, 4)));
        assert_eq!(split_group(&BLOCK, 7), Some((7, 8)));
        for n in [0, 2, 4, 5, 6, 8, 9] {
            assert_eq!(split_group(&BLOCK, n), None, "n = {n}");
        }
        // a pair split by a tet mesh (1e-6 apart) is distinct; one 1e-10 apart is degenerate
        assert_eq!(split_group(&[100.0, 100.0001, 200.0], 1), None);
        assert_eq!(split_group(&[100.0, 100.0 + 1e-8, 200.0], 1), Some((1, 2)));
        // a triple: the whole group, whichever cut splits it
        let triple = [1.0, 5.0, 5.0, 5.0, 9.0];
        assert_eq!(split_group(&triple, 2), Some((2, 4)));
        assert_eq!(split_group(&triple, 3), Some((2, 4)));
    }

    #[test]
    fn the_warning_names_body_count_frequencies_and_what_to_choose() {
        let cut = DegenerateCut {
            body: "blk".into(),
            file: "cb.h5".into(),
            modes: 3,
            group: (3, 4),
            frequencies_hz: BLOCK[2..4].to_vec(),
        };
        assert_eq!(cut.instead(), [2, 4]);
        let text = cut.to_string();
        for part in [
            "body 'blk'",
            "`modes = 3` keeps 1 of the degenerate pair of modes 3–4 of cb.h5",
            "502.6947095 Hz, 502.6947095 Hz",
            "within 1e-8",
            "use `modes = 2` or `modes = 4`",
        ] {
            assert!(text.contains(part), "{part:?} not in {text}");
        }
        let first = DegenerateCut {
            modes: 1,
            group: (1, 2),
            ..cut
        };
        assert_eq!(first.instead(), [2]);
        assert!(first.to_string().ends_with("use `modes = 2`"));
    }
}
