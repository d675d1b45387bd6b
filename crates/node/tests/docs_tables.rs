//! The README's parameter tables are generated from the one declaration of each
//! parameter (`control::TABLE`, `node::sim_node::SIM_PARAMS`): this test fails when
//! crates/node/README.md holds anything else between its `<!-- params:NODE -->`
//! markers. `HYBRID_SMC_UPDATE_DOCS=1 cargo test -p node --test docs_tables` rewrites
//! them.
const README: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/README.md");

fn section(text: &str, node: &str) -> Option<(usize, usize)> {
    let open = format!("<!-- params:{node} -->\n");
    let a = text.find(&open)? + open.len();
    let b = a + text[a..].find("<!-- /params -->")?;
    Some((a, b))
}

#[test]
fn readme_parameter_tables_are_the_declarations() {
    let mut text = std::fs::read_to_string(README).expect("crates/node/README.md");
    let update = std::env::var("HYBRID_SMC_UPDATE_DOCS").is_ok();
    for (node, table) in [(control::NODE_NAME, control::TABLE), (node::sim_node::NODE_NAME, node::sim_node::SIM_PARAMS)] {
        let (a, b) = section(&text, node).unwrap_or_else(|| panic!("no <!-- params:{node} --> … <!-- /params --> in {README}"));
        let want = params::markdown(table);
        if update {
            text.replace_range(a..b, &want);
        } else {
            assert_eq!(&text[a..b], want, "the {node} table in {README} is stale: HYBRID_SMC_UPDATE_DOCS=1 cargo test -p node --test docs_tables");
        }
    }
    if update {
        std::fs::write(README, text).unwrap();
    }
}
