//! Documentation generated from a table: the markdown tables of the READMEs
//! (`--print-params`) and a commented parameter file (`--print-params-yaml`).
use crate::spec::{Kind, Spec};

fn allowed(p: &Spec) -> String {
    let mut a = p.check.to_string();
    if matches!(p.kind, Kind::DoubleArray | Kind::StrArray) {
        a = format!("each {a}");
        if let Some(l) = p.len.describe(None) {
            a = format!("{a}; {l}");
        }
    }
    a
}

/// The table as markdown: parameter, type, default, allowed, unit, runtime, description.
pub fn markdown(table: &[Spec]) -> String {
    let mut s = String::from("| parameter | type | default | allowed | unit | runtime | description |\n|---|---|---|---|---|---|---|\n");
    for p in table {
        s.push_str(&format!(
            "| `{}` | {} | `{}` | {} | {} | {} | {} |\n",
            p.name,
            p.kind.ros_name(),
            p.default,
            allowed(p).replace('|', "\\|"),
            p.unit,
            if p.live { "yes" } else { "no" },
            p.doc.replace('|', "\\|")
        ));
    }
    s
}

/// The table as a ROS 2 parameter file with every default, one comment line each.
pub fn yaml_file(node: &str, table: &[Spec]) -> String {
    let mut s = format!("{node}:\n  ros__parameters:\n");
    for p in table {
        let unit = if p.unit.is_empty() { String::new() } else { format!(", {}", p.unit) };
        s.push_str(&format!("    # {} ({}, {}{unit})\n    {}: {}\n", p.doc, p.kind.ros_name(), allowed(p), p.name, p.default));
    }
    s
}
