//! The Rust message structs match `msg/msg/*.msg` field by field (name, type, order):
//! each struct is serialised to a serde "shape" (field names and primitive kinds, via a
//! tiny recording serializer) and compared with the parsed .msg file.
use node::msgs::{ControllerState, HybridSetpoint};
use serde::ser::{self, Serialize};

/// What a .msg field or a recorded serde field is.
#[derive(Debug, Clone, PartialEq)]
enum Ty {
    Prim(&'static str),
    Seq(Box<Ty>),
    Struct(Vec<(String, Ty)>),
}

fn msg_type(t: &str) -> Ty {
    let (base, seq) = match t.strip_suffix("[]") {
        Some(b) => (b, true),
        None => (t, false),
    };
    let ty = match base {
        "float64" => Ty::Prim("f64"),
        "float32" => Ty::Prim("f32"),
        "uint8" | "byte" => Ty::Prim("u8"),
        "uint32" => Ty::Prim("u32"),
        "int32" => Ty::Prim("i32"),
        "uint64" => Ty::Prim("u64"),
        "bool" => Ty::Prim("bool"),
        "string" => Ty::Prim("str"),
        "std_msgs/Header" => Ty::Struct(vec![
            ("stamp".into(), Ty::Struct(vec![("sec".into(), Ty::Prim("i32")), ("nanosec".into(), Ty::Prim("u32"))])),
            ("frame_id".into(), Ty::Prim("str")),
        ]),
        "geometry_msgs/Point" => Ty::Struct(vec![("x".into(), Ty::Prim("f64")), ("y".into(), Ty::Prim("f64")), ("z".into(), Ty::Prim("f64"))]),
        other => panic!("type {other} not known to this test"),
    };
    if seq { Ty::Seq(Box::new(ty)) } else { ty }
}

fn parse_msg(path: &str) -> Vec<(String, Ty)> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut out = vec![];
    for line in text.lines() {
        let l = line.split('#').next().unwrap_or("").trim();
        if l.is_empty() || l.contains('=') {
            continue; // comments and constants
        }
        let mut it = l.split_whitespace();
        let (t, n) = (it.next().unwrap(), it.next().expect("field name"));
        out.push((n.to_string(), msg_type(t)));
    }
    out
}

// ---- a serializer that records the shape
#[derive(Debug)]
struct E(String);
impl std::fmt::Display for E {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for E {}
impl ser::Error for E {
    fn custom<T: std::fmt::Display>(m: T) -> Self {
        E(m.to_string())
    }
}

struct Rec;
struct SeqRec(Option<Ty>);
struct StructRec(Vec<(String, Ty)>);

macro_rules! prim {
    ($($f:ident: $t:ty => $n:literal),*) => { $(fn $f(self, _: $t) -> Result<Ty, E> { Ok(Ty::Prim($n)) })* };
}

impl ser::Serializer for Rec {
    type Ok = Ty;
    type Error = E;
    type SerializeSeq = SeqRec;
    type SerializeTuple = SeqRec;
    type SerializeTupleStruct = ser::Impossible<Ty, E>;
    type SerializeTupleVariant = ser::Impossible<Ty, E>;
    type SerializeMap = ser::Impossible<Ty, E>;
    type SerializeStruct = StructRec;
    type SerializeStructVariant = ser::Impossible<Ty, E>;
    prim!(serialize_bool: bool => "bool", serialize_i8: i8 => "i8", serialize_i16: i16 => "i16", serialize_i32: i32 => "i32",
          serialize_i64: i64 => "i64", serialize_u8: u8 => "u8", serialize_u16: u16 => "u16", serialize_u32: u32 => "u32",
          serialize_u64: u64 => "u64", serialize_f32: f32 => "f32", serialize_f64: f64 => "f64", serialize_char: char => "char",
          serialize_str: &str => "str", serialize_bytes: &[u8] => "bytes");
    fn serialize_none(self) -> Result<Ty, E> { Err(E("option".into())) }
    fn serialize_some<T: ?Sized + Serialize>(self, _: &T) -> Result<Ty, E> { Err(E("option".into())) }
    fn serialize_unit(self) -> Result<Ty, E> { Err(E("unit".into())) }
    fn serialize_unit_struct(self, _: &'static str) -> Result<Ty, E> { Err(E("unit".into())) }
    fn serialize_unit_variant(self, _: &'static str, _: u32, _: &'static str) -> Result<Ty, E> { Err(E("enum".into())) }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(self, _: &'static str, v: &T) -> Result<Ty, E> { v.serialize(Rec) }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(self, _: &'static str, _: u32, _: &'static str, _: &T) -> Result<Ty, E> { Err(E("enum".into())) }
    fn serialize_seq(self, _: Option<usize>) -> Result<SeqRec, E> { Ok(SeqRec(None)) }
    fn serialize_tuple(self, _: usize) -> Result<SeqRec, E> { Err(E("tuple".into())) }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Self::SerializeTupleStruct, E> { Err(E("tuple".into())) }
    fn serialize_tuple_variant(self, _: &'static str, _: u32, _: &'static str, _: usize) -> Result<Self::SerializeTupleVariant, E> { Err(E("enum".into())) }
    fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, E> { Err(E("map".into())) }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<StructRec, E> { Ok(StructRec(vec![])) }
    fn serialize_struct_variant(self, _: &'static str, _: u32, _: &'static str, _: usize) -> Result<Self::SerializeStructVariant, E> { Err(E("enum".into())) }
}
impl ser::SerializeSeq for SeqRec {
    type Ok = Ty;
    type Error = E;
    fn serialize_element<T: ?Sized + Serialize>(&mut self, v: &T) -> Result<(), E> {
        self.0 = Some(v.serialize(Rec)?);
        Ok(())
    }
    fn end(self) -> Result<Ty, E> {
        Ok(Ty::Seq(Box::new(self.0.ok_or_else(|| E("empty sequence: fill the sample".into()))?)))
    }
}
impl ser::SerializeTuple for SeqRec {
    type Ok = Ty;
    type Error = E;
    fn serialize_element<T: ?Sized + Serialize>(&mut self, v: &T) -> Result<(), E> { ser::SerializeSeq::serialize_element(self, v) }
    fn end(self) -> Result<Ty, E> { ser::SerializeSeq::end(self) }
}
impl ser::SerializeStruct for StructRec {
    type Ok = Ty;
    type Error = E;
    fn serialize_field<T: ?Sized + Serialize>(&mut self, k: &'static str, v: &T) -> Result<(), E> {
        self.0.push((k.to_string(), v.serialize(Rec)?));
        Ok(())
    }
    fn end(self) -> Result<Ty, E> { Ok(Ty::Struct(self.0)) }
}

fn shape<T: Serialize>(v: &T) -> Vec<(String, Ty)> {
    match v.serialize(Rec).expect("serializable") {
        Ty::Struct(f) => f,
        other => panic!("not a struct: {other:?}"),
    }
}

fn root() -> String {
    format!("{}/../..", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn hybrid_setpoint_matches_msg_file() {
    let want = parse_msg(&format!("{}/msg/msg/HybridSetpoint.msg", root()));
    assert_eq!(shape(&HybridSetpoint::default()), want);
}

#[test]
fn controller_state_matches_msg_file() {
    let want = parse_msg(&format!("{}/msg/msg/ControllerState.msg", root()));
    let sample = ControllerState {
        s1: vec![0.0],
        tau: vec![0.0],
        tau_dot: vec![0.0],
        q: vec![0.0],
        q1d: vec![0.0],
        gain_condition_names: vec![String::new()],
        gain_conditions_ok: vec![true],
        ..Default::default()
    };
    assert_eq!(shape(&sample), want);
}

#[test]
fn phase_constants_match_msg_file() {
    let text = std::fs::read_to_string(format!("{}/msg/msg/ControllerState.msg", root())).unwrap();
    for (i, name) in node::msgs::phase::NAMES.iter().enumerate() {
        let line = format!("uint8 PHASE_{}={i}", name.to_uppercase());
        assert!(text.contains(&line), "missing constant line `{line}`");
    }
}

#[test]
fn the_checker_can_fail() {
    // a reordered/renamed file must not match
    let mut want = parse_msg(&format!("{}/msg/msg/HybridSetpoint.msg", root()));
    want.swap(2, 3);
    assert_ne!(shape(&HybridSetpoint::default()), want);
}
