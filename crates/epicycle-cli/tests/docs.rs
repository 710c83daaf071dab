//! The repository documents itself: README.md and the pages under docs/.
//!
//! Every relative link resolves to a file of the repository (and a `#anchor` to a heading
//! of that file); no page points outside the repository; every page under docs/ is linked
//! from README.md or docs/README.md; the README's set-up commands are the ones CI runs.

use std::collections::BTreeSet;
use std::path::{Component, Path, PathBuf};

/// The repository's root (this crate is `crates/epicycle-cli`).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// README.md and every `docs/*.md`, as paths relative to the root, README.md first.
fn pages() -> Vec<PathBuf> {
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .expect("docs/ exists")
        .map(|e| e.expect("docs/ entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .map(|p| Path::new("docs").join(p.file_name().expect("a file name")))
        .collect();
    docs.sort();
    assert!(!docs.is_empty(), "docs/ has no pages");
    let mut all = vec![PathBuf::from("README.md")];
    all.extend(docs);
    all
}

fn read(page: &Path) -> String {
    std::fs::read_to_string(root().join(page)).unwrap_or_else(|e| panic!("{}: {e}", page.display()))
}

/// The lines of a page outside fenced code blocks, with their 1-based numbers.
fn prose_lines(text: &str) -> Vec<(usize, &str)> {
    let mut fenced = false;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if !fenced {
            out.push((i + 1, line));
        }
    }
    out
}

/// The prose lines of a page with their inline code spans (`...`) blanked out. A code span
/// may run on to the next line of its paragraph; a blank line ends it.
fn outside_code(text: &str) -> Vec<(usize, String)> {
    let mut in_code = false;
    let mut out = Vec::new();
    for (n, line) in prose_lines(text) {
        if line.trim().is_empty() {
            in_code = false;
        }
        let mut kept = String::new();
        for c in line.chars() {
            if c == '`' {
                in_code = !in_code;
                kept.push(' ');
            } else if !in_code {
                kept.push(c);
            }
        }
        out.push((n, kept));
    }
    out
}

/// The targets of the inline links `[text](target)` of a page, with their line numbers.
fn links(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (n, line) in outside_code(text) {
        let mut rest = line.as_str();
        while let Some(at) = rest.find("](") {
            let after = &rest[at + 2..];
            let Some(end) = after.find(')') else { break };
            out.push((n, after[..end].trim().to_string()));
            rest = &after[end + 1..];
        }
    }
    out
}

/// GitHub's anchor of a heading: lower case, punctuation dropped, spaces as hyphens.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The anchors of a page's headings (a repeated heading gets `-1`, `-2`, ... as on GitHub).
fn anchors(text: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    for (_, line) in prose_lines(text) {
        let hashes = line.chars().take_while(|c| *c == '#').count();
        if (1..=6).contains(&hashes) && line[hashes..].starts_with(' ') {
            let base = slug(&line[hashes..]);
            let mut anchor = base.clone();
            let mut k = 0;
            while seen.contains(&anchor) {
                k += 1;
                anchor = format!("{base}-{k}");
            }
            seen.insert(anchor);
        }
    }
    seen
}

/// `a/b/../c` as `a/c`, without touching the file system.
fn normalise(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                assert!(out.pop(), "{} leaves the repository", path.display());
            }
            c => out.push(c),
        }
    }
    out
}

fn is_external(target: &str) -> bool {
    ["http://", "https://", "mailto:"]
        .iter()
        .any(|s| target.starts_with(s))
}

/// Where a relative link of `page` leads (relative to the root), and its anchor.
fn resolve(page: &Path, target: &str) -> (PathBuf, Option<String>) {
    let (file, anchor) = match target.split_once('#') {
        Some((f, a)) => (f, Some(a.to_string())),
        None => (target, None),
    };
    let path = if file.is_empty() {
        page.to_path_buf()
    } else {
        normalise(&page.parent().expect("a folder").join(file))
    };
    (path, anchor)
}

#[test]
fn every_relative_link_resolves() {
    let mut broken = Vec::new();
    let mut count = 0;
    for page in pages() {
        let text = read(&page);
        for (n, target) in links(&text) {
            if is_external(&target) {
                continue;
            }
            count += 1;
            let (path, anchor) = resolve(&page, &target);
            let full = root().join(&path);
            if !full.exists() {
                broken.push(format!("{}:{n}: {target}: no such file", page.display()));
                continue;
            }
            if let Some(anchor) = anchor {
                let heads = if full.is_file() {
                    anchors(&std::fs::read_to_string(&full).unwrap_or_default())
                } else {
                    BTreeSet::new()
                };
                if !heads.contains(&anchor) {
                    broken.push(format!(
                        "{}:{n}: {target}: no heading with anchor #{anchor} in {}",
                        page.display(),
                        path.display()
                    ));
                }
            }
        }
    }
    assert!(
        count > 0,
        "no relative links found: the link reader is broken"
    );
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn no_page_points_outside_the_repository() {
    let mut found = Vec::new();
    for page in pages() {
        let text = read(&page);
        for (i, line) in text.lines().enumerate() {
            for bad in ["../shared", "METHOD.md", "paper.md"] {
                if line.contains(bad) {
                    found.push(format!("{}:{}: mentions {bad}", page.display(), i + 1));
                }
            }
        }
        for (n, target) in links(&text) {
            if !is_external(&target) && target.starts_with('/') {
                found.push(format!("{}:{n}: absolute path {target}", page.display()));
            }
        }
    }
    assert!(found.is_empty(), "{}", found.join("\n"));
}

#[test]
fn every_docs_page_is_linked_from_an_index() {
    let mut linked = BTreeSet::new();
    for index in [Path::new("README.md"), Path::new("docs/README.md")] {
        for (_, target) in links(&read(index)) {
            if !is_external(&target) {
                linked.insert(resolve(index, &target).0);
            }
        }
    }
    let orphans: Vec<String> = pages()
        .into_iter()
        .filter(|p| p.starts_with("docs") && !linked.contains(p))
        .map(|p| p.display().to_string())
        .collect();
    assert!(
        orphans.is_empty(),
        "not linked from README.md or docs/README.md: {}",
        orphans.join(", ")
    );
}

#[test]
fn pages_are_plain_markdown() {
    // Tables and code blocks; the only HTML is the marker of a passage to re-measure.
    const MARKER: &str = "<!-- timings re-measured on merge -->";
    let mut found = Vec::new();
    for page in pages() {
        let text = read(&page);
        for (n, prose) in outside_code(&text) {
            if prose.trim() == MARKER {
                continue;
            }
            let mut chars = prose.chars().peekable();
            while let Some(c) = chars.next() {
                if c == '<'
                    && chars
                        .peek()
                        .is_some_and(|d| d.is_alphabetic() || "/!".contains(*d))
                {
                    found.push(format!("{}:{n}: {prose}", page.display()));
                    break;
                }
            }
        }
    }
    assert!(found.is_empty(), "HTML in the pages:\n{}", found.join("\n"));
}

#[test]
fn the_readme_gives_the_commands_ci_runs() {
    let readme = read(Path::new("README.md"));
    let setup = readme
        .split("```sh\n")
        .nth(1)
        .and_then(|s| s.split("```").next())
        .expect("README.md has a sh block with the set-up commands");
    let main_job = "cargo run --release -- report       # the main job: the HTML report of the built-in example (report/report.html)";
    let tests = "cargo test --workspace              # every test";
    assert_eq!(
        setup,
        format!("{main_job}\n{tests}\n"),
        "README.md set-up block"
    );
    // CI runs exactly the README's test command, as its own last line.
    let ci = read(Path::new(".ci/run"));
    let command = tests.split('#').next().expect("a command").trim();
    assert_eq!(ci.trim_end().lines().last(), Some(command), ".ci/run");
}

#[test]
fn the_link_reader_reads_links_and_headings() {
    let text = "# A title\n\nSee [x](docs/a.md#b-c) and `[not](a link)`, `a code\nspan [on](two) lines` [y](z.md).\n```\n[no](t)\n```\n## B, c!\n## B, c!\n";
    let found: Vec<String> = links(text).into_iter().map(|(_, t)| t).collect();
    assert_eq!(found, ["docs/a.md#b-c", "z.md"]);
    let heads: Vec<String> = anchors(text).into_iter().collect();
    assert_eq!(heads, ["a-title", "b-c", "b-c-1"]);
    assert_eq!(
        resolve(Path::new("docs/x.md"), "../README.md#set-up"),
        (PathBuf::from("README.md"), Some("set-up".to_string()))
    );
}
