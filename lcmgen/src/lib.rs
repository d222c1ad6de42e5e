//! Our own LCM code generator: a parser for the LCM type language, the
//! fingerprint exactly as lcm-gen computes it, a Rust code generator whose
//! output implements `lcm_codec::Message`, a runtime type database (`TypeDb`)
//! that converts any message to and from JSON, and a helper that builds the
//! Java type jar lcm-spy needs.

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
