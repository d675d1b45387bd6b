//! `.msg` / `.srv` text → individual type descriptions (fields only: the hash leaves
//! out constants and default values), as rosidl_adapter + rosidl_generator_type_description
//! see them.

use crate::{Error, Field, FieldType, Individual};

/// FieldType ids of type_description_interfaces/msg/FieldType.msg (basic types).
fn basic_id(t: &str) -> Option<u8> {
    Some(match t {
        "int8" => 2,
        "uint8" | "char" => 3, // ROS 2 .msg `char` is IDL uint8
        "int16" => 4,
        "uint16" => 5,
        "int32" => 6,
        "uint32" => 7,
        "int64" => 8,
        "uint64" => 9,
        "float32" => 10,
        "float64" => 11,
        "bool" => 15,
        "byte" => 16,
        "string" => 17,
        "wstring" => 18,
        _ => return None,
    })
}

const NESTED: u8 = 1;
const BOUNDED_STRING: u8 = 21;
const BOUNDED_WSTRING: u8 = 22;
const ARRAY: u8 = 48;
const BOUNDED_SEQUENCE: u8 = 96;
const UNBOUNDED_SEQUENCE: u8 = 144;

fn number(s: &str, what: &str, line: &str) -> Result<u64, Error> {
    s.trim().parse().map_err(|_| Error::Syntax(format!("bad {what} in `{line}`")))
}

/// One field type as written in a .msg (`float64[]`, `string<=256`, `Gid[16]`,
/// `builtin_interfaces/Time`, `Header`), in package `pkg`.
pub(crate) fn field_type(pkg: &str, t: &str, line: &str) -> Result<FieldType, Error> {
    let (base, array) = match t.find('[') {
        Some(i) if t.ends_with(']') => (&t[..i], Some(&t[i + 1..t.len() - 1])),
        Some(_) => return Err(Error::Syntax(format!("bad array type in `{line}`"))),
        None => (t, None),
    };
    let (mut id, string_capacity, nested) = if let Some(n) = base.strip_prefix("string<=") {
        (BOUNDED_STRING, number(n, "string bound", line)?, String::new())
    } else if let Some(n) = base.strip_prefix("wstring<=") {
        (BOUNDED_WSTRING, number(n, "wstring bound", line)?, String::new())
    } else if let Some(id) = basic_id(base) {
        (id, 0, String::new())
    } else {
        let full = match base {
            "time" => "builtin_interfaces/msg/Time".to_string(),
            "duration" => "builtin_interfaces/msg/Duration".to_string(),
            "Header" => "std_msgs/msg/Header".to_string(),
            _ => match base.split_once('/') {
                Some((p, name)) if !p.is_empty() && !name.is_empty() && !name.contains('/') => format!("{p}/msg/{name}"),
                Some(_) => return Err(Error::Syntax(format!("bad type `{base}` in `{line}`"))),
                None => format!("{pkg}/msg/{base}"),
            },
        };
        if !base.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '/') {
            return Err(Error::Syntax(format!("bad type `{base}` in `{line}`")));
        }
        (NESTED, 0, full)
    };
    let capacity = match array {
        None => 0,
        Some("") => {
            id += UNBOUNDED_SEQUENCE;
            0
        }
        Some(b) if b.starts_with("<=") => {
            id += BOUNDED_SEQUENCE;
            number(&b[2..], "sequence bound", line)?
        }
        Some(n) => {
            id += ARRAY;
            number(n, "array size", line)?
        }
    };
    Ok(FieldType { type_id: id, capacity, string_capacity, nested_type_name: nested })
}

/// The fields of one message body (constants and defaults dropped); an empty body
/// gets rosidl's `uint8 structure_needs_at_least_one_member`.
pub(crate) fn fields(pkg: &str, text: &str) -> Result<Vec<Field>, Error> {
    let mut out = Vec::new();
    for raw in text.lines() {
        let line = match raw.find('#') {
            Some(i) => &raw[..i],
            None => raw,
        }
        .trim();
        if line.is_empty() {
            continue;
        }
        let (ty, rest) = line.split_once(char::is_whitespace).ok_or_else(|| Error::Syntax(format!("no field name in `{raw}`")))?;
        let rest = rest.trim_start();
        if rest.contains('=') {
            continue; // a constant `NAME=VALUE` (rosidl_adapter's rule: any `=` after the type)
        }
        let name = rest.split_whitespace().next().unwrap_or_default();
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(Error::Syntax(format!("bad field name in `{raw}`")));
        }
        out.push(Field { name: name.to_string(), field_type: field_type(pkg, ty, raw)? });
    }
    if out.is_empty() {
        out.push(Field {
            name: "structure_needs_at_least_one_member".into(),
            field_type: FieldType { type_id: 3, capacity: 0, string_capacity: 0, nested_type_name: String::new() },
        });
    }
    Ok(out)
}

/// The individual descriptions of a `.msg` file `pkg/msg/name`.
pub(crate) fn parse_msg(pkg: &str, name: &str, text: &str) -> Result<Vec<Individual>, Error> {
    Ok(vec![Individual { type_name: format!("{pkg}/msg/{name}"), fields: fields(pkg, text)? }])
}

/// The individual descriptions of a `.srv` file `pkg/srv/name`: the service, its
/// request, response and event messages (rosidl_parser's Service).
pub(crate) fn parse_srv(pkg: &str, name: &str, text: &str) -> Result<Vec<Individual>, Error> {
    let lines: Vec<&str> = text.lines().collect();
    let seps: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].trim() == "---").collect();
    let [sep] = seps[..] else {
        return Err(Error::Syntax(format!("{pkg}/srv/{name}: a service has one `---` line")));
    };
    let (req, resp) = (lines[..sep].join("\n"), lines[sep + 1..].join("\n"));
    let base = format!("{pkg}/srv/{name}");
    let nested = |n: &str, id: u8, cap: u64| FieldType { type_id: id, capacity: cap, string_capacity: 0, nested_type_name: n.to_string() };
    let (rq, rs, ev) = (format!("{base}_Request"), format!("{base}_Response"), format!("{base}_Event"));
    Ok(vec![
        Individual {
            type_name: base.clone(),
            fields: vec![
                Field { name: "request_message".into(), field_type: nested(&rq, NESTED, 0) },
                Field { name: "response_message".into(), field_type: nested(&rs, NESTED, 0) },
                Field { name: "event_message".into(), field_type: nested(&ev, NESTED, 0) },
            ],
        },
        Individual { type_name: rq.clone(), fields: fields(pkg, &req)? },
        Individual { type_name: rs.clone(), fields: fields(pkg, &resp)? },
        Individual {
            type_name: ev,
            fields: vec![
                Field { name: "info".into(), field_type: nested("service_msgs/msg/ServiceEventInfo", NESTED, 0) },
                Field { name: "request".into(), field_type: nested(&rq, NESTED + BOUNDED_SEQUENCE, 1) },
                Field { name: "response".into(), field_type: nested(&rs, NESTED + BOUNDED_SEQUENCE, 1) },
            ],
        },
    ])
}
