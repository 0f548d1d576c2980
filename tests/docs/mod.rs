//! The SDK book and the README are kept true: the component reference is the generated one, every
//! model in them builds and runs, every page of the summary exists, the Theory part is built, and
//! every `book: theory/<page>.md#<anchor>` citation in the sources names a page and heading, and
//! the structure reference names every key of every `[structure]` table.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("workspace root")
        .to_path_buf()
}

/// Every file under `dir` (recursively) whose name ends with one of `extensions`, sorted;
/// `target/` and hidden folders are skipped.
fn files_under(dir: &Path, extensions: &[&str]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display())) {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if path.is_dir() {
                if name != "target" && name != "book" && !name.starts_with('.') {
                    stack.push(path);
                }
            } else if extensions
                .iter()
                .any(|x| path.extension().is_some_and(|e| e == *x))
            {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

/// The pages of the SDK book, `sdk-docs/src/**/*.md`.
fn book_pages() -> Vec<PathBuf> {
    files_under(&root().join("sdk-docs/src"), &["md"])
}

/// The pages of the book's Theory part.
const THEORY_PAGES: &[&str] = &[
    "index",
    "tlm",
    "orifices-and-valves",
    "sealing-gaps",
    "fe",
    "contact",
    "oil-film",
    "wear",
    "gap-fitting",
    "hammer-analysis",
    "ref200",
    "verification",
];

/// The heading anchor mdBook gives a heading's text: lowercase alphanumerics, `_` and `-` kept,
/// whitespace to `-`, everything else dropped (inline-code backticks included).
fn anchor_of(heading: &str) -> String {
    heading
        .chars()
        .filter_map(|c| {
            if c.is_alphanumeric() || c == '_' || c == '-' {
                Some(c.to_lowercase().next().unwrap_or(c))
            } else if c.is_whitespace() {
                Some('-')
            } else {
                None
            }
        })
        .collect()
}

/// The anchors of a Markdown page's headings (outside code fences), in order.
fn heading_anchors(text: &str) -> Vec<String> {
    let mut anchors = Vec::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced || !line.starts_with('#') {
            continue;
        }
        let title = line.trim_start_matches('#');
        if title.starts_with(' ') {
            anchors.push(anchor_of(title.trim()));
        }
    }
    anchors
}

/// Where a citation or link points: a book page (relative to `sdk-docs/src`) and an anchor.
#[derive(Debug)]
struct Target {
    /// The file and line that cites it.
    from: String,
    page: String,
    anchor: Option<String>,
}

/// Every `book: theory/<page>.md[#anchor]` citation in the repository's sources (`.rs` and
/// `.toml` files and the top-level Markdown files), the syntax `ARCHITECTURE.md` defines.
fn book_citations() -> Vec<Target> {
    let mut files = Vec::new();
    for dir in ["core", "components", "cli", "plugins", "tests", "models"] {
        files.extend(files_under(&root().join(dir), &["rs", "toml"]));
    }
    files.extend(
        files_under(&root(), &["toml"])
            .into_iter()
            .filter(|p| p.parent() == Some(&root())),
    );
    files.push(root().join("ARCHITECTURE.md"));
    files.push(root().join("README.md"));
    let mut out = Vec::new();
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap_or_default();
        for (n, line) in text.lines().enumerate() {
            for part in line.split("book: ").skip(1) {
                let cited: String = part
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || "/._-#".contains(*c))
                    .collect();
                let cited = cited.trim_end_matches('.');
                // `theory/<page>.md`, a placeholder in a description of the syntax, is no citation.
                if !cited.starts_with("theory/") || cited == "theory/" {
                    continue;
                }
                let (page, anchor) = match cited.split_once('#') {
                    Some((p, a)) => (p.to_string(), Some(a.to_string())),
                    None => (cited.to_string(), None),
                };
                out.push(Target {
                    from: format!("{}:{}", file.strip_prefix(root()).unwrap().display(), n + 1),
                    page,
                    anchor,
                });
            }
        }
    }
    out
}

/// Every relative Markdown link with an anchor in the book, `[text](page.md#anchor)`.
fn book_anchor_links() -> Vec<Target> {
    let src = root().join("sdk-docs/src");
    let mut out = Vec::new();
    for page in book_pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        let here = page
            .parent()
            .unwrap()
            .strip_prefix(&src)
            .unwrap()
            .to_path_buf();
        for (n, line) in text.lines().enumerate() {
            for part in line.split("](").skip(1) {
                let link = part.split(')').next().unwrap();
                let Some((file, anchor)) = link.split_once('#') else {
                    continue;
                };
                if link.contains("://") {
                    continue;
                }
                let target = if file.is_empty() {
                    page.strip_prefix(&src).unwrap().to_path_buf()
                } else {
                    let mut t = here.clone();
                    for c in Path::new(file).components() {
                        match c {
                            std::path::Component::ParentDir => {
                                t.pop();
                            }
                            c => t.push(c),
                        }
                    }
                    t
                };
                out.push(Target {
                    from: format!("{}:{}", page.strip_prefix(root()).unwrap().display(), n + 1),
                    page: target.to_string_lossy().replace('\\', "/"),
                    anchor: Some(anchor.to_string()),
                });
            }
        }
    }
    out
}

/// Checks that each target names an existing book page and one of its headings.
fn check_targets(targets: &[Target]) {
    let src = root().join("sdk-docs/src");
    for t in targets {
        let path = src.join(&t.page);
        let text = std::fs::read_to_string(&path)
            .unwrap_or_else(|_| panic!("{}: cites a missing book page {}", t.from, t.page));
        if let Some(a) = &t.anchor {
            let anchors = heading_anchors(&text);
            assert!(
                anchors.contains(a),
                "{}: {}#{a} is not a heading of that page; its headings: {}",
                t.from,
                t.page,
                anchors.join(", ")
            );
        }
    }
}

/// The fenced ```toml blocks of a Markdown text.
fn toml_blocks(text: &str) -> Vec<String> {
    let mut blocks = Vec::new();
    let mut current: Option<String> = None;
    for line in text.lines() {
        match (&mut current, line.trim_start()) {
            (None, l) if l.starts_with("```toml") => current = Some(String::new()),
            (Some(b), l) if l.starts_with("```") => {
                blocks.push(std::mem::take(b));
                current = None;
            }
            (Some(b), _) => {
                b.push_str(line);
                b.push('\n');
            }
            _ => {}
        }
    }
    blocks
}

#[test]
fn component_reference_is_the_generated_one() {
    let generated = percussim_core::reference::component_reference_markdown(
        &percussim_fmu::import::component::builtin_registry_with_import(),
    );
    let path = root().join("sdk-docs/src/components.md");
    let written = std::fs::read_to_string(&path).expect("components.md");
    assert!(
        written == generated,
        "sdk-docs/src/components.md is stale: regenerate it with\n  cargo run -p percussim -- components --format markdown > sdk-docs/src/components.md"
    );
}

#[test]
fn every_model_in_the_book_and_readme_builds_and_runs() {
    let mut sources = book_pages();
    sources.push(root().join("README.md"));
    let mut count = 0;
    for page in sources {
        let text = std::fs::read_to_string(&page).unwrap();
        // Models loading plugins (the tutorials' `model.toml`) are run by the scaffold test,
        // the coupled models of `models/` the book shows by their own tests (`tests/cosim/`).
        for block in toml_blocks(&text).into_iter().filter(|b| {
            b.contains("[simulation]") && !b.contains("[plugins]") && !b.contains("[structure]")
        }) {
            let name = page.file_name().unwrap().to_string_lossy().into_owned();
            let registry = percussim_components::builtin_registry();
            let model = percussim_core::model::Model::parse(block, name.clone())
                .unwrap_or_else(|e| panic!("{e}"));
            let mut built = model.build(&registry).unwrap_or_else(|e| panic!("{e}"));
            built
                .simulation
                .run_until(built.stop_time_s, &mut |_| {})
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            count += 1;
        }
    }
    assert!(count >= 3, "found {count} models in the docs");
}

#[test]
fn every_summary_entry_exists() {
    let summary = std::fs::read_to_string(root().join("sdk-docs/src/SUMMARY.md")).unwrap();
    let mut n = 0;
    for part in summary.split("](").skip(1) {
        let target = part.split(')').next().unwrap();
        assert!(
            root().join("sdk-docs/src").join(target).exists(),
            "SUMMARY.md links a missing page: {target}"
        );
        n += 1;
    }
    assert!(n >= 5);
}

/// The book reads whole as Markdown: no page pulls its code in with `{{#include}}` (the plugin
/// tutorials show the scaffold's files verbatim, which `cli/tests/scaffold.rs` checks; a block
/// after `<!-- file: PATH -->` is the repository's file PATH, which
/// [`every_file_block_of_the_book_is_its_file`] checks).
#[test]
fn the_book_has_no_includes_so_its_markdown_reads_whole() {
    for page in book_pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        assert!(
            !text.contains(&format!("{{{{#{}", "include")),
            "{} includes a file: put the code in the page",
            page.display()
        );
    }
    let tutorial =
        std::fs::read_to_string(root().join("sdk-docs/src/tutorial-wear-law.md")).unwrap();
    assert!(tutorial.contains("impl WearLaw for CoatedArchard"));
    assert!(tutorial.contains("fn history_variables(&self)"));
}

/// Every fenced block after a `<!-- file: PATH -->` marker is the file PATH (relative to the
/// repository) word for word.
#[test]
fn every_file_block_of_the_book_is_its_file() {
    let mut n = 0;
    for page in book_pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        let mut lines = text.lines();
        while let Some(line) = lines.next() {
            let Some(file) = line
                .strip_prefix("<!-- file: ")
                .and_then(|l| l.strip_suffix(" -->"))
            else {
                continue;
            };
            let fence = lines.next().unwrap_or_default();
            assert!(fence.starts_with("```"), "{}: {line}", page.display());
            let mut block = String::new();
            for l in lines.by_ref() {
                if l == "```" {
                    break;
                }
                block.push_str(l);
                block.push('\n');
            }
            let expected = std::fs::read_to_string(root().join(file))
                .unwrap_or_else(|e| panic!("{}: {file}: {e}", page.display()));
            assert!(
                block == expected,
                "{}: the block of {file} differs from the file",
                page.display()
            );
            n += 1;
        }
    }
    assert!(n >= 2, "found {n} file blocks");
}

#[test]
fn the_theory_part_is_in_the_summary() {
    let summary = std::fs::read_to_string(root().join("sdk-docs/src/SUMMARY.md")).unwrap();
    assert!(
        summary.contains("\n# Theory\n"),
        "SUMMARY.md has a Theory part"
    );
    for page in THEORY_PAGES {
        assert!(
            summary.contains(&format!("](theory/{page}.md)")),
            "SUMMARY.md links theory/{page}.md"
        );
    }
}

/// Every `book: theory/...` citation in the sources names an existing page and heading.
#[test]
fn every_book_citation_points_to_a_theory_page_and_heading() {
    let citations = book_citations();
    check_targets(&citations);
    assert!(
        citations.len() >= 5,
        "found only {} book citations",
        citations.len()
    );
}

/// Every `[text](page.md#anchor)` link of the book names an existing page and heading.
#[test]
fn every_anchor_link_of_the_book_exists() {
    let links = book_anchor_links();
    check_targets(&links);
    assert!(links.len() >= 10, "found only {} anchor links", links.len());
}

#[test]
fn heading_anchors_follow_mdbook() {
    assert_eq!(
        anchor_of("Eq. 23–24 normalisation"),
        "eq-2324-normalisation"
    );
    assert_eq!(anchor_of("The `[structure]` table"), "the-structure-table");
    assert_eq!(
        heading_anchors("# Title\n```text\n# not a heading\n```\n## Sign convention\n#x"),
        vec!["title".to_string(), "sign-convention".to_string()]
    );
}

/// The SDK book builds with mdBook (its library, in process: no `mdbook` program needed), the
/// plugin sources are in the pages and every cited heading is an anchor of its built page.
#[test]
fn the_book_builds_with_mdbook() {
    let out = std::env::temp_dir().join(format!("percussim_book_{}", std::process::id()));
    let mut book = mdbook_driver::MDBook::load(root().join("sdk-docs"))
        .unwrap_or_else(|e| panic!("mdBook could not load sdk-docs: {e:#}"));
    book.config.build.build_dir = out.clone();
    book.build()
        .unwrap_or_else(|e| panic!("mdBook could not build sdk-docs: {e:#}"));
    let page = std::fs::read_to_string(out.join("tutorial-wear-law.html")).unwrap();
    assert!(
        page.contains("CoatedArchard"),
        "the wear-law chapter shows the law's source"
    );
    assert!(out.join("components.html").is_file());
    // The Theory part is built, and every cited heading is an anchor of its built page.
    for page in THEORY_PAGES {
        assert!(
            out.join(format!("theory/{page}.html")).is_file(),
            "theory/{page}.html is built"
        );
    }
    let mut targets = book_citations();
    targets.extend(book_anchor_links());
    for t in targets {
        let html_path = out.join(t.page.replace(".md", ".html"));
        let html = std::fs::read_to_string(&html_path)
            .unwrap_or_else(|_| panic!("{}: {} is not built", t.from, html_path.display()));
        if let Some(a) = &t.anchor {
            assert!(
                html.contains(&format!("id=\"{a}\"")),
                "{}: the built {} has no anchor {a}",
                t.from,
                t.page
            );
        }
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// The TOML names a serde-derived type of `source` accepts: for each `struct` or `enum` with
/// `deny_unknown_fields` (the model-file tables), its fields (after `rename = "…"`) and, for an
/// internally tagged enum, its variants' tags (after `rename_all`). Returns `(type, key)` pairs.
fn serde_keys(source: &str) -> Vec<(String, String)> {
    fn snake(camel: &str) -> String {
        let mut s = String::new();
        for (i, c) in camel.chars().enumerate() {
            if c.is_uppercase() && i > 0 {
                s.push('_');
            }
            s.extend(c.to_lowercase());
        }
        s
    }
    let quoted = |line: &str, key: &str| -> Option<String> {
        let at = line.find(&format!("{key} = \""))? + key.len() + 4;
        Some(line[at..].split('"').next()?.to_string())
    };
    let mut keys = Vec::new();
    let mut attributes: Vec<&str> = Vec::new();
    let mut current: Option<(String, Option<String>)> = None; // (type, the enum's rename_all)
    for line in source.lines() {
        let trimmed = line.trim();
        if trimmed.starts_with("#[") {
            attributes.push(trimmed);
            continue;
        }
        if trimmed.starts_with("///") || trimmed.is_empty() {
            continue;
        }
        let serde_attrs = attributes.join(" ");
        attributes.clear();
        if line.starts_with('}') {
            current = None;
            continue;
        }
        if let Some(rest) = line
            .strip_prefix("pub struct ")
            .or_else(|| line.strip_prefix("pub enum "))
        {
            let name = rest.split([' ', '{', '<']).next().unwrap_or("").to_string();
            current = serde_attrs.contains("deny_unknown_fields").then(|| {
                let rename_all = serde_attrs
                    .contains("tag = ")
                    .then(|| quoted(&serde_attrs, "rename_all"))
                    .flatten();
                (name, rename_all)
            });
            continue;
        }
        let Some((ty, rename_all)) = &current else {
            continue;
        };
        let field = trimmed.strip_prefix("pub ").unwrap_or(trimmed);
        if let Some((name, _)) = field.split_once(": ") {
            if !name.is_empty()
                && name
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
            {
                let key = quoted(&serde_attrs, "rename").unwrap_or_else(|| name.to_string());
                keys.push((ty.clone(), key));
            }
        } else if let Some(rename_all) = rename_all {
            // A variant of an internally tagged enum: `Name {`, `Name,` or `Name(..)`.
            let variant = field.split([' ', '{', ',', '(']).next().unwrap_or("");
            if variant
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_uppercase())
            {
                let tag =
                    quoted(&serde_attrs, "rename").unwrap_or_else(|| match rename_all.as_str() {
                        "lowercase" => variant.to_lowercase(),
                        _ => snake(variant),
                    });
                keys.push((ty.clone(), tag));
            }
        }
    }
    keys
}

#[test]
fn the_structure_reference_names_every_key_of_every_table() {
    let source = std::fs::read_to_string(root().join("core/src/structure/input.rs")).unwrap();
    let book = std::fs::read_to_string(root().join("sdk-docs/src/structure.md")).unwrap();
    let keys = serde_keys(&source);
    // The reader sees the tables it documents: a broken reader would find none.
    for expected in [
        ("StructureSection", "end_time_s"),
        ("SetToml", "box"),
        ("MeshToml", "shaft"),
        ("LoadToml", "node_force"),
        ("HistoryToml", "point_m"),
        ("TieToml", "tolerance_m"),
    ] {
        assert!(
            keys.iter().any(|(t, k)| t == expected.0 && k == expected.1),
            "the key reader missed {expected:?}; it read {keys:?}"
        );
    }
    // The words of the page's code: inline `code` spans and fenced blocks (every odd piece
    // between backticks; a fence's three backticks leave its text in an odd piece as well).
    let code_words: std::collections::HashSet<&str> = book
        .split('`')
        .skip(1)
        .step_by(2)
        .flat_map(|code| code.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')))
        .collect();
    let missing: Vec<_> = keys
        .iter()
        .filter(|(_, k)| !code_words.contains(k.as_str()))
        .collect();
    assert!(
        missing.is_empty(),
        "sdk-docs/src/structure.md does not name these model-file keys (type, key): {missing:?}"
    );
}
