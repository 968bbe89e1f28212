//! "Did you mean …?" for a name that is not there: the closest known names by edit distance,
//! close enough to be a slip (a third of the name's length, at least two edits but fewer than
//! the name has characters; a swap of two neighbours is one), or that begin with the name.

/// `"; did you mean 'x'?"`, or `""` when no known name is close.
pub fn did_you_mean<'a>(name: &str, known: impl IntoIterator<Item = &'a str>) -> String {
    let n = name.chars().count();
    let limit = (n / 3).max(2).min(n.saturating_sub(1));
    let lower = name.to_lowercase();
    let mut best: Vec<(usize, &str)> = known
        .into_iter()
        .map(|k| {
            let k_lower = k.to_lowercase();
            match k_lower.starts_with(&lower) && n > 1 {
                true => (1, k),
                false => (strsim::osa_distance(&lower, &k_lower), k),
            }
        })
        .filter(|&(d, _)| d <= limit)
        .collect();
    best.sort_unstable();
    best.dedup_by_key(|(_, k)| *k);
    let names: Vec<String> = best.iter().take(3).map(|(_, k)| format!("'{k}'")).collect();
    match names.is_empty() {
        true => String::new(),
        false => format!("; did you mean {}?", names.join(" or ")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn close_names_are_suggested_far_ones_not() {
        let known = ["psi", "phi", "psi_dot", "omega1"];
        assert_eq!(did_you_mean("pis", known), "; did you mean 'psi' or 'phi'?");
        assert_eq!(did_you_mean("omega", known), "; did you mean 'omega1'?");
        assert_eq!(did_you_mean("u1", known), "");
        assert_eq!(did_you_mean("omeg", known), "; did you mean 'omega1'?");
        assert_eq!(did_you_mean("x", known), "");
        assert_eq!(did_you_mean("PSI_DOT", known), "; did you mean 'psi_dot'?");
    }
}
