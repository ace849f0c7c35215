//! Robustness: random edits of the real robots' URDF never make the parser panic.

use super::*;

#[derive(Clone, Debug)]
enum Edit {
    Delete(usize),
    Replace(usize, char),
    Insert(usize, char),
}

fn edit() -> impl Strategy<Value = Edit> {
    let c = prop::sample::select(vec![
        '<', '>', '/', '"', '\'', '=', ' ', '\n', '0', '1', '-', '.', 'e', 'n', 'a', 'i', 'f', 'x', '&', ';', '#',
        '\u{0}', 'é', '関', '!', '?',
    ]);
    prop_oneof![
        any::<usize>().prop_map(Edit::Delete),
        (any::<usize>(), c.clone()).prop_map(|(i, c)| Edit::Replace(i, c)),
        (any::<usize>(), c).prop_map(|(i, c)| Edit::Insert(i, c)),
    ]
}

fn mutate(text: &str, edits: &[Edit]) -> String {
    let mut chars: Vec<char> = text.chars().collect();
    for e in edits {
        let n = chars.len().max(1);
        match *e {
            Edit::Delete(i) if !chars.is_empty() => {
                chars.remove(i % n);
            }
            Edit::Replace(i, c) if !chars.is_empty() => chars[i % n] = c,
            Edit::Insert(i, c) => chars.insert(i % (chars.len() + 1), c),
            _ => {}
        }
    }
    chars.into_iter().collect()
}

/// Replaces the value of the `k`-th attribute (`="..."`) of `text`, counting cyclically.
fn replace_attribute(text: &str, k: usize, value: &str) -> String {
    let starts: Vec<usize> = text.match_indices("=\"").map(|(i, _)| i + 2).collect();
    if starts.is_empty() {
        return text.to_string();
    }
    let start = starts[k % starts.len()];
    let Some(len) = text[start..].find('"') else { return text.to_string() };
    format!("{}{}{}", &text[..start], value, &text[start + len..])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, ..ProptestConfig::default() })]

    #[test]
    fn mutated_attribute_values_never_panic(
        edits in prop::collection::vec((any::<usize>(), prop::sample::select(vec![
            "", " ", "nan", "-inf", "1e999", "-1e308", "1e308", "1e-320", "-1", "0", "-0", "1 2", "1 2 3", "0 0 0",
            "1 2 3 4", "abc", "revolute", "fixed", "floating", "continuous", "prismatic", "base", "link1", "tool",
            "carriage", "joint1", "b_fixed", "&amp;", "関", "1.2", "1.1",
        ])), 1..6),
        which in 0usize..4,
    ) {
        let base = [TREE, NAMES, PENDULUM, PANDA][which];
        let mut text = base.to_string();
        for (k, v) in &edits {
            text = replace_attribute(&text, *k, v);
        }
        if let Err(e) = from_str(&text, "m.urdf") {
            prop_assert!(e.to_string().starts_with("m.urdf: "), "{}", e);
        }
    }

    #[test]
    fn mutated_urdf_never_panics(edits in prop::collection::vec(edit(), 1..8), which in 0usize..4) {
        let base = [TREE, NAMES, PENDULUM, UR5][which];
        let text = mutate(base, &edits);
        // Ok or Err, never a panic; errors name the file.
        if let Err(e) = from_str(&text, "m.urdf") {
            prop_assert!(e.to_string().starts_with("m.urdf: "), "{}", e);
        }
    }

    #[test]
    fn truncated_urdf_never_panics(cut in 0usize..4000) {
        let chars: Vec<char> = TREE.chars().collect();
        let text: String = chars[..cut.min(chars.len())].iter().collect();
        let _ = from_str(&text, "m.urdf");
    }
}
