//! Close-match suggestions for unknown words (§5.2): Damerau–Levenshtein with a length-based bound.

/// Optimal-string-alignment distance; a match that differs only in letter case counts as 0.
pub fn distance(a: &str, b: &str) -> usize {
    if a.eq_ignore_ascii_case(b) || a.to_lowercase() == b.to_lowercase() {
        return 0;
    }
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let (n, m) = (a.len(), b.len());
    let mut d = vec![vec![0usize; m + 1]; n + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=n {
        for j in 1..=m {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut v = (d[i - 1][j] + 1).min(d[i][j - 1] + 1).min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                v = v.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = v;
        }
    }
    d[n][m]
}

/// The closest candidate within distance 1 (names of up to 4 characters) or 2; ties go to the
/// name that sorts first.
pub fn close_match<'a>(name: &str, candidates: &[&'a str]) -> Option<&'a str> {
    let limit = if name.chars().count() <= 4 { 1 } else { 2 };
    let mut best: Option<(usize, &'a str)> = None;
    for &c in candidates {
        if c == name || c.chars().count().abs_diff(name.chars().count()) > limit {
            continue;
        }
        let d = distance(name, c);
        if d <= limit && best.is_none_or(|(bd, bn)| d < bd || (d == bd && c < bn)) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches() {
        assert_eq!(distance("food", "foo"), 1);
        assert_eq!(distance("ab", "ba"), 1);
        assert_eq!(distance("Print", "print"), 0);
        assert_eq!(close_match("foo", &["food", "fob", "x"]), Some("fob"));
        assert_eq!(close_match("prnt", &["print", "pop"]), Some("print"));
        assert_eq!(close_match("swpa", &["swap"]), Some("swap"));
        assert_eq!(close_match("zzzz", &["swap"]), None);
        assert_eq!(close_match("replicat", &["replicateWord"]), None);
    }
}
