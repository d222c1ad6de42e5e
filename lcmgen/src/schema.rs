//! A set of parsed structs with every type reference resolved, plus the
//! fingerprints as lcm-gen computes them (`lcmgen.c: lcm_struct_hash` for the
//! base hash, the emitters' `_get_hash_recursive` for nested types).

use crate::ast::{Dim, StructDef, TypeName, TypeRef};
use crate::parse::{parse_str, ParseError};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a set of `.lcm` files cannot be used.
#[derive(Debug, Error)]
pub enum SchemaError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Parse(#[from] ParseError),
    #[error("{file}:{line}: unknown type '{ty}' (member '{member}' of {owner}); pass the .lcm file that declares it")]
    UnknownType {
        file: String,
        line: usize,
        ty: String,
        member: String,
        owner: String,
    },
    #[error("{file}:{line}: duplicate type {ty} (also declared in {other_file}:{other_line})")]
    DuplicateType {
        file: String,
        line: usize,
        ty: String,
        other_file: String,
        other_line: usize,
    },
    #[error("{file}:{line}: {ty} contains itself through '{path}' without a variable-length array, so it would be infinitely large")]
    InfiniteType {
        file: String,
        line: usize,
        ty: String,
        path: String,
    },
    #[error("no .lcm files found in {0}")]
    NoFiles(PathBuf),
}

/// Resolved type set: every struct reference points at a struct in `structs`.
#[derive(Debug, Clone, Default)]
pub struct Schema {
    structs: Vec<StructDef>,
    by_name: HashMap<String, usize>,
    fingerprints: Vec<u64>,
    base_hashes: Vec<u64>,
}

/// lcm-gen: `v = ((v<<8) ^ (v>>55)) + c` on a signed 64-bit value, with `c`
/// a C `char` (signed on the platforms lcm-gen runs on).
fn hash_update(v: i64, c: i8) -> i64 {
    (v.wrapping_shl(8) ^ (v >> 55)).wrapping_add(c as i64)
}

/// lcm-gen: the length (truncated to a char) then every byte.
fn hash_string_update(mut v: i64, s: &str) -> i64 {
    v = hash_update(v, s.len() as u8 as i8);
    for b in s.bytes() {
        v = hash_update(v, b as i8);
    }
    v
}

/// The base hash of one struct: member names, primitive type names and
/// dimensions; not the struct's name, not constants, not nested types' names.
pub fn base_hash(s: &StructDef) -> u64 {
    let mut v: i64 = 0x12345678;
    for m in &s.members {
        v = hash_string_update(v, &m.name);
        if let TypeRef::Primitive(p) = &m.ty {
            v = hash_string_update(v, p.lcm_name());
        }
        v = hash_update(v, m.dims.len() as u8 as i8);
        for d in &m.dims {
            v = hash_update(v, d.mode() as i8);
            v = hash_string_update(v, d.size_str());
        }
    }
    v as u64
}

/// A struct may contain itself only through a variable-length array (which
/// can be empty); containment by value or fixed arrays must be acyclic.
fn check_finite(
    structs: &[StructDef],
    by_name: &HashMap<String, usize>,
) -> Result<(), SchemaError> {
    fn visit(
        i: usize,
        structs: &[StructDef],
        by_name: &HashMap<String, usize>,
        stack: &mut Vec<(usize, String)>,
        done: &mut [bool],
    ) -> Result<(), SchemaError> {
        if done[i] {
            return Ok(());
        }
        if let Some(k) = stack.iter().position(|(j, _)| *j == i) {
            let s = &structs[i];
            let path: Vec<String> = stack[k..].iter().map(|(_, m)| m.clone()).collect();
            return Err(SchemaError::InfiniteType {
                file: s.file.clone(),
                line: s.line,
                ty: s.name.full(),
                path: path.join("."),
            });
        }
        for m in &structs[i].members {
            if let (TypeRef::Struct(t), true) =
                (&m.ty, m.dims.iter().all(|d| matches!(d, Dim::Const { .. })))
            {
                stack.push((i, m.name.clone()));
                visit(by_name[&t.full()], structs, by_name, stack, done)?;
                stack.pop();
            }
        }
        done[i] = true;
        Ok(())
    }
    let mut done = vec![false; structs.len()];
    for i in 0..structs.len() {
        visit(i, structs, by_name, &mut Vec::new(), &mut done)?;
    }
    Ok(())
}

impl Schema {
    /// Parse and resolve `.lcm` sources given as (file name, text).
    pub fn from_sources<S: AsRef<str>, T: AsRef<str>>(
        sources: &[(S, T)],
    ) -> Result<Schema, SchemaError> {
        let mut all = Vec::new();
        for (file, text) in sources {
            all.extend(parse_str(file.as_ref(), text.as_ref())?);
        }
        Schema::from_structs(all)
    }

    /// Parse and resolve `.lcm` files.
    pub fn from_files<P: AsRef<Path>>(paths: &[P]) -> Result<Schema, SchemaError> {
        let mut sources = Vec::new();
        for p in paths {
            let p = p.as_ref();
            let text = std::fs::read_to_string(p).map_err(|source| SchemaError::Io {
                path: p.to_path_buf(),
                source,
            })?;
            sources.push((p.display().to_string(), text));
        }
        Schema::from_sources(&sources)
    }

    /// Every `*.lcm` file directly in `dir`, sorted by name.
    pub fn lcm_files_in(dir: &Path) -> Result<Vec<PathBuf>, SchemaError> {
        let rd = std::fs::read_dir(dir).map_err(|source| SchemaError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        let mut files: Vec<PathBuf> = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "lcm"))
            .collect();
        files.sort();
        if files.is_empty() {
            return Err(SchemaError::NoFiles(dir.to_path_buf()));
        }
        Ok(files)
    }

    /// Parse and resolve every `*.lcm` file in `dir`.
    pub fn from_dir(dir: &Path) -> Result<Schema, SchemaError> {
        Schema::from_files(&Schema::lcm_files_in(dir)?)
    }

    /// Resolve already parsed structs.
    pub fn from_structs(structs: Vec<StructDef>) -> Result<Schema, SchemaError> {
        let mut by_name = HashMap::new();
        for (i, s) in structs.iter().enumerate() {
            if let Some(&j) = by_name.get(&s.name.full()) {
                let o: &StructDef = &structs[j];
                return Err(SchemaError::DuplicateType {
                    file: s.file.clone(),
                    line: s.line,
                    ty: s.name.full(),
                    other_file: o.file.clone(),
                    other_line: o.line,
                });
            }
            by_name.insert(s.name.full(), i);
        }
        for s in &structs {
            for m in &s.members {
                if let TypeRef::Struct(t) = &m.ty {
                    if !by_name.contains_key(&t.full()) {
                        return Err(SchemaError::UnknownType {
                            file: s.file.clone(),
                            line: m.line,
                            ty: t.full(),
                            member: m.name.clone(),
                            owner: s.name.full(),
                        });
                    }
                }
            }
        }
        check_finite(&structs, &by_name)?;
        let base_hashes: Vec<u64> = structs.iter().map(base_hash).collect();
        let mut schema = Schema {
            structs,
            by_name,
            fingerprints: Vec::new(),
            base_hashes,
        };
        schema.fingerprints = (0..schema.structs.len())
            .map(|i| schema.hash_recursive(i, &mut Vec::new()))
            .collect();
        Ok(schema)
    }

    /// The emitters' recursive hash: base hash plus the recursive hash of every
    /// struct-typed member (once per member), rotated left by one; a type
    /// already on the path contributes 0.
    fn hash_recursive(&self, i: usize, parents: &mut Vec<usize>) -> u64 {
        if parents.contains(&i) {
            return 0;
        }
        parents.push(i);
        let mut h = self.base_hashes[i];
        for m in &self.structs[i].members {
            if let TypeRef::Struct(t) = &m.ty {
                let j = self.by_name[&t.full()];
                h = h.wrapping_add(self.hash_recursive(j, parents));
            }
        }
        parents.pop();
        h.rotate_left(1)
    }

    pub fn structs(&self) -> &[StructDef] {
        &self.structs
    }
    pub fn index_of(&self, full_name: &str) -> Option<usize> {
        self.by_name.get(full_name).copied()
    }
    pub fn get(&self, full_name: &str) -> Option<&StructDef> {
        self.index_of(full_name).map(|i| &self.structs[i])
    }
    pub fn resolve(&self, t: &TypeName) -> &StructDef {
        &self.structs[self.by_name[&t.full()]]
    }
    /// The fingerprint of struct `i` (what goes on the wire).
    pub fn fingerprint(&self, i: usize) -> u64 {
        self.fingerprints[i]
    }
    pub fn fingerprint_of(&self, full_name: &str) -> Option<u64> {
        self.index_of(full_name).map(|i| self.fingerprints[i])
    }

    /// Encoded size if every value of the type has the same size (no strings,
    /// no variable arrays, recursively).
    pub fn fixed_size(&self, s: &StructDef) -> Option<usize> {
        let mut total = 0usize;
        for m in &s.members {
            let mut n = 1usize;
            for d in &m.dims {
                match d {
                    Dim::Const { size, .. } => n = n.checked_mul(*size)?,
                    Dim::Var { .. } => return None,
                }
            }
            total = total.checked_add(n.checked_mul(self.elem_fixed_size(&m.ty)?)?)?;
        }
        Some(total)
    }

    pub fn elem_fixed_size(&self, t: &TypeRef) -> Option<usize> {
        match t {
            TypeRef::Primitive(p) => p.fixed_size(),
            TypeRef::Struct(n) => self.fixed_size(self.resolve(n)),
        }
    }

    /// Smallest encoded size (all variable arrays empty, all strings empty).
    /// Saturates, since it only bounds forged lengths.
    pub fn min_size(&self, s: &StructDef) -> usize {
        self.min_size_rec(s, 0)
    }
    fn min_size_rec(&self, s: &StructDef, depth: usize) -> usize {
        if depth > 64 {
            return 0;
        }
        s.members
            .iter()
            .map(|m| self.min_size_dims(&m.ty, &m.dims, depth))
            .fold(0usize, |a, b| a.saturating_add(b))
    }
    /// Minimum size of a value of type `t` with dimensions `dims`.
    pub fn min_size_dims(&self, t: &TypeRef, dims: &[Dim], depth: usize) -> usize {
        let mut n = 1usize;
        for d in dims {
            match d {
                Dim::Const { size, .. } => n = n.saturating_mul(*size),
                Dim::Var { .. } => return 0,
            }
        }
        let elem = match t {
            TypeRef::Primitive(p) => p.min_size(),
            TypeRef::Struct(tn) => self.min_size_rec(self.resolve(tn), depth + 1),
        };
        n.saturating_mul(elem)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_struct_hash_is_rotated_seed() {
        let s = Schema::from_sources(&[("e.lcm", "struct e_t { }")]).unwrap();
        assert_eq!(s.fingerprint(0), 0x12345678u64.rotate_left(1));
    }

    #[test]
    fn self_containment_needs_a_variable_array() {
        let e = Schema::from_sources(&[(
            "r.lcm",
            "struct a_t {\n b_t b;\n}\nstruct b_t {\n a_t a[2];\n}",
        )])
        .unwrap_err();
        assert!(
            e.to_string().contains("contains itself through 'b.a'"),
            "{e}"
        );
        Schema::from_sources(&[("r.lcm", "struct a_t { int32_t n; a_t kids[n]; }")]).unwrap();
    }

    #[test]
    fn unknown_and_duplicate_types_are_errors() {
        let e = Schema::from_sources(&[("a.lcm", "package p;\nstruct a_t {\n q.b_t x;\n}")])
            .unwrap_err();
        assert!(
            e.to_string().starts_with("a.lcm:3: unknown type 'q.b_t'"),
            "{e}"
        );
        let e = Schema::from_sources(&[
            ("a.lcm", "package p; struct a_t { }"),
            ("b.lcm", "package p; struct a_t { }"),
        ])
        .unwrap_err();
        assert!(e.to_string().contains("duplicate type p.a_t"), "{e}");
    }
}
