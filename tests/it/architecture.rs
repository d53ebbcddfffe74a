//! The library's modules import one another without cycles: every module's dependencies are
//! read from its source (`use` statements and paths in code, re-exports followed to the module
//! that defines the item), and the graph must have no strongly connected part larger than one
//! module. `cargo test --release --test it architecture -- --nocapture` prints the graph.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// A module path below the crate root, e.g. `["scenes", "couette", "run"]`.
type Module = Vec<String>;

/// One source file: its module and its code (comments and unit-test modules cut off).
struct Source {
    module: Module,
    code: String,
    /// Child modules it declares (`mod x;`, `pub mod x;`).
    children: BTreeSet<String>,
}

fn sources() -> Vec<Source> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    let mut stack = vec![root.clone()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                files.push(path);
            }
        }
    }
    files
        .into_iter()
        .filter(|p| !p.starts_with(root.join("bin")))
        .map(|path| {
            let rel = path.strip_prefix(&root).unwrap().with_extension("");
            let mut module: Module = rel
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect();
            if module.last().is_some_and(|m| m == "mod" || m == "lib") {
                module.pop();
            }
            let text = std::fs::read_to_string(&path).unwrap();
            // Unit tests sit at the end of a file, in `#[cfg(test)] mod tests`.
            let text = text.split("#[cfg(test)]\nmod tests").next().unwrap();
            let code: String = text
                .lines()
                .filter(|l| !l.trim_start().starts_with("//"))
                .map(|l| format!("{l}\n"))
                .collect();
            let code = blank_strings(&code);
            let children = code
                .lines()
                .filter_map(|l| {
                    let l = l.trim().strip_prefix("pub ").unwrap_or(l.trim());
                    let l = l.strip_prefix("pub(crate) ").unwrap_or(l);
                    l.strip_prefix("mod ")?
                        .strip_suffix(';')
                        .map(str::to_string)
                })
                .collect();
            Source {
                module,
                code,
                children,
            }
        })
        .collect()
}

/// `code` with the text of its string literals blanked out (quotes kept), so that words in
/// messages (`in use by …`) never read as code; char literals are stepped over.
fn blank_strings(code: &str) -> String {
    let chars: Vec<char> = code.chars().collect();
    let mut out = String::with_capacity(code.len());
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        // A char literal: 'x' or '\x' (a lifetime `'a` has no closing quote there).
        if c == '\'' {
            let len = if chars.get(i + 1) == Some(&'\\') {
                4
            } else {
                3
            };
            if chars.get(i + len - 1) == Some(&'\'') {
                out.extend(&chars[i..i + len]);
                i += len;
                continue;
            }
        }
        // A raw string r"…" or r#"…"#: ends at the quote and as many hashes.
        if c == 'r'
            && !chars
                .get(i.wrapping_sub(1))
                .is_some_and(|p| p.is_alphanumeric())
        {
            let hashes = chars[i + 1..].iter().take_while(|&&h| h == '#').count();
            if chars.get(i + 1 + hashes) == Some(&'"') {
                let close: String = std::iter::once('"')
                    .chain("#".repeat(hashes).chars())
                    .collect();
                let body: String = chars[i + 2 + hashes..].iter().collect();
                let end = body.find(&close).map_or(body.len(), |e| e);
                let body_chars = body[..end].chars().count();
                out.push_str("r\"");
                out.extend(std::iter::repeat_n(' ', body_chars));
                out.push('"');
                i += 2 + hashes + body_chars + close.chars().count();
                continue;
            }
        }
        if c == '"' {
            out.push('"');
            i += 1;
            while i < chars.len() && chars[i] != '"' {
                let skip = if chars[i] == '\\' { 2 } else { 1 };
                out.extend(std::iter::repeat_n(' ', skip.min(chars.len() - i)));
                i += skip;
            }
            out.push('"');
            i += 1;
            continue;
        }
        out.push(c);
        i += 1;
    }
    out
}

/// Expands a `use` tree such as `a::{b, c::{d, e}}` into its paths.
fn expand(tree: &str) -> Vec<String> {
    let tree = tree.trim();
    let Some(open) = tree.find('{') else {
        return vec![tree.to_string()];
    };
    let prefix = &tree[..open];
    let inner = &tree[open + 1..tree.rfind('}').unwrap()];
    let (mut parts, mut depth, mut start) = (Vec::new(), 0, 0);
    for (i, ch) in inner.char_indices() {
        match ch {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&inner[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&inner[start..]);
    parts
        .into_iter()
        .filter(|p| !p.trim().is_empty())
        .flat_map(|p| expand(p).into_iter().map(move |q| format!("{prefix}{q}")))
        .collect()
}

/// Every path the code names that starts at the crate root, `super`, `self` or one of its
/// children, as segments from the crate root, with whether it is a re-export (`pub use`).
fn paths(s: &Source) -> Vec<(Vec<String>, bool)> {
    let absolute = |p: &str| -> Option<Vec<String>> {
        let segs: Vec<String> = p
            .split("::")
            .map(|x| x.trim().split(" as ").next().unwrap().trim().to_string())
            .collect();
        let first = segs.first()?.as_str();
        let base: Module = match first {
            "crate" => Vec::new(),
            "super" => s.module[..s.module.len().saturating_sub(1)].to_vec(),
            "self" => s.module.clone(),
            c if s.children.contains(c) => {
                let mut m = s.module.clone();
                m.push(c.to_string());
                return Some(m.into_iter().chain(segs[1..].iter().cloned()).collect());
            }
            _ => return None,
        };
        Some(base.into_iter().chain(segs[1..].iter().cloned()).collect())
    };
    let mut out = Vec::new();
    let code = &s.code;
    // `use` statements, with their trees.
    let mut rest = code.as_str();
    while let Some(at) = rest.find("use ") {
        let before = &rest[..at];
        let reexport = before.ends_with("pub ") || before.ends_with("pub(crate) ");
        let boundary = before.is_empty() || before.ends_with(|c: char| c.is_whitespace());
        let tail = &rest[at + 4..];
        let end = tail.find(';').unwrap_or(tail.len());
        if boundary {
            for p in expand(&tail[..end]) {
                if let Some(segs) = absolute(&p) {
                    out.push((segs, reexport));
                }
            }
        }
        rest = &tail[end.min(tail.len())..];
    }
    // Paths written in code (outside `use` statements, read above): `crate::a::b`,
    // `super::a`, `child::a`.
    let mut code_only = String::new();
    let mut rest = code.as_str();
    while let Some(at) = rest.find("use ") {
        let boundary = rest[..at].is_empty() || rest[..at].ends_with(|c: char| c.is_whitespace());
        code_only.push_str(&rest[..at]);
        let tail = &rest[at..];
        if boundary {
            rest = &tail[tail.find(';').map_or(tail.len(), |e| e + 1)..];
        } else {
            code_only.push_str("use ");
            rest = &tail[4..];
        }
    }
    code_only.push_str(rest);
    let code = &code_only;
    let starts = ["crate::".to_string(), "super::".to_string()]
        .into_iter()
        .chain(s.children.iter().map(|c| format!("{c}::")));
    for start in starts {
        let mut rest = code.as_str();
        while let Some(at) = rest.find(&start) {
            let preceded = rest[..at]
                .chars()
                .next_back()
                .is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':');
            if preceded {
                rest = &rest[at + start.len()..];
                continue;
            }
            let tail = &rest[at..];
            let len = tail
                .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                .unwrap_or(tail.len());
            if let Some(segs) = absolute(tail[..len].trim_end_matches(':')) {
                out.push((segs, false));
            }
            rest = &tail[len.max(1)..];
        }
    }
    out
}

#[test]
fn the_library_has_no_import_cycles() {
    let sources = sources();
    let modules: BTreeSet<Module> = sources.iter().map(|s| s.module.clone()).collect();
    // Re-exports: (module, item) → the module it comes from.
    let mut reexports: BTreeMap<(Module, String), Module> = BTreeMap::new();
    let longest = |segs: &[String]| -> Module {
        (0..=segs.len())
            .rev()
            .map(|k| segs[..k].to_vec())
            .find(|m| modules.contains(m))
            .unwrap_or_default()
    };
    for s in &sources {
        for (segs, reexport) in paths(s) {
            if reexport && let Some(item) = segs.last() {
                let from = longest(&segs);
                if from != s.module {
                    reexports.insert((s.module.clone(), item.clone()), from);
                }
            }
        }
    }
    let mut graph: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    for s in &sources {
        let edges = graph.entry(s.module.clone()).or_default();
        for (segs, reexport) in paths(s) {
            if reexport {
                continue;
            }
            let mut target = longest(&segs);
            if let Some(item) = segs.get(target.len())
                && let Some(from) = reexports.get(&(target.clone(), item.clone()))
            {
                target = from.clone();
            }
            if target != s.module && !target.is_empty() {
                edges.insert(target);
            }
        }
    }
    for (m, to) in &graph {
        let to: Vec<String> = to.iter().map(|t| t.join("::")).collect();
        println!("{} -> {}", m.join("::"), to.join(", "));
    }
    // Cycles: a module that reaches itself.
    let mut cycles = Vec::new();
    for start in graph.keys() {
        let mut seen = BTreeSet::new();
        let mut stack: Vec<(Module, Vec<Module>)> = vec![(start.clone(), vec![start.clone()])];
        while let Some((m, trail)) = stack.pop() {
            for next in graph.get(&m).into_iter().flatten() {
                if next == start {
                    cycles.push(
                        trail
                            .iter()
                            .chain([start])
                            .map(|x| x.join("::"))
                            .collect::<Vec<_>>()
                            .join(" → "),
                    );
                } else if seen.insert(next.clone()) {
                    let mut t = trail.clone();
                    t.push(next.clone());
                    stack.push((next.clone(), t));
                }
            }
        }
    }
    assert!(
        graph.len() > 40 && graph.values().map(BTreeSet::len).sum::<usize>() > 100,
        "the scan found too few modules or imports: {} modules",
        graph.len()
    );
    assert!(cycles.is_empty(), "import cycles:\n{}", cycles.join("\n"));
}
