//! Where each mission item of a QGroundControl `.plan` file begins, as a line number for the
//! error messages of [`super::mission_file`]: the elements of the `mission.items` array found
//! by reading the JSON text itself (strings, escapes and nesting respected), so that an item
//! without a `command` key, or with keys in any order, is still named at its own line.

/// Line (1-based) where item `index` of `mission.items` begins; the line of the `items` key
/// when the text does not show that item, 1 when it shows no `items` key at all.
pub fn line_of_item(text: &str, index: usize) -> usize {
    let (key, starts) = item_starts(text);
    let offset = starts.get(index).copied().or(key).unwrap_or(0);
    text[..offset].matches('\n').count() + 1
}

/// The offset of the `"items"` key of `"mission"` and of each element of its array.
fn item_starts(text: &str) -> (Option<usize>, Vec<usize>) {
    let Some(key) = text
        .find("\"mission\"")
        .and_then(|m| text[m..].find("\"items\"").map(|k| m + k))
    else {
        return (None, Vec::new());
    };
    let Some(open) = text[key..].find('[').map(|o| key + o) else {
        return (Some(key), Vec::new());
    };
    let mut starts = Vec::new();
    let (mut depth, mut in_string, mut escaped, mut expecting) = (0usize, false, false, true);
    for (i, c) in text.bytes().enumerate().skip(open + 1) {
        if in_string {
            match c {
                _ if escaped => escaped = false,
                b'\\' => escaped = true,
                b'"' => in_string = false,
                _ => {}
            }
            continue;
        }
        match c {
            b'}' | b']' if depth == 0 => break, // the end of the array
            b'}' | b']' => depth -= 1,
            b',' if depth == 0 => expecting = true,
            c if c.is_ascii_whitespace() => {}
            c => {
                if depth == 0 && expecting {
                    starts.push(i);
                    expecting = false;
                }
                match c {
                    b'"' => in_string = true,
                    b'{' | b'[' => depth += 1,
                    _ => {}
                }
            }
        }
    }
    (Some(key), starts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn items_are_found_by_their_braces_whatever_keys_they_hold() {
        let text = "{\"mission\": {\"items\": [\n  {\"command\": 1, \"s\": \"}],{\\\"\"},\n  \
                    {\"comand\": 2,\n   \"params\": [[1], {}]},\n  7,\n  \"x\"\n]}}";
        assert_eq!(line_of_item(text, 0), 2);
        assert_eq!(
            line_of_item(text, 1),
            3,
            "no `command` key: still its own line"
        );
        assert_eq!(line_of_item(text, 2), 5);
        assert_eq!(line_of_item(text, 3), 6);
        assert_eq!(
            line_of_item(text, 4),
            1,
            "past the items: the `items` key's line"
        );
        assert_eq!(line_of_item("{}", 0), 1);
        assert_eq!(line_of_item("{\"mission\": {\"items\": 5", 0), 1);
    }
}
