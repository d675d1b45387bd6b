//! Shared by the integration tests: the paper arm and the deployed configuration (the
//! controller parameter table's defaults, crate `control`) with a given mode and law.
#![allow(dead_code)]
use arm::{Model, Plane};
use hybrid::{ControllerConfig, Law, Mode};

pub fn model() -> Model {
    Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/arm4dof.urdf"), "tool0").expect("config/arm4dof.urdf")
}

pub fn plane() -> Plane {
    Plane::new(nalgebra::Vector3::z(), 0.05).unwrap()
}

pub fn deployed(mode: Mode, law: Law) -> ControllerConfig {
    let mut v = params::Values::defaults(control::TABLE).unwrap();
    v.set_literal("mode", mode.name(), "test").unwrap();
    v.set_literal("law", law.name(), "test").unwrap();
    control::Config::from_values(&v, &model()).unwrap().law
}
