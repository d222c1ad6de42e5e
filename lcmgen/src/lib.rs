//! Our own LCM code generator: a parser for the LCM type language, the
//! fingerprint exactly as lcm-gen computes it, a Rust code generator whose
//! output implements `lcm_codec::Message`, a runtime type database (`TypeDb`)
//! that converts any message to and from JSON, and a helper that builds the
//! Java type jar lcm-spy needs.
//!
//! At build time (a user's `build.rs`, as `lcmtypes` does):
//! ```no_run
//! let schema = lcmgen::Schema::from_dir(std::path::Path::new("lcm")).unwrap();
//! let code = lcmgen::generate_rust(&schema, &lcmgen::GenOptions::default()).single_file();
//! std::fs::write(std::path::Path::new(&std::env::var("OUT_DIR").unwrap()).join("types.rs"), code).unwrap();
//! // then in lib.rs: include!(concat!(env!("OUT_DIR"), "/types.rs"));
//! ```
//!
//! At run time:
//! ```
//! let db = lcmgen::TypeDb::new(lcmgen::Schema::from_sources(&[(
//!     "p.lcm",
//!     "package p; struct pt_t { double x, y; }",
//! )]).unwrap());
//! let bytes = db.encode("p.pt_t", &serde_json::json!({"x": 1.0, "y": -2.0})).unwrap();
//! let (ty, value) = db.decode(&bytes).unwrap();
//! assert_eq!(ty.name.full(), "p.pt_t");
//! assert_eq!(value["y"], -2.0);
//! ```

pub mod ast;
pub mod codegen;
pub mod java;
pub use java::build_spy_jar;
pub mod parse;
pub mod sample;
pub mod schema;
pub mod typedb;

pub use ast::{Dim, Member, Primitive, StructDef, TypeName, TypeRef};
pub use codegen::{generate_rust, GenOptions, Generated, GeneratedModule};
pub use parse::{parse_str, ParseError};
pub use schema::{Schema, SchemaError};
pub use typedb::{TypeDb, TypeDbError};
