//! Did-you-mean suggestions, one rule for every name a user types: scene keys and
//! enumeration values (the `scene` crate) and the variables and functions of metric
//! expressions ([`crate::expr`]).

/// The closest of `candidates` to `word`, if it is close enough to be a likely typo.
///
/// Distance is the optimal-string-alignment distance (Levenshtein plus adjacent
/// transpositions, so `thtea` is one edit from `theta`; `strsim::osa_distance`). A likely
/// typo is at most max(2, |candidate|/3) edits away, or an abbreviation (a prefix of three
/// or more letters counts as one edit); and it must keep some of the word (distance below
/// both lengths), so that a one-letter name does not "suggest" an unrelated one-letter
/// name. `word` itself is never suggested.
pub fn did_you_mean<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let word_len = word.chars().count();
    candidates
        .into_iter()
        .filter(|c| *c != word)
        .map(|c| {
            let d = strsim::osa_distance(word, c);
            let abbreviation = word_len >= 3 && c.starts_with(word);
            (if abbreviation { d.min(1) } else { d }, c)
        })
        .filter(|&(d, c)| {
            let len = c.chars().count();
            d <= 2.max(len / 3) && d < word_len.max(len)
        })
        .min_by_key(|&(d, _)| d)
        .map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::did_you_mean;

    #[test]
    fn typos_transpositions_and_abbreviations() {
        let keys = ["spin", "mass", "charge", "inclination", "theta", "phi"];
        assert_eq!(did_you_mean("spinn", keys), Some("spin"));
        assert_eq!(did_you_mean("thtea", keys), Some("theta"));
        assert_eq!(did_you_mean("incl", keys), Some("inclination"));
        assert_eq!(did_you_mean("inclinatoin", keys), Some("inclination"));
        assert_eq!(did_you_mean("temperature", keys), None);
    }

    #[test]
    fn short_names_and_the_word_itself() {
        assert_eq!(did_you_mean("x", ["y", "z"]), None);
        assert_eq!(did_you_mean("r", ["r", "M"]), None);
        assert_eq!(did_you_mean("sn", ["sin", "cos"]), Some("sin"));
    }
}
