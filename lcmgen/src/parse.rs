//! Recursive-descent parser for the LCM type language: `package`, `struct`,
//! `const` (several per line, decimal/octal/hex integers, floats, signs),
//! members (several per line, each with its own dimensions), `//` and `/* */`
//! comments. Errors name file:line:column. Semantic checks that need only
//! the struct itself (dimension members, duplicates, constant ranges) happen
//! here; cross-file checks happen in `schema`.

use crate::ast::{ConstValue, Constant, Dim, Member, Primitive, StructDef, TypeName, TypeRef};
use thiserror::Error;

/// A syntax or semantic error at a place in a `.lcm` file.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{file}:{line}:{col}: {msg}")]
pub struct ParseError {
    pub file: String,
    pub line: usize,
    pub col: usize,
    pub msg: String,
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Word(String),
    Punct(char),
    Comment(String),
}

#[derive(Debug, Clone)]
struct Token {
    tok: Tok,
    line: usize,
    col: usize,
}

fn lex(file: &str, src: &str) -> Result<Vec<Token>, ParseError> {
    let chars: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let (mut i, mut line, mut col) = (0usize, 1usize, 1usize);
    let err = |line, col, msg: String| ParseError {
        file: file.to_string(),
        line,
        col,
        msg,
    };
    while i < chars.len() {
        let c = chars[i];
        let (tl, tc) = (line, col);
        let advance = |i: &mut usize, line: &mut usize, col: &mut usize| {
            if chars[*i] == '\n' {
                *line += 1;
                *col = 1;
            } else {
                *col += 1;
            }
            *i += 1;
        };
        if c.is_whitespace() {
            advance(&mut i, &mut line, &mut col);
        } else if c == '/' && chars.get(i + 1) == Some(&'/') {
            let start = i + 2;
            while i < chars.len() && chars[i] != '\n' {
                advance(&mut i, &mut line, &mut col);
            }
            let text: String = chars[start..i].iter().collect();
            out.push(Token {
                tok: Tok::Comment(text.trim().to_string()),
                line: tl,
                col: tc,
            });
        } else if c == '/' && chars.get(i + 1) == Some(&'*') {
            advance(&mut i, &mut line, &mut col);
            advance(&mut i, &mut line, &mut col);
            let start = i;
            loop {
                if i + 1 >= chars.len() {
                    return Err(err(tl, tc, "unterminated /* comment".into()));
                }
                if chars[i] == '*' && chars[i + 1] == '/' {
                    break;
                }
                advance(&mut i, &mut line, &mut col);
            }
            let text: String = chars[start..i].iter().collect();
            advance(&mut i, &mut line, &mut col);
            advance(&mut i, &mut line, &mut col);
            let cleaned: Vec<String> = text
                .lines()
                .map(|l| l.trim().trim_start_matches('*').trim().to_string())
                .filter(|l| !l.is_empty())
                .collect();
            out.push(Token {
                tok: Tok::Comment(cleaned.join("\n")),
                line: tl,
                col: tc,
            });
        } else if "{}[];,=".contains(c) {
            advance(&mut i, &mut line, &mut col);
            out.push(Token {
                tok: Tok::Punct(c),
                line: tl,
                col: tc,
            });
        } else if c.is_ascii_alphanumeric()
            || c == '_'
            || c == '.'
            || ((c == '-' || c == '+')
                && chars
                    .get(i + 1)
                    .is_some_and(|n| n.is_ascii_digit() || *n == '.'))
        {
            // A word: identifier, dotted type name or number. Numbers may carry
            // a sign and an exponent sign (1e-5).
            let number = !(c.is_ascii_alphabetic() || c == '_');
            let start = i;
            advance(&mut i, &mut line, &mut col);
            while i < chars.len() {
                let d = chars[i];
                let prev = chars[i - 1];
                let exp_sign = number
                    && (d == '-' || d == '+')
                    && (prev == 'e' || prev == 'E')
                    && !chars[start..i].iter().any(|x| *x == 'x' || *x == 'X');
                if d.is_ascii_alphanumeric() || d == '_' || d == '.' || exp_sign {
                    advance(&mut i, &mut line, &mut col);
                } else {
                    break;
                }
            }
            out.push(Token {
                tok: Tok::Word(chars[start..i].iter().collect()),
                line: tl,
                col: tc,
            });
        } else {
            return Err(err(tl, tc, format!("unexpected character '{c}'")));
        }
    }
    Ok(out)
}

/// strtoll(s, 0)-style integer: optional sign, `0x` hex, leading-0 octal, decimal.
pub fn parse_c_integer(s: &str) -> Option<i64> {
    let (neg, body) = match s.strip_prefix('-') {
        Some(b) => (true, b),
        None => (false, s.strip_prefix('+').unwrap_or(s)),
    };
    let (radix, digits) = if let Some(h) = body.strip_prefix("0x").or(body.strip_prefix("0X")) {
        (16, h)
    } else if body.len() > 1 && body.starts_with('0') {
        (8, &body[1..])
    } else {
        (10, body)
    };
    if digits.is_empty() || digits.starts_with(['+', '-']) {
        return None;
    }
    let mag = u64::from_str_radix(digits, radix).ok()? as i128;
    let v = if neg { -mag } else { mag };
    i64::try_from(v).ok()
}

struct Parser<'a> {
    file: &'a str,
    toks: Vec<Token>,
    pos: usize,
    package: String,
    /// Comments seen since the last declaration, for doc comments.
    pending_comment: Vec<String>,
}

impl<'a> Parser<'a> {
    fn err_at(&self, t: Option<&Token>, msg: impl Into<String>) -> ParseError {
        let (line, col) = match t.or(self.toks.last()) {
            Some(t) => (t.line, t.col),
            None => (1, 1),
        };
        ParseError {
            file: self.file.to_string(),
            line,
            col,
            msg: msg.into(),
        }
    }

    /// Skip comments (remembering them), return the next real token.
    fn peek(&mut self) -> Option<Token> {
        while let Some(t) = self.toks.get(self.pos) {
            if let Tok::Comment(c) = &t.tok {
                // A comment on the line of the previous token trails that
                // declaration; only leading comments become documentation.
                let trailing = self.pos > 0
                    && self.toks[self.pos - 1].line == t.line
                    && !matches!(self.toks[self.pos - 1].tok, Tok::Comment(_));
                if !trailing {
                    self.pending_comment.push(c.clone());
                }
                self.pos += 1;
            } else {
                return Some(t.clone());
            }
        }
        None
    }

    fn next(&mut self, what: &str) -> Result<Token, ParseError> {
        match self.peek() {
            Some(t) => {
                self.pos += 1;
                Ok(t)
            }
            None => Err(self.err_at(None, format!("end of file, expected {what}"))),
        }
    }

    fn word(&mut self, what: &str) -> Result<(String, Token), ParseError> {
        let t = self.next(what)?;
        match &t.tok {
            Tok::Word(w) => Ok((w.clone(), t)),
            Tok::Punct(p) => Err(self.err_at(Some(&t), format!("expected {what}, found '{p}'"))),
            Tok::Comment(_) => unreachable!("peek skips comments"),
        }
    }

    fn ident(&mut self, what: &str) -> Result<(String, Token), ParseError> {
        let (w, t) = self.word(what)?;
        if !is_identifier(&w) {
            return Err(self.err_at(
                Some(&t),
                format!("invalid {what} '{w}': must match [A-Za-z_][A-Za-z0-9_]*"),
            ));
        }
        Ok((w, t))
    }

    fn punct(&mut self, p: char) -> Result<Token, ParseError> {
        let t = self.next(&format!("'{p}'"))?;
        if t.tok != Tok::Punct(p) {
            return Err(self.err_at(Some(&t), format!("expected '{p}', found {}", show(&t.tok))));
        }
        Ok(t)
    }

    fn try_punct(&mut self, p: char) -> bool {
        if self.peek().is_some_and(|t| t.tok == Tok::Punct(p)) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    fn take_comment(&mut self) -> Option<String> {
        if self.pending_comment.is_empty() {
            None
        } else {
            Some(std::mem::take(&mut self.pending_comment).join("\n"))
        }
    }

    fn file(&mut self) -> Result<Vec<StructDef>, ParseError> {
        let mut out: Vec<StructDef> = Vec::new();
        while self.peek().is_some() {
            let comment = self.take_comment();
            let (w, t) = self.word("'package' or 'struct'")?;
            match w.as_str() {
                "package" => {
                    let (name, nt) = self.word("package name")?;
                    if !name.split('.').all(is_identifier) {
                        return Err(
                            self.err_at(Some(&nt), format!("invalid package name '{name}'"))
                        );
                    }
                    self.package = name;
                    self.punct(';')?;
                }
                "struct" => {
                    let s = self.strukt(comment, t.line)?;
                    if let Some(prev) = out.iter().find(|p| p.name == s.name) {
                        return Err(self.err_at(
                            Some(&t),
                            format!(
                                "duplicate type {} (first declared at line {})",
                                s.name, prev.line
                            ),
                        ));
                    }
                    out.push(s);
                }
                "enum" => {
                    return Err(self.err_at(
                        Some(&t),
                        "enums are not supported (deprecated in LCM; use int constants)",
                    ))
                }
                _ => {
                    return Err(self.err_at(
                        Some(&t),
                        format!("expected 'package' or 'struct', found '{w}'"),
                    ))
                }
            }
        }
        Ok(out)
    }

    fn strukt(&mut self, comment: Option<String>, line: usize) -> Result<StructDef, ParseError> {
        let (name, nt) = self.word("struct name")?;
        let tn = TypeName::parse(&name, &self.package);
        if !is_identifier(&tn.name)
            || !(tn.package.is_empty() || tn.package.split('.').all(is_identifier))
        {
            return Err(self.err_at(Some(&nt), format!("invalid struct name '{name}'")));
        }
        self.punct('{')?;
        let mut s = StructDef {
            name: tn,
            members: Vec::new(),
            constants: Vec::new(),
            file: self.file.to_string(),
            line,
            comment,
        };
        self.pending_comment.clear();
        loop {
            if self.try_punct('}') {
                break;
            }
            let comment = self.take_comment();
            let (w, t) = self.word("member type, 'const' or '}'")?;
            match w.as_str() {
                "const" => self.constants(&mut s, comment)?,
                "struct" | "enum" => {
                    return Err(self.err_at(
                        Some(&t),
                        format!("nested {w} declarations are not supported"),
                    ))
                }
                _ => self.members(&mut s, &w, &t, comment)?,
            }
        }
        Ok(s)
    }

    fn check_new_name(&self, s: &StructDef, name: &str, t: &Token) -> Result<(), ParseError> {
        if s.members.iter().any(|m| m.name == name) || s.constants.iter().any(|c| c.name == name) {
            return Err(self.err_at(
                Some(t),
                format!("duplicate member name '{name}' in {}", s.name),
            ));
        }
        Ok(())
    }

    fn constants(
        &mut self,
        s: &mut StructDef,
        mut comment: Option<String>,
    ) -> Result<(), ParseError> {
        let (tyname, tt) = self.word("constant type")?;
        let ty = match Primitive::from_lcm_name(&tyname) {
            Some(p) if p.can_be_const() => p,
            _ => {
                return Err(self.err_at(
                    Some(&tt),
                    format!("invalid type for const: '{tyname}' (allowed: int8_t, int16_t, int32_t, int64_t, float, double)"),
                ))
            }
        };
        loop {
            let (name, nt) = self.ident("constant name")?;
            self.check_new_name(s, &name, &nt)?;
            self.punct('=')?;
            let (raw, vt) = self.word("constant value")?;
            let value = if ty.is_integer() {
                let v = parse_c_integer(&raw).ok_or_else(|| {
                    self.err_at(
                        Some(&vt),
                        format!("expected integer value for {name}, found '{raw}'"),
                    )
                })?;
                let (lo, hi) = match ty {
                    Primitive::Int8 => (i8::MIN as i64, i8::MAX as i64),
                    Primitive::Int16 => (i16::MIN as i64, i16::MAX as i64),
                    Primitive::Int32 => (i32::MIN as i64, i32::MAX as i64),
                    _ => (i64::MIN, i64::MAX),
                };
                if v < lo || v > hi {
                    return Err(self.err_at(
                        Some(&vt),
                        format!("integer value {raw} out of range for {}", ty.lcm_name()),
                    ));
                }
                ConstValue::Int(v)
            } else {
                let v: f64 = raw.parse().map_err(|_| {
                    self.err_at(
                        Some(&vt),
                        format!("expected floating point value for {name}, found '{raw}'"),
                    )
                })?;
                if ty == Primitive::Float && v.is_finite() && v.abs() > f32::MAX as f64 {
                    return Err(
                        self.err_at(Some(&vt), format!("value {raw} out of range for float"))
                    );
                }
                ConstValue::Float(v)
            };
            s.constants.push(Constant {
                name,
                ty,
                value,
                raw,
                line: nt.line,
                comment: comment.take(),
            });
            if !self.try_punct(',') {
                break;
            }
        }
        self.punct(';')?;
        Ok(())
    }

    fn members(
        &mut self,
        s: &mut StructDef,
        tyname: &str,
        tt: &Token,
        mut comment: Option<String>,
    ) -> Result<(), ParseError> {
        let ty = match Primitive::from_lcm_name(tyname) {
            Some(p) => TypeRef::Primitive(p),
            None => {
                if !tyname.split('.').all(is_identifier) {
                    return Err(self.err_at(Some(tt), format!("invalid type name '{tyname}'")));
                }
                if matches!(
                    tyname,
                    "int"
                        | "uint8_t"
                        | "uint16_t"
                        | "uint32_t"
                        | "uint64_t"
                        | "char"
                        | "bool"
                        | "long"
                        | "short"
                ) {
                    return Err(self.err_at(
                        Some(tt),
                        format!("'{tyname}' is not an LCM type (use int8_t, int16_t, int32_t, int64_t, byte or boolean)"),
                    ));
                }
                TypeRef::Struct(TypeName::parse(tyname, &self.package))
            }
        };
        loop {
            let (name, nt) = self.ident("member name")?;
            self.check_new_name(s, &name, &nt)?;
            let mut dims = Vec::new();
            while self.try_punct('[') {
                let t = self.next("array size")?;
                let w = match &t.tok {
                    Tok::Word(w) => w.clone(),
                    _ => {
                        return Err(self.err_at(
                            Some(&t),
                            "array sizes must be declared either as a constant or an earlier integer member",
                        ))
                    }
                };
                if w.starts_with(|c: char| c.is_ascii_digit()) {
                    let size = parse_c_integer(&w)
                        .filter(|v| *v > 0)
                        .and_then(|v| usize::try_from(v).ok())
                        .ok_or_else(|| {
                            self.err_at(
                                Some(&t),
                                format!("constant array size must be an integer > 0, found '{w}'"),
                            )
                        })?;
                    dims.push(Dim::Const { size, raw: w });
                } else {
                    if !is_identifier(&w) {
                        return Err(self.err_at(Some(&t), format!("invalid array size '{w}'")));
                    }
                    match s.members.iter().find(|m| m.name == w) {
                        None => {
                            return Err(self.err_at(
                                Some(&t),
                                format!("unknown array size member '{w}': it must be declared before the array"),
                            ))
                        }
                        Some(m) if !m.dims.is_empty() => {
                            return Err(self.err_at(Some(&t), format!("array size member '{w}' must not be an array")))
                        }
                        Some(m) if !matches!(m.ty, TypeRef::Primitive(p) if p.is_integer()) => {
                            return Err(self.err_at(
                                Some(&t),
                                format!("array size member '{w}' must be an integer type (int8_t, int16_t, int32_t, int64_t)"),
                            ))
                        }
                        Some(_) => dims.push(Dim::Var { member: w }),
                    }
                }
                self.punct(']')?;
            }
            s.members.push(Member {
                name,
                ty: ty.clone(),
                dims,
                line: nt.line,
                comment: comment.take(),
            });
            if !self.try_punct(',') {
                break;
            }
        }
        self.punct(';')?;
        Ok(())
    }
}

fn show(t: &Tok) -> String {
    match t {
        Tok::Word(w) => format!("'{w}'"),
        Tok::Punct(p) => format!("'{p}'"),
        Tok::Comment(_) => "a comment".into(),
    }
}

/// `[A-Za-z_][A-Za-z0-9_]*`
pub fn is_identifier(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(f) if f.is_ascii_alphabetic() || f == '_')
        && c.all(|x| x.is_ascii_alphanumeric() || x == '_')
}

/// Parse the text of one `.lcm` file. `file` is used in error messages.
pub fn parse_str(file: &str, src: &str) -> Result<Vec<StructDef>, ParseError> {
    let toks = lex(file, src)?;
    let mut p = Parser {
        file,
        toks,
        pos: 0,
        package: String::new(),
        pending_comment: Vec::new(),
    };
    p.file()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integers_follow_strtoll() {
        assert_eq!(parse_c_integer("0x10"), Some(16));
        assert_eq!(parse_c_integer("-0x10"), Some(-16));
        assert_eq!(parse_c_integer("010"), Some(8));
        assert_eq!(parse_c_integer("0"), Some(0));
        assert_eq!(parse_c_integer("-9223372036854775808"), Some(i64::MIN));
        assert_eq!(parse_c_integer("9223372036854775808"), None);
        assert_eq!(parse_c_integer("1.5"), None);
        assert_eq!(parse_c_integer("08"), None);
    }

    #[test]
    fn full_language() {
        let src = r#"
            // leading comment
            package a.b; /* block
              comment */
            struct s_t {
                const int8_t A = -1, B = 0x7f; const int64_t C = -9223372036854775808;
                const double D = 1.5e-3, E = -2, F = .5;
                const float G = 3.25;
                int32_t n, m;
                double x[n][3], y[2][m];
                string names[n];
                byte blob[0x4];
                boolean ok;
                c.other_t o;
                local_t l[m];
            }
        "#;
        let v = parse_str("t.lcm", src).unwrap();
        assert_eq!(v.len(), 1);
        let s = &v[0];
        assert_eq!(s.name.full(), "a.b.s_t");
        let c: Vec<_> = s
            .constants
            .iter()
            .map(|c| (c.name.as_str(), c.value))
            .collect();
        assert_eq!(
            c,
            [
                ("A", ConstValue::Int(-1)),
                ("B", ConstValue::Int(127)),
                ("C", ConstValue::Int(i64::MIN)),
                ("D", ConstValue::Float(1.5e-3)),
                ("E", ConstValue::Float(-2.0)),
                ("F", ConstValue::Float(0.5)),
                ("G", ConstValue::Float(3.25)),
            ]
        );
        let names: Vec<_> = s.members.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(names, ["n", "m", "x", "y", "names", "blob", "ok", "o", "l"]);
        assert_eq!(s.members[3].dims[1], Dim::Var { member: "m".into() });
        assert_eq!(
            s.members[5].dims[0],
            Dim::Const {
                size: 4,
                raw: "0x4".into()
            }
        );
        assert_eq!(
            s.members[7].ty,
            TypeRef::Struct(TypeName::parse("c.other_t", ""))
        );
        assert_eq!(
            s.members[8].ty,
            TypeRef::Struct(TypeName::parse("a.b.local_t", ""))
        );
        assert_eq!(s.members[2].line, 10);
    }

    fn err(src: &str) -> String {
        parse_str("bad.lcm", src).unwrap_err().to_string()
    }

    #[test]
    fn errors_name_file_and_line() {
        let e = err("package p;\nstruct t {\n  double x[n];\n}\n");
        assert!(e.starts_with("bad.lcm:3:"), "{e}");
        assert!(e.contains("unknown array size member 'n'"), "{e}");
        let e = err("struct t {\n double n;\n double x[n];\n}");
        assert!(e.contains("must be an integer type"), "{e}");
        let e = err("struct t {\n int8_t a;\n int8_t a;\n}");
        assert!(
            e.contains("bad.lcm:3:") && e.contains("duplicate member"),
            "{e}"
        );
        let e = err("struct t {\n const int8_t A = 300;\n}");
        assert!(e.contains("out of range for int8_t"), "{e}");
        let e = err("struct t {\n const string A = 3;\n}");
        assert!(e.contains("invalid type for const"), "{e}");
        let e = err("struct t {\n double x[0];\n}");
        assert!(e.contains("> 0"), "{e}");
        let e = err("struct t {\n double x\n}");
        assert!(e.contains("bad.lcm:3:1: expected ';'"), "{e}");
        let e = err("struct t {\n int x;\n}");
        assert!(e.contains("not an LCM type"), "{e}");
        let e = err("struct t { /* open ");
        assert!(e.contains("unterminated"), "{e}");
        let e = err("struct t {\n int32_t n[2];\n double x[n];\n}");
        assert!(e.contains("must not be an array"), "{e}");
        let e = err("struct t {\n double x;");
        assert!(e.contains("end of file"), "{e}");
    }
}
