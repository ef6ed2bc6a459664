//! "Did you mean" hints: the valid names closest to a misspelt one, by the optimal string
//! alignment distance (Damerau–Levenshtein restricted to non-overlapping edits: insertions,
//! deletions, substitutions and swaps of two neighbouring characters each count 1; Boytsov,
//! ACM J. Exp. Algorithmics 16, 2011, section 2.2). Case differences count nothing, so
//! `"Revolute"` finds `"revolute"`.

/// The optimal string alignment distance between `a` and `b`, in characters, ignoring case.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().flat_map(char::to_lowercase).collect();
    let b: Vec<char> = b.chars().flat_map(char::to_lowercase).collect();
    // three rows of the dynamic-programming table: i − 2, i − 1, i
    let mut before: Vec<usize> = vec![0; b.len() + 1];
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    let mut row = vec![0; b.len() + 1];
    for i in 1..=a.len() {
        row[0] = i;
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut d = (previous[j] + 1)
                .min(row[j - 1] + 1)
                .min(previous[j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                d = d.min(before[j - 2] + 1);
            }
            row[j] = d;
        }
        std::mem::swap(&mut before, &mut previous);
        std::mem::swap(&mut previous, &mut row);
    }
    previous[b.len()]
}

/// The largest distance at which a candidate is offered for `name`: 1 for names of up to 4
/// characters, 2 for longer ones (so `"fx"` offers `"fy"`, and `"x"` does not offer every other
/// one-letter name unless it is one edit away).
fn reach(name: &str) -> usize {
    if name.chars().count() <= 4 {
        1
    } else {
        2
    }
}

/// The candidates closest to `name` within reach (distance ≤ 1 for names of up to 4
/// characters, ≤ 2 for longer ones), all at the smallest distance found, in their given order,
/// at most three; empty when `name` is itself a candidate or none is close.
pub fn closest<'a, S: AsRef<str> + ?Sized + 'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a S>,
) -> Vec<&'a str> {
    let scored: Vec<(usize, &str)> = candidates
        .into_iter()
        .map(|c| (edit_distance(name, c.as_ref()), c.as_ref()))
        .collect();
    if scored.iter().any(|(_, c)| *c == name) {
        return Vec::new();
    }
    let Some(best) = scored.iter().map(|(d, _)| *d).min() else {
        return Vec::new();
    };
    if best > reach(name) {
        return Vec::new();
    }
    let mut out: Vec<&str> = Vec::new();
    for (_, c) in scored.into_iter().filter(|(d, _)| *d == best) {
        if !out.contains(&c) && out.len() < 3 {
            out.push(c);
        }
    }
    out
}

/// ` (did you mean "x"?)`, ` (did you mean "x" or "y"?)` naming the [`closest`] candidates in
/// double quotes, or an empty string when none is close.
pub fn did_you_mean<'a, S: AsRef<str> + ?Sized + 'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a S>,
) -> String {
    hint(&closest(name, candidates), '"')
}

/// The same as [`did_you_mean`] with the names in backticks (TOML keys: `` `rho_inf` ``).
pub fn did_you_mean_key<'a, S: AsRef<str> + ?Sized + 'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a S>,
) -> String {
    hint(&closest(name, candidates), '`')
}

fn hint(names: &[&str], quote: char) -> String {
    if names.is_empty() {
        return String::new();
    }
    let quoted: Vec<String> = names.iter().map(|n| format!("{quote}{n}{quote}")).collect();
    let text = match quoted.as_slice() {
        [one] => one.clone(),
        [rest @ .., last] => format!("{} or {last}", rest.join(", ")),
        [] => unreachable!("names is not empty"),
    };
    format!(" (did you mean {text}?)")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_count_insertions_deletions_substitutions_and_swaps() {
        assert_eq!(edit_distance("rho_inf", "rho_inf"), 0);
        assert_eq!(edit_distance("rhoinf", "rho_inf"), 1); // deletion
        assert_eq!(edit_distance("rho__inf", "rho_inf"), 1); // insertion
        assert_eq!(edit_distance("rho_inx", "rho_inf"), 1); // substitution
        assert_eq!(edit_distance("rho_nif", "rho_inf"), 1); // swap of neighbours
        assert_eq!(edit_distance("Revolute", "revolute"), 0); // case
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("abc", ""), 3);
        // optimal string alignment: "ca" → "abc" is 3 (no edit of a swapped pair again)
        assert_eq!(edit_distance("ca", "abc"), 3);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        // symmetric
        assert_eq!(edit_distance("hinge.velocty", "hinge.velocity"), 1);
        assert_eq!(edit_distance("hinge.velocity", "hinge.velocty"), 1);
    }

    #[test]
    fn the_closest_names_within_reach_are_offered() {
        let keys = ["end_time", "step", "integrator", "rho_inf", "gravity"];
        assert_eq!(closest("rhoinf", &keys), ["rho_inf"]);
        assert_eq!(closest("stpe", &keys), ["step"]);
        assert_eq!(closest("integrater", &keys), ["integrator"]);
        assert!(closest("colour", &keys).is_empty());
        assert!(
            closest("step", &keys).is_empty(),
            "a valid name needs no hint"
        );
        // short names: one edit only
        let axes = ["fx", "fy", "fz", "tx", "ty", "tz"];
        assert_eq!(closest("fq", &axes), ["fx", "fy", "fz"]);
        assert!(closest("ab", &axes).is_empty());
        // ties keep the given order, at most three
        let many = ["ab1", "ab2", "ab3", "ab4"];
        assert_eq!(closest("ab", &many), ["ab1", "ab2", "ab3"]);
        assert!(closest::<str>("x", Vec::<&str>::new()).is_empty());
    }

    #[test]
    fn hints_quote_the_names() {
        let levels = ["position", "velocity", "acceleration"];
        assert_eq!(
            did_you_mean("velocty", &levels),
            " (did you mean \"velocity\"?)"
        );
        assert_eq!(did_you_mean("torque", &levels), "");
        assert_eq!(
            did_you_mean_key("rhoinf", &["rho_inf"]),
            " (did you mean `rho_inf`?)"
        );
        assert_eq!(
            did_you_mean("fq", &["fx", "fy", "fz"]),
            " (did you mean \"fx\", \"fy\" or \"fz\"?)"
        );
    }
}
