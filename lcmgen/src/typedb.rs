//! Runtime type database: `.lcm` files parsed at run time, types looked up by
//! name or fingerprint, any message decoded to JSON and JSON encoded back to
//! bytes, without compiling anything. The spy and the log tools use this so a
//! user's own types work out of the box.
//!
//! JSON mapping: integers and `byte` as integers, `float`/`double` as numbers
//! (non-finite values as `null`, and `null` encodes as NaN), `boolean` as
//! true/false, `string` as a string, structs as objects in member order,
//! arrays as nested lists. When encoding, a length field may be left out and
//! is then taken from its array.

use crate::ast::{Dim, Primitive, StructDef, TypeRef};
use crate::schema::{Schema, SchemaError};
use lcm_codec::{DecodeError, Decoder, EncodeError, Encoder};
use serde_json::{Map, Number, Value};
use std::collections::HashMap;
use std::path::Path;
use thiserror::Error;

/// Nesting deeper than this is rejected (guards the stack against
/// self-referential types fed hostile bytes).
pub const MAX_DEPTH: usize = lcm_codec::MAX_NESTING;

#[derive(Debug, Error)]
pub enum TypeDbError {
    #[error("unknown LCM type '{0}'")]
    UnknownType(String),
    #[error("no known type has fingerprint {0:#018x}")]
    UnknownFingerprint(u64),
    #[error("decoding {type_name}: {source}")]
    Decode {
        type_name: String,
        #[source]
        source: DecodeError,
    },
    #[error("encoding {type_name}: {source}")]
    Encode {
        type_name: String,
        #[source]
        source: EncodeError,
    },
    #[error("JSON for {type_name} at {path}: {msg}")]
    Json {
        type_name: String,
        path: String,
        msg: String,
    },
    #[error("{type_name}: nesting deeper than {MAX_DEPTH} levels")]
    TooDeep { type_name: String },
}

/// Parsed types indexed by name and by fingerprint.
#[derive(Debug, Clone)]
pub struct TypeDb {
    schema: Schema,
    by_fingerprint: HashMap<u64, Vec<usize>>,
}

/// A decoding failure before it gets the type name attached.
enum DErr {
    Wire(DecodeError),
    Deep,
}

impl From<DecodeError> for DErr {
    fn from(e: DecodeError) -> Self {
        DErr::Wire(e)
    }
}

enum EErr {
    Wire(EncodeError),
    Json(String, String),
    Deep,
}

impl From<EncodeError> for EErr {
    fn from(e: EncodeError) -> Self {
        EErr::Wire(e)
    }
}

impl TypeDb {
    pub fn new(schema: Schema) -> TypeDb {
        let mut by_fingerprint: HashMap<u64, Vec<usize>> = HashMap::new();
        for i in 0..schema.structs().len() {
            by_fingerprint
                .entry(schema.fingerprint(i))
                .or_default()
                .push(i);
        }
        TypeDb {
            schema,
            by_fingerprint,
        }
    }
    pub fn from_files<P: AsRef<Path>>(paths: &[P]) -> Result<TypeDb, SchemaError> {
        Ok(TypeDb::new(Schema::from_files(paths)?))
    }
    /// Every `*.lcm` file in `dir`.
    pub fn from_dir(dir: &Path) -> Result<TypeDb, SchemaError> {
        Ok(TypeDb::new(Schema::from_dir(dir)?))
    }
    pub fn schema(&self) -> &Schema {
        &self.schema
    }
    /// Look up by full name, e.g. `bot_core.robot_state_t`.
    pub fn by_name(&self, name: &str) -> Option<&StructDef> {
        self.schema.get(name)
    }
    /// The first type with this fingerprint (structurally identical types
    /// share one; see `all_by_fingerprint`).
    pub fn by_fingerprint(&self, fp: u64) -> Option<&StructDef> {
        self.by_fingerprint
            .get(&fp)
            .and_then(|v| v.first())
            .map(|&i| &self.schema.structs()[i])
    }
    pub fn all_by_fingerprint(&self, fp: u64) -> impl Iterator<Item = &StructDef> {
        self.by_fingerprint
            .get(&fp)
            .into_iter()
            .flatten()
            .map(|&i| &self.schema.structs()[i])
    }
    pub fn fingerprint(&self, name: &str) -> Option<u64> {
        self.schema.fingerprint_of(name)
    }

    /// Decode a full message, identifying its type by the fingerprint.
    pub fn decode(&self, bytes: &[u8]) -> Result<(&StructDef, Value), TypeDbError> {
        let mut d = Decoder::new(bytes);
        let fp = d.get_u64().map_err(|source| TypeDbError::Decode {
            type_name: "(unknown)".into(),
            source,
        })?;
        let s = self
            .by_fingerprint(fp)
            .ok_or(TypeDbError::UnknownFingerprint(fp))?;
        Ok((s, self.decode_body_checked(s, &mut d)?))
    }

    /// Decode a full message that must be of type `name`.
    pub fn decode_as(&self, name: &str, bytes: &[u8]) -> Result<Value, TypeDbError> {
        let s = self
            .by_name(name)
            .ok_or_else(|| TypeDbError::UnknownType(name.into()))?;
        let i = self.schema.index_of(name).unwrap_or_default();
        let expected = self.schema.fingerprint(i);
        let mut d = Decoder::new(bytes);
        let wrap = |source| TypeDbError::Decode {
            type_name: name.into(),
            source,
        };
        let fp = d.get_u64().map_err(wrap)?;
        if fp != expected {
            return Err(wrap(DecodeError::Fingerprint {
                type_name: "(runtime type)",
                expected,
                found: fp,
            }));
        }
        self.decode_body_checked(s, &mut d)
    }

    fn decode_body_checked(
        &self,
        s: &StructDef,
        d: &mut Decoder<'_>,
    ) -> Result<Value, TypeDbError> {
        let name = s.name.full();
        let v = self.decode_struct(s, d, 0).map_err(|e| match e {
            DErr::Wire(source) => TypeDbError::Decode {
                type_name: name.clone(),
                source,
            },
            DErr::Deep => TypeDbError::TooDeep {
                type_name: name.clone(),
            },
        })?;
        d.finish().map_err(|source| TypeDbError::Decode {
            type_name: name,
            source,
        })?;
        Ok(v)
    }

    fn decode_struct(
        &self,
        s: &StructDef,
        d: &mut Decoder<'_>,
        depth: usize,
    ) -> Result<Value, DErr> {
        if depth > MAX_DEPTH {
            return Err(DErr::Deep);
        }
        let mut obj = Map::new();
        let mut ints: HashMap<&str, i64> = HashMap::new();
        for m in &s.members {
            let v = self.decode_value(&m.ty, &m.dims, &ints, d, depth)?;
            if m.dims.is_empty() {
                if let Some(i) = v.as_i64() {
                    ints.insert(&m.name, i);
                }
            }
            obj.insert(m.name.clone(), v);
        }
        Ok(Value::Object(obj))
    }

    fn decode_value(
        &self,
        ty: &TypeRef,
        dims: &[Dim],
        ints: &HashMap<&str, i64>,
        d: &mut Decoder<'_>,
        depth: usize,
    ) -> Result<Value, DErr> {
        match dims.split_first() {
            None => match ty {
                TypeRef::Primitive(p) => Ok(decode_prim(*p, d)?),
                TypeRef::Struct(t) => self.decode_struct(self.schema.resolve(t), d, depth + 1),
            },
            Some((dim, rest)) => {
                let n = match dim {
                    Dim::Const { size, .. } => *size,
                    Dim::Var { member } => {
                        let len = ints.get(member.as_str()).copied().unwrap_or(0);
                        let min = self.schema.min_size_dims(ty, rest, 0);
                        d.check_count(len, min, d.position())?
                    }
                };
                let mut out = Vec::with_capacity(n.min(d.remaining()));
                for _ in 0..n {
                    out.push(self.decode_value(ty, rest, ints, d, depth)?);
                }
                Ok(Value::Array(out))
            }
        }
    }

    /// Encode a JSON value as a full message of type `name`.
    pub fn encode(&self, name: &str, value: &Value) -> Result<Vec<u8>, TypeDbError> {
        let i = self
            .schema
            .index_of(name)
            .ok_or_else(|| TypeDbError::UnknownType(name.into()))?;
        let s = &self.schema.structs()[i];
        let mut buf = Vec::new();
        let mut e = Encoder::new(&mut buf);
        e.put_u64(self.schema.fingerprint(i));
        self.encode_struct(s, value, &mut e, name.to_string(), 0)
            .map_err(|err| match err {
                EErr::Wire(source) => TypeDbError::Encode {
                    type_name: name.into(),
                    source,
                },
                EErr::Json(path, msg) => TypeDbError::Json {
                    type_name: name.into(),
                    path,
                    msg,
                },
                EErr::Deep => TypeDbError::TooDeep {
                    type_name: name.into(),
                },
            })?;
        Ok(buf)
    }

    fn encode_struct(
        &self,
        s: &StructDef,
        value: &Value,
        e: &mut Encoder<'_>,
        path: String,
        depth: usize,
    ) -> Result<(), EErr> {
        if depth > MAX_DEPTH {
            return Err(EErr::Deep);
        }
        let obj = value.as_object().ok_or_else(|| {
            EErr::Json(path.clone(), format!("expected an object for {}", s.name))
        })?;
        if let Some(k) = obj.keys().find(|k| s.member(k).is_none()) {
            return Err(EErr::Json(
                path,
                format!("unknown field '{k}' for {}", s.name),
            ));
        }
        // Length fields: given, or taken from the first array they size.
        let mut lens: HashMap<&str, i64> = HashMap::new();
        for m in &s.members {
            for (k, dim) in m.dims.iter().enumerate() {
                if let Dim::Var { member } = dim {
                    if lens.contains_key(member.as_str()) || obj.contains_key(member) {
                        continue;
                    }
                    let mut v = obj.get(&m.name);
                    for _ in 0..k {
                        v = v.and_then(|x| x.as_array()).and_then(|a| a.first());
                    }
                    if let Some(a) = v.and_then(|x| x.as_array()) {
                        lens.insert(member, a.len() as i64);
                    } else if k > 0 {
                        // an empty outer array leaves inner lengths free
                        lens.insert(member, 0);
                    }
                }
            }
        }
        for m in &s.members {
            let p = format!("{path}.{}", m.name);
            let v = match obj.get(&m.name) {
                Some(v) => v.clone(),
                None => match lens.get(m.name.as_str()) {
                    Some(n) => Value::from(*n),
                    None => return Err(EErr::Json(p, "missing field".into())),
                },
            };
            if m.dims.is_empty() {
                if let (TypeRef::Primitive(pr), Some(n)) = (&m.ty, v.as_i64()) {
                    if pr.is_integer() {
                        lens.insert(&m.name, n);
                    }
                }
            }
            self.encode_value(&m.ty, &m.dims, &v, &lens, e, p, depth)?;
        }
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn encode_value(
        &self,
        ty: &TypeRef,
        dims: &[Dim],
        v: &Value,
        lens: &HashMap<&str, i64>,
        e: &mut Encoder<'_>,
        path: String,
        depth: usize,
    ) -> Result<(), EErr> {
        match dims.split_first() {
            None => match ty {
                TypeRef::Primitive(p) => encode_prim(*p, v, e).map_err(|m| match m {
                    EErr::Json(_, msg) => EErr::Json(path, msg),
                    other => other,
                }),
                TypeRef::Struct(t) => {
                    self.encode_struct(self.schema.resolve(t), v, e, path, depth + 1)
                }
            },
            Some((dim, rest)) => {
                let a = v
                    .as_array()
                    .ok_or_else(|| EErr::Json(path.clone(), "expected an array".into()))?;
                let want = match dim {
                    Dim::Const { size, .. } => *size as i64,
                    Dim::Var { member } => lens.get(member.as_str()).copied().unwrap_or(-1),
                };
                if a.len() as i64 != want {
                    return Err(EErr::Json(
                        path,
                        format!("array has {} elements, its size says {want}", a.len()),
                    ));
                }
                for (k, x) in a.iter().enumerate() {
                    self.encode_value(ty, rest, x, lens, e, format!("{path}[{k}]"), depth)?;
                }
                Ok(())
            }
        }
    }
}

fn float_value(x: f64) -> Value {
    Number::from_f64(x)
        .map(Value::Number)
        .unwrap_or(Value::Null)
}

fn decode_prim(p: Primitive, d: &mut Decoder<'_>) -> Result<Value, DecodeError> {
    Ok(match p {
        Primitive::Int8 => Value::from(d.get_i8()?),
        Primitive::Int16 => Value::from(d.get_i16()?),
        Primitive::Int32 => Value::from(d.get_i32()?),
        Primitive::Int64 => Value::from(d.get_i64()?),
        Primitive::Byte => Value::from(d.get_u8()?),
        Primitive::Float => float_value(d.get_f32()? as f64),
        Primitive::Double => float_value(d.get_f64()?),
        Primitive::String => Value::from(d.get_string()?),
        Primitive::Boolean => Value::from(d.get_bool()?),
    })
}

fn encode_prim(p: Primitive, v: &Value, e: &mut Encoder<'_>) -> Result<(), EErr> {
    let bad = |what: &str| EErr::Json(String::new(), format!("expected {what}, found {v}"));
    let int = |lo: i64, hi: i64, what: &str| -> Result<i64, EErr> {
        let n = match v {
            Value::Number(n) => n.as_i64().or_else(|| {
                n.as_f64()
                    .filter(|f| f.fract() == 0.0 && f.abs() < 9.2e18)
                    .map(|f| f as i64)
            }),
            _ => None,
        };
        match n {
            Some(n) if (lo..=hi).contains(&n) => Ok(n),
            _ => Err(bad(what)),
        }
    };
    let float = || -> Result<f64, EErr> {
        match v {
            Value::Null => Ok(f64::NAN),
            Value::Number(n) => n.as_f64().ok_or_else(|| bad("a number")),
            _ => Err(bad("a number")),
        }
    };
    match p {
        Primitive::Int8 => e.put_i8(int(i8::MIN as i64, i8::MAX as i64, "an int8_t")? as i8),
        Primitive::Int16 => e.put_i16(int(i16::MIN as i64, i16::MAX as i64, "an int16_t")? as i16),
        Primitive::Int32 => e.put_i32(int(i32::MIN as i64, i32::MAX as i64, "an int32_t")? as i32),
        Primitive::Int64 => e.put_i64(int(i64::MIN, i64::MAX, "an int64_t")?),
        Primitive::Byte => e.put_u8(int(0, 255, "a byte (0..255)")? as u8),
        Primitive::Float => e.put_f32(float()? as f32),
        Primitive::Double => e.put_f64(float()?),
        Primitive::String => e.put_string(v.as_str().ok_or_else(|| bad("a string"))?)?,
        Primitive::Boolean => e.put_bool(v.as_bool().ok_or_else(|| bad("true or false"))?),
    }
    Ok(())
}
