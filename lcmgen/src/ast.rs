//! The parsed form of LCM type definitions (LCM type specification: packages,
//! structs, constants, members with array dimensions).

use std::fmt;

/// The LCM primitive types. Unsigned types do not exist in LCM except `byte`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Primitive {
    Int8,
    Int16,
    Int32,
    Int64,
    Byte,
    Float,
    Double,
    String,
    Boolean,
}

impl Primitive {
    /// The LCM spelling, which is also what the fingerprint hashes.
    pub fn lcm_name(self) -> &'static str {
        match self {
            Primitive::Int8 => "int8_t",
            Primitive::Int16 => "int16_t",
            Primitive::Int32 => "int32_t",
            Primitive::Int64 => "int64_t",
            Primitive::Byte => "byte",
            Primitive::Float => "float",
            Primitive::Double => "double",
            Primitive::String => "string",
            Primitive::Boolean => "boolean",
        }
    }
    pub fn from_lcm_name(s: &str) -> Option<Primitive> {
        Some(match s {
            "int8_t" => Primitive::Int8,
            "int16_t" => Primitive::Int16,
            "int32_t" => Primitive::Int32,
            "int64_t" => Primitive::Int64,
            "byte" => Primitive::Byte,
            "float" => Primitive::Float,
            "double" => Primitive::Double,
            "string" => Primitive::String,
            "boolean" => Primitive::Boolean,
            _ => return None,
        })
    }
    /// Encoded size; `None` for strings (variable).
    pub fn fixed_size(self) -> Option<usize> {
        match self {
            Primitive::Int8 | Primitive::Byte | Primitive::Boolean => Some(1),
            Primitive::Int16 => Some(2),
            Primitive::Int32 | Primitive::Float => Some(4),
            Primitive::Int64 | Primitive::Double => Some(8),
            Primitive::String => None,
        }
    }
    /// Smallest encoded size (an empty string is 4 + 1 bytes).
    pub fn min_size(self) -> usize {
        self.fixed_size().unwrap_or(5)
    }
    /// Integer types may serve as array length fields.
    pub fn is_integer(self) -> bool {
        matches!(
            self,
            Primitive::Int8 | Primitive::Int16 | Primitive::Int32 | Primitive::Int64
        )
    }
    /// Types a `const` may have.
    pub fn can_be_const(self) -> bool {
        self.is_integer() || matches!(self, Primitive::Float | Primitive::Double)
    }
}

/// A fully qualified struct name.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TypeName {
    /// May be empty when no `package` directive preceded the struct.
    pub package: String,
    pub name: String,
}

impl TypeName {
    /// Parse `pkg.sub.name` or `name` (then `default_package` applies).
    pub fn parse(s: &str, default_package: &str) -> TypeName {
        match s.rfind('.') {
            Some(i) => TypeName {
                package: s[..i].to_string(),
                name: s[i + 1..].to_string(),
            },
            None => TypeName {
                package: default_package.to_string(),
                name: s.to_string(),
            },
        }
    }
    /// `package.name`, or `name` without a package.
    pub fn full(&self) -> String {
        if self.package.is_empty() {
            self.name.clone()
        } else {
            format!("{}.{}", self.package, self.name)
        }
    }
}

impl fmt::Display for TypeName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.full())
    }
}

/// A member's element type.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum TypeRef {
    Primitive(Primitive),
    Struct(TypeName),
}

/// One array dimension.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Dim {
    /// Fixed size. `raw` is the size token as written; the fingerprint hashes it.
    Const { size: usize, raw: String },
    /// Sized by an earlier integer member of the same struct.
    Var { member: String },
}

impl Dim {
    /// lcm-gen's `lcm_dimension_mode_t`: LCM_CONST = 0, LCM_VAR = 1.
    pub fn mode(&self) -> u8 {
        match self {
            Dim::Const { .. } => 0,
            Dim::Var { .. } => 1,
        }
    }
    /// The size string the fingerprint hashes.
    pub fn size_str(&self) -> &str {
        match self {
            Dim::Const { raw, .. } => raw,
            Dim::Var { member } => member,
        }
    }
}

/// A data member of a struct.
#[derive(Debug, Clone, PartialEq)]
pub struct Member {
    pub name: String,
    pub ty: TypeRef,
    pub dims: Vec<Dim>,
    pub line: usize,
    pub comment: Option<String>,
}

/// A constant's value, already range-checked for its type.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConstValue {
    Int(i64),
    Float(f64),
}

/// A `const` declaration inside a struct.
#[derive(Debug, Clone, PartialEq)]
pub struct Constant {
    pub name: String,
    pub ty: Primitive,
    pub value: ConstValue,
    /// The value token as written.
    pub raw: String,
    pub line: usize,
    pub comment: Option<String>,
}

/// A parsed struct.
#[derive(Debug, Clone, PartialEq)]
pub struct StructDef {
    pub name: TypeName,
    pub members: Vec<Member>,
    pub constants: Vec<Constant>,
    /// Declaring file and line, for error messages.
    pub file: String,
    pub line: usize,
    pub comment: Option<String>,
}

impl StructDef {
    pub fn member(&self, name: &str) -> Option<&Member> {
        self.members.iter().find(|m| m.name == name)
    }
}
