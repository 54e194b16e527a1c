//! README's parameter tables are made from the declarations (name, default, allowed values,
//! meaning), so the document cannot drift from the parser. `UPDATE_README=1 cargo test --test
//! pipeline readme` rewrites them from the declarations.

use graspd::params::{PARAMETERS, Spec, markdown_table};
use graspd::scene::depth::{DEPTH_PARAMETERS, RGBD_PARAMETERS};
use graspd::stereo::STEREO_PARAMETERS;

const HEADER: &str = "| parameter | default | allowed | meaning |";

fn readme_path() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")
}

/// The byte ranges of README's parameter tables: the header line to the last `|` line.
fn tables(readme: &str) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = None;
    let mut offset = 0;
    for line in readme.split_inclusive('\n') {
        if let Some(s) = start
            && !line.starts_with('|')
        {
            out.push(s..offset);
            start = None;
        }
        if start.is_none() && line.trim_end() == HEADER {
            start = Some(offset);
        }
        offset += line.len();
    }
    out.extend(start.map(|s| s..readme.len()));
    out
}

/// README's table whose first row names `first`.
fn table_range(readme: &str, first: &str) -> Option<std::ops::Range<usize>> {
    let row = format!("| `{first}` |");
    tables(readme).into_iter().find(|r| {
        readme[r.clone()]
            .lines()
            .nth(2)
            .is_some_and(|line| line.starts_with(&row))
    })
}

#[test]
fn readme_parameter_tables_are_the_declarations() {
    let tables: [(&str, &[Spec]); 4] = [
        ("planar", PARAMETERS),
        ("stereo", STEREO_PARAMETERS),
        ("depth", DEPTH_PARAMETERS),
        ("RGB-D", RGBD_PARAMETERS),
    ];
    let mut readme = std::fs::read_to_string(readme_path()).expect("README.md");
    let update = std::env::var_os("UPDATE_README").is_some();
    let mut differences = Vec::new();
    for (what, table) in tables {
        let declared = markdown_table(table);
        let range = table_range(&readme, table[0].name).unwrap_or_else(|| {
            panic!(
                "README.md has no {what} parameter table starting with `{}`",
                table[0].name
            )
        });
        let written = readme[range.clone()].to_string();
        if written == declared {
            continue;
        }
        if update {
            readme.replace_range(range, &declared);
            continue;
        }
        // Row by row, so the message says which parameter drifted.
        for row in declared.lines().filter(|r| !written.lines().any(|w| w == *r)) {
            differences.push(format!("{what}: declared but not in README: {row}"));
        }
        for row in written.lines().filter(|r| !declared.lines().any(|d| d == *r)) {
            differences.push(format!("{what}: in README but not declared: {row}"));
        }
        if differences.is_empty() {
            differences.push(format!("{what}: the rows are in another order than declared"));
        }
    }
    if update {
        std::fs::write(readme_path(), readme).expect("write README.md");
    }
    assert!(
        differences.is_empty(),
        "README.md's parameter tables differ from the declarations (UPDATE_README=1 cargo test \
         --test pipeline readme rewrites them):\n{}",
        differences.join("\n")
    );
}

#[test]
fn the_table_finder_finds_each_table_and_only_its_rows() {
    let text = format!(
        "intro\n\n{HEADER}\n|---|---|---|---|\n| `a` | 1 | x | y |\n\nmiddle\n\n{HEADER}\n|---|---|---|---|\n| `b` | 2 | x | y |\n| `c` | 3 | x | y |\n"
    );
    let a = table_range(&text, "a").expect("table a");
    assert!(text[a].ends_with("| `a` | 1 | x | y |\n"));
    let b = table_range(&text, "b").expect("table b");
    assert!(text[b.clone()].starts_with(HEADER) && text[b].ends_with("| `c` | 3 | x | y |\n"));
    assert!(
        table_range(&text, "c").is_none(),
        "a table is found by its first row"
    );
}
