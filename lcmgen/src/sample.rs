//! Random valid values of any LCM type, as JSON (for the TypeDb). Tests,
//! benchmarks and the fuzz target use them to build messages of every type
//! without writing each one by hand.

use crate::ast::{Dim, Primitive, StructDef, TypeRef};
use crate::schema::Schema;
use serde_json::{Map, Value};
use std::collections::HashMap;

/// A small deterministic generator (xorshift64*), so no RNG crate is needed.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9e3779b97f4a7c15) | 1)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545f4914f6cdd1d)
    }
    /// Uniform in 0..n (n > 0).
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n.max(1)
    }
}

/// Settings for `random_value`.
#[derive(Debug, Clone)]
pub struct SampleSettings {
    /// Upper bound (inclusive) for every variable array length.
    pub max_len: i64,
    /// Upper bound for string lengths, in characters.
    pub max_string: usize,
    /// Include non-ASCII characters in strings.
    pub unicode: bool,
}

impl Default for SampleSettings {
    fn default() -> Self {
        SampleSettings {
            max_len: 3,
            max_string: 8,
            unicode: true,
        }
    }
}

/// A random, valid value of struct `s` (length fields consistent with arrays).
pub fn random_value(schema: &Schema, s: &StructDef, rng: &mut Rng, set: &SampleSettings) -> Value {
    random_struct(schema, s, rng, set, 0)
}

fn random_struct(
    schema: &Schema,
    s: &StructDef,
    rng: &mut Rng,
    set: &SampleSettings,
    depth: usize,
) -> Value {
    // Length fields get small values so arrays stay small.
    let len_fields: Vec<&str> = s
        .members
        .iter()
        .flat_map(|m| m.dims.iter())
        .filter_map(|d| match d {
            Dim::Var { member } => Some(member.as_str()),
            _ => None,
        })
        .collect();
    let mut lens: HashMap<&str, i64> = HashMap::new();
    let mut obj = Map::new();
    for m in &s.members {
        let v = if len_fields.contains(&m.name.as_str()) {
            let max = if depth > 4 { 0 } else { set.max_len };
            let n = rng.below(max as u64 + 1) as i64;
            lens.insert(&m.name, n);
            Value::from(n)
        } else {
            random_dims(schema, &m.ty, &m.dims, &lens, rng, set, depth)
        };
        obj.insert(m.name.clone(), v);
    }
    Value::Object(obj)
}

fn random_dims(
    schema: &Schema,
    ty: &TypeRef,
    dims: &[Dim],
    lens: &HashMap<&str, i64>,
    rng: &mut Rng,
    set: &SampleSettings,
    depth: usize,
) -> Value {
    match dims.split_first() {
        None => match ty {
            TypeRef::Primitive(p) => random_prim(*p, rng, set),
            TypeRef::Struct(t) => random_struct(schema, schema.resolve(t), rng, set, depth + 1),
        },
        Some((d, rest)) => {
            let n = match d {
                Dim::Const { size, .. } => *size as i64,
                Dim::Var { member } => lens.get(member.as_str()).copied().unwrap_or(0),
            };
            Value::Array(
                (0..n)
                    .map(|_| random_dims(schema, ty, rest, lens, rng, set, depth))
                    .collect(),
            )
        }
    }
}

fn random_prim(p: Primitive, rng: &mut Rng, set: &SampleSettings) -> Value {
    let r = rng.next_u64();
    match p {
        Primitive::Int8 => Value::from(r as i8),
        Primitive::Int16 => Value::from(r as i16),
        Primitive::Int32 => Value::from(r as i32),
        Primitive::Int64 => Value::from(r as i64),
        Primitive::Byte => Value::from(r as u8),
        Primitive::Boolean => Value::from(r & 1 == 1),
        Primitive::Float => Value::from(((r as i32) as f32 / 1024.0) as f64),
        Primitive::Double => Value::from((r as i64) as f64 / 1e9),
        Primitive::String => {
            const CHARS: &[char] = &['a', 'Z', '0', ' ', '_', '.', '\u{b0}', '\u{e9}', '\u{2192}'];
            let k = if set.unicode { CHARS.len() } else { 6 };
            let n = rng.below(set.max_string as u64 + 1);
            Value::from(
                (0..n)
                    .map(|_| CHARS[rng.below(k as u64) as usize])
                    .collect::<String>(),
            )
        }
    }
}
