//! Text templates compiled into the binary (`include_str!`): the replay page, the Slurm batch
//! script. A placeholder is a `__NAME__` token.

/// Replaces each placeholder of `template` once, in one pass, so that text substituted for one
/// placeholder is never scanned for another.
pub fn fill(template: &str, subs: &[(&str, &str)]) -> String {
    let mut out =
        String::with_capacity(template.len() + subs.iter().map(|s| s.1.len()).sum::<usize>());
    let mut rest = template;
    loop {
        let next = subs
            .iter()
            .filter_map(|(k, v)| rest.find(k).map(|at| (at, *k, *v)))
            .min_by_key(|s| s.0);
        match next {
            Some((at, key, value)) => {
                out.push_str(&rest[..at]);
                out.push_str(value);
                rest = &rest[at + key.len()..];
            }
            None => {
                out.push_str(rest);
                return out;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::fill;

    #[test]
    fn fill_replaces_each_placeholder_once_without_rescanning() {
        let out = fill("a __X__ b __Y__ c", &[("__X__", "__Y__"), ("__Y__", "y")]);
        assert_eq!(out, "a __Y__ b y c");
        // Every occurrence is replaced; a key that is a prefix of another does not cut it.
        let out = fill("__O__ __O_Q__ __O__", &[("__O__", "o"), ("__O_Q__", "q")]);
        assert_eq!(out, "o q o");
    }
}
