//! The source tree's shape, checked: no two files of a crate that use each other (a two-file
//! import cycle), no file of `plant/src` over 800 lines, no function over 120 lines in the bench
//! (`plant/src/bench/`) or the flight program's executive (`fsw/src/executive.rs`).
//!
//! Edges are the module paths a file names (`use crate::a::b`, `crate::a::b::f()`,
//! `super::c`, grouped `use` lists expanded), resolved to the deepest module file that exists.
//! A module and its own ancestors are not a cycle: a `mod.rs` declares and re-exports its
//! children by construction. Unit-test modules (`#[cfg(test)] mod ... { }`) are not edges: a
//! test may check one module against another, independent, one.
//!
//! Run alone: `cargo test --release -p system-tests --test architecture`; it reads sources
//! only and starts no process.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Longest file allowed in `plant/src`, lines.
const MAX_PLANT_FILE_LINES: usize = 800;
/// Longest function allowed in the bench and the executive, lines (signature to closing brace).
const MAX_FUNCTION_LINES: usize = 120;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the workspace")
        .to_path_buf()
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// A crate: its root directory and root file (`lib.rs` or a binary's `main.rs`).
struct CrateRoot {
    dir: PathBuf,
    root_file: PathBuf,
}

/// The module path of `file` under `krate` (`["bench", "run"]`), or `None` if it is not
/// part of that crate (another binary's tree).
fn module_of(krate: &CrateRoot, file: &Path) -> Option<Vec<String>> {
    if file == krate.root_file {
        return Some(Vec::new());
    }
    let rel = file.strip_prefix(&krate.dir).ok()?;
    let mut segs: Vec<String> = rel
        .iter()
        .map(|s| s.to_string_lossy().into_owned())
        .collect();
    let last = segs.pop()?;
    let stem = last.strip_suffix(".rs")?;
    if stem != "mod" {
        segs.push(stem.to_string());
    }
    Some(segs)
}

/// Text with comments and string/char literals blanked (kept line count), so that a path in a
/// doc comment or a message is not an edge and a brace in a string is not a block.
fn code_only(src: &str) -> String {
    let b = src.as_bytes();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if c == b'/' && b.get(i + 1) == Some(&b'*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
                    depth += 1;
                    i += 2;
                } else if b[i] == b'*' && b.get(i + 1) == Some(&b'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    if b[i] == b'\n' {
                        out.push('\n');
                    }
                    i += 1;
                }
            }
        } else if c == b'r' && (b.get(i + 1) == Some(&b'"') || b.get(i + 1) == Some(&b'#')) {
            // A raw string r"..." or r#"..."#.
            let mut j = i + 1;
            let mut hashes = 0;
            while b.get(j) == Some(&b'#') {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&b'"') {
                out.push(c as char);
                i += 1;
                continue;
            }
            j += 1;
            loop {
                match b.get(j) {
                    None => break,
                    Some(b'"') if (1..=hashes).all(|k| b.get(j + k) == Some(&b'#')) => {
                        j += 1 + hashes;
                        break;
                    }
                    Some(b'\n') => out.push('\n'),
                    _ => {}
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                if b[i] == b'\\' {
                    i += 1;
                }
                if b.get(i) == Some(&b'\n') {
                    out.push('\n');
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if c == b'\'' {
            // A char literal ('x', '\n', '\u{..}') or a lifetime ('a): only the former is skipped.
            let close = if b.get(i + 1) == Some(&b'\\') {
                (i + 2..b.len().min(i + 12)).find(|&k| b[k] == b'\'')
            } else if b.get(i + 2) == Some(&b'\'') {
                Some(i + 2)
            } else {
                None
            };
            match close {
                Some(k) => {
                    out.push_str("' '");
                    i = k + 1;
                }
                None => {
                    out.push('\'');
                    i += 1;
                }
            }
        } else {
            out.push(c as char);
            i += 1;
        }
    }
    out
}

/// `code` without its inline `#[cfg(test)] mod name { ... }` blocks.
fn without_test_modules(code: &str) -> String {
    let mut out = String::with_capacity(code.len());
    let mut rest = code;
    while let Some(k) = rest.find("#[cfg(test)]") {
        let after = &rest[k + "#[cfg(test)]".len()..];
        let trimmed = after.trim_start();
        let unqualified = ["pub(crate) ", "pub(super) ", "pub "]
            .iter()
            .find_map(|v| trimmed.strip_prefix(v))
            .unwrap_or(trimmed);
        let is_inline_mod = unqualified.starts_with("mod ")
            && trimmed
                .find(['{', ';'])
                .is_some_and(|e| trimmed.as_bytes()[e] == b'{');
        if !is_inline_mod {
            out.push_str(&rest[..k + 1]);
            rest = &rest[k + 1..];
            continue;
        }
        out.push_str(&rest[..k]);
        let open = k + (rest.len() - k - trimmed.len()) + trimmed.find('{').unwrap_or(0);
        let mut depth = 0usize;
        let mut end = rest.len();
        for (j, c) in rest.bytes().enumerate().skip(open) {
            match c {
                b'{' => depth += 1,
                b'}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = j + 1;
                        break;
                    }
                }
                _ => {}
            }
        }
        // Keep the line count.
        out.extend(rest[k..end].bytes().filter(|&c| c == b'\n').map(|_| '\n'));
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}

/// `use` trees expanded to plain paths: `a::{b::c, d}` -> `a::b::c`, `a::d`.
fn expand_use(tree: &str) -> Vec<String> {
    let tree: String = tree.chars().filter(|c| !c.is_whitespace()).collect();
    let Some(open) = tree.find('{') else {
        return vec![tree];
    };
    let prefix = &tree[..open];
    let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
    let mut parts = Vec::new();
    let (mut depth, mut start) = (0, 0);
    for (k, ch) in inner.char_indices() {
        match ch {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&inner[start..k]);
                start = k + 1;
            }
            _ => {}
        }
    }
    parts.push(&inner[start..]);
    parts
        .into_iter()
        .filter(|p| !p.is_empty())
        .flat_map(|p| expand_use(&format!("{prefix}{p}")))
        .collect()
}

/// Every path the code names that starts at `crate::` or `super::`.
fn named_paths(code: &str) -> Vec<String> {
    let mut paths = Vec::new();
    // `use` statements, grouped lists included.
    let mut rest = code;
    while let Some(k) = rest.find("use ") {
        let before_ok = k == 0 || !rest.as_bytes()[k - 1].is_ascii_alphanumeric();
        let after = &rest[k + 4..];
        if before_ok && let Some(end) = after.find(';') {
            let stmt = &after[..end];
            if stmt.trim_start().starts_with("crate::") || stmt.trim_start().starts_with("super::")
            {
                paths.extend(expand_use(stmt));
            }
        }
        rest = &rest[k + 4..];
    }
    // Paths in expressions and types.
    let b = code.as_bytes();
    for start in ["crate::", "super::"] {
        let mut from = 0;
        while let Some(k) = code[from..].find(start) {
            let at = from + k;
            from = at + start.len();
            if at > 0
                && (b[at - 1].is_ascii_alphanumeric() || b[at - 1] == b'_' || b[at - 1] == b':')
            {
                continue;
            }
            let end = code[at..]
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == ':'))
                .map_or(code.len(), |e| at + e);
            paths.push(code[at..end].to_string());
        }
    }
    paths
}

/// The module file `path` (named from `here`) lands in: its deepest existing module.
fn resolve(
    path: &str,
    here: &[String],
    modules: &BTreeMap<Vec<String>, PathBuf>,
) -> Option<PathBuf> {
    let mut segs: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
    let mut base: Vec<String> = match segs.first() {
        Some(&"crate") => {
            segs.remove(0);
            Vec::new()
        }
        Some(&"super") => {
            let mut b = here.to_vec();
            while segs.first() == Some(&"super") {
                segs.remove(0);
                b.pop();
            }
            b
        }
        _ => return None,
    };
    let mut found = modules.get(&base).cloned();
    for s in segs {
        base.push(s.to_string());
        match modules.get(&base) {
            Some(f) => found = Some(f.clone()),
            None => break,
        }
    }
    found
}

/// Every pair of files of one crate that name each other.
fn two_file_cycles(krate: &CrateRoot, files: &[PathBuf]) -> Vec<(PathBuf, PathBuf)> {
    let modules: BTreeMap<Vec<String>, PathBuf> = files
        .iter()
        .filter_map(|f| module_of(krate, f).map(|m| (m, f.clone())))
        .collect();
    let mut edges: BTreeSet<(PathBuf, PathBuf)> = BTreeSet::new();
    for (module, file) in &modules {
        let code = code_only(&std::fs::read_to_string(file).expect("source readable"));
        for p in named_paths(&without_test_modules(&code)) {
            if let Some(target) = resolve(&p, module, &modules)
                && &target != file
            {
                edges.insert((file.clone(), target));
            }
        }
    }
    let module_of_file: BTreeMap<&PathBuf, &Vec<String>> =
        modules.iter().map(|(m, f)| (f, m)).collect();
    let related = |a: &PathBuf, b: &PathBuf| {
        let (ma, mb) = (module_of_file[a], module_of_file[b]);
        ma.starts_with(mb) || mb.starts_with(ma)
    };
    edges
        .iter()
        .filter(|(a, b)| a < b && edges.contains(&(b.clone(), a.clone())) && !related(a, b))
        .cloned()
        .collect()
}

/// Every crate root of the workspace: the libraries and each binary's own tree.
fn crate_roots() -> Vec<CrateRoot> {
    let ws = workspace();
    let mut roots = Vec::new();
    for krate in ["interfaces", "fsw", "plant"] {
        let src = ws.join(krate).join("src");
        if src.join("lib.rs").is_file() {
            roots.push(CrateRoot {
                dir: src.clone(),
                root_file: src.join("lib.rs"),
            });
        }
        if let Ok(bins) = std::fs::read_dir(src.join("bin")) {
            for b in bins.flatten() {
                let p = b.path();
                if p.join("main.rs").is_file() {
                    roots.push(CrateRoot {
                        dir: p.clone(),
                        root_file: p.join("main.rs"),
                    });
                }
            }
        }
        if src.join("main.rs").is_file() {
            roots.push(CrateRoot {
                dir: src.clone(),
                root_file: src.join("main.rs"),
            });
        }
    }
    roots
}

#[test]
fn no_two_files_of_a_crate_use_each_other() {
    let mut cycles = Vec::new();
    for krate in crate_roots() {
        let mut files = Vec::new();
        rust_files(&krate.dir, &mut files);
        // A library's tree leaves out its binaries' trees (their own crates); a `src/main.rs`
        // beside a `lib.rs` is a binary of one file that reaches the library by its name.
        let bin_dir = krate.dir.join("bin");
        let is_bin = krate.root_file.ends_with("main.rs");
        if is_bin && krate.dir.join("lib.rs").is_file() {
            files.retain(|f| f == &krate.root_file);
        }
        files.retain(|f| is_bin || !f.starts_with(&bin_dir));
        cycles.extend(two_file_cycles(&krate, &files));
    }
    let ws = workspace();
    let listed: Vec<String> = cycles
        .iter()
        .map(|(a, b)| {
            format!(
                "{} <-> {}",
                a.strip_prefix(&ws).unwrap_or(a).display(),
                b.strip_prefix(&ws).unwrap_or(b).display()
            )
        })
        .collect();
    assert!(
        listed.is_empty(),
        "two-file import cycles:\n{}",
        listed.join("\n")
    );
}

#[test]
fn no_file_of_the_plant_is_over_800_lines() {
    let ws = workspace();
    let mut files = Vec::new();
    rust_files(&ws.join("plant/src"), &mut files);
    assert!(files.len() > 20, "plant/src has {} files", files.len());
    let long: Vec<String> = files
        .iter()
        .map(|f| {
            (
                f,
                std::fs::read_to_string(f)
                    .expect("source readable")
                    .lines()
                    .count(),
            )
        })
        .filter(|(_, n)| *n > MAX_PLANT_FILE_LINES)
        .map(|(f, n)| format!("{}: {n} lines", f.strip_prefix(&ws).unwrap_or(f).display()))
        .collect();
    assert!(
        long.is_empty(),
        "files over {MAX_PLANT_FILE_LINES} lines:\n{}",
        long.join("\n")
    );
}

/// Each function of `code` with its name and length in lines (from the `fn` line to the line
/// of its closing brace), found by brace matching on the comment- and string-free text.
fn function_lengths(code: &str) -> Vec<(String, usize, usize)> {
    let b = code.as_bytes();
    let line_of = |at: usize| code[..at].bytes().filter(|&c| c == b'\n').count() + 1;
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(k) = code[from..].find("fn ") {
        let at = from + k;
        from = at + 3;
        if at > 0 && (b[at - 1].is_ascii_alphanumeric() || b[at - 1] == b'_') {
            continue;
        }
        let name_end = code[at + 3..]
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .map_or(code.len(), |e| at + 3 + e);
        let name = code[at + 3..name_end].to_string();
        if name.is_empty() {
            continue; // `fn(` in a type
        }
        // The body opens at the first `{` before any `;` (a declaration without a body).
        let Some(open) = code[name_end..]
            .find(['{', ';'])
            .map(|e| name_end + e)
            .filter(|&o| b[o] == b'{')
        else {
            continue;
        };
        let mut depth = 0usize;
        let mut close = None;
        for (j, &c) in b.iter().enumerate().skip(open) {
            match c {
                b'{' => depth += 1,
                b'}' => {
                    depth -= 1;
                    if depth == 0 {
                        close = Some(j);
                        break;
                    }
                }
                _ => {}
            }
        }
        if let Some(close) = close {
            let first = line_of(at);
            out.push((name, first, line_of(close) - first + 1));
        }
    }
    out
}

#[test]
fn no_function_of_the_bench_or_the_executive_is_over_120_lines() {
    let ws = workspace();
    let mut files = Vec::new();
    rust_files(&ws.join("plant/src/bench"), &mut files);
    files.push(ws.join("fsw/src/executive.rs"));
    let mut long = Vec::new();
    let mut seen = 0;
    for f in &files {
        let code = code_only(&std::fs::read_to_string(f).expect("source readable"));
        for (name, line, n) in function_lengths(&code) {
            seen += 1;
            if n > MAX_FUNCTION_LINES {
                let shown = f.strip_prefix(&ws).unwrap_or(f).display().to_string();
                long.push(format!("{shown}:{line} fn {name}: {n} lines"));
            }
        }
    }
    assert!(seen > 50, "only {seen} functions found: the scan is broken");
    assert!(
        long.is_empty(),
        "functions over {MAX_FUNCTION_LINES} lines:\n{}",
        long.join("\n")
    );
}

#[test]
fn the_checks_see_what_they_claim() {
    // A cycle between two sibling files, one through a grouped `use`, one through an
    // expression path; a parent and its child are not a cycle.
    let dir = std::env::temp_dir().join(format!("architecture-probe-{}", std::process::id()));
    let src = dir.join("src");
    std::fs::create_dir_all(src.join("a")).expect("probe dir");
    let write = |p: &str, s: &str| std::fs::write(src.join(p), s).expect("probe file");
    write("lib.rs", "pub mod a;\n");
    write("a/mod.rs", "pub mod b;\npub mod c;\npub use b::B;\n");
    write("a/b.rs", "use super::{c::C, B as _};\npub struct B;\n");
    write(
        "a/c.rs",
        "// crate::a::b is named in a comment only\npub struct C;\nfn f() { let _ = \"super::b\"; let _ = crate::a::b::B; }\n",
    );
    let krate = CrateRoot {
        dir: src.clone(),
        root_file: src.join("lib.rs"),
    };
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let cycles = two_file_cycles(&krate, &files);
    assert_eq!(cycles, vec![(src.join("a/b.rs"), src.join("a/c.rs"))]);
    // Without the expression path, no cycle (the comment, the string and the unit tests do not
    // count).
    write(
        "a/c.rs",
        "// crate::a::b\npub struct C;\nfn f() { let _ = \"super::b\"; }\n#[cfg(test)]\npub(crate) mod tests {\n    use crate::a::b::B;\n}\n",
    );
    assert!(two_file_cycles(&krate, &files).is_empty());
    std::fs::remove_dir_all(&dir).ok();

    let lengths = function_lengths(&code_only(
        "fn short() {\n    let s = \"}\";\n}\nfn long() {\n    if x { y } else { z }\n\n}\n",
    ));
    assert_eq!(
        lengths,
        vec![("short".to_string(), 1, 3), ("long".to_string(), 4, 4)]
    );
}
