//! The C header read as declarations: one parser for the header checks (`header.rs`) and the
//! boundary tests (`boundary_*.rs`). A function returns a status, static text or a struct by
//! value; anything else is reported as `Returns::Other` for the tests to refuse.

use std::collections::BTreeMap;

/// The header as compiled into the test (no file access: the boundary tests run under Miri).
pub const HEADER: &str = include_str!("../../../include/shearcell.h");

/// Header lines without comments and preprocessor lines.
pub fn code_lines(text: &str) -> Vec<String> {
    let mut out = String::new();
    let mut rest = text;
    while let Some(start) = rest.find("/*") {
        out.push_str(&rest[..start]);
        let end = rest[start..].find("*/").expect("closed comment") + start + 2;
        rest = &rest[end..];
    }
    out.push_str(rest);
    out.lines()
        .map(|l| l.split("//").next().unwrap().trim().to_string())
        .filter(|l| !l.is_empty() && !l.starts_with('#') && l != "extern \"C\" {")
        .collect()
}

/// A parameter: its type as written (whitespace normalised) and its name.
#[derive(Debug, Clone)]
pub struct CParam {
    pub ty: String,
    pub name: String,
}

/// What a function gives back.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Returns {
    /// A `ShearcellStatus`; outputs go through pointer arguments.
    Status,
    /// `const char *`: static text (`shearcell_status_string`).
    StaticText,
    /// A struct by value (a getter that cannot fail): the struct's name.
    Value(String),
    /// Anything else, as written.
    Other(String),
}

/// A declared function.
#[derive(Debug, Clone)]
pub struct CFunction {
    /// The return type as written (`ShearcellStatus`, `const char *`, `struct ShearcellCellDef`).
    pub ret: String,
    pub params: Vec<CParam>,
    /// Declared with the export macro `SHEARCELL_API`.
    pub exported: bool,
}

impl CFunction {
    /// The kind of the return type.
    pub fn returns(&self) -> Returns {
        let ret = self.ret.split_whitespace().collect::<Vec<_>>().join(" ");
        match ret.as_str() {
            "ShearcellStatus" => Returns::Status,
            "const char *" | "const char*" => Returns::StaticText,
            other => match other.strip_prefix("struct ") {
                Some(name)
                    if name.starts_with("Shearcell")
                        && name.chars().all(|c| c.is_ascii_alphanumeric()) =>
                {
                    Returns::Value(name.to_string())
                }
                _ => Returns::Other(other.to_string()),
            },
        }
    }

    /// Whether the first argument is a cell handle (`ShearcellCell *`, const or not).
    pub fn takes_cell_handle(&self) -> bool {
        self.params.first().is_some_and(|p| {
            matches!(
                p.ty.as_str(),
                "struct ShearcellCell *" | "const struct ShearcellCell *"
            )
        })
    }
}

/// Every function `h` declares, by name.
pub fn c_functions(h: &str) -> BTreeMap<String, CFunction> {
    let code = code_lines(h).join(" ");
    let mut out = BTreeMap::new();
    for stmt in code.split(';') {
        let stmt = stmt.trim();
        let stmt = stmt.rsplit('}').next().unwrap().trim();
        if stmt.starts_with("typedef") || !stmt.contains('(') || stmt.starts_with("enum") {
            continue;
        }
        let open = stmt.find('(').unwrap();
        let head = stmt[..open].trim();
        let name = head.rsplit([' ', '*']).next().unwrap().to_string();
        if !name.starts_with("shearcell_") {
            continue;
        }
        let ret = head[..head.len() - name.len()].trim();
        let (exported, ret) = match ret.strip_prefix("SHEARCELL_API ") {
            Some(r) => (true, r.trim().to_string()),
            None => (false, ret.to_string()),
        };
        let inner = &stmt[open + 1..stmt.rfind(')').unwrap()];
        let params = inner
            .split(',')
            .map(|p| p.trim())
            .filter(|p| !p.is_empty() && *p != "void")
            .map(|p| {
                let pname = p.rsplit([' ', '*']).next().unwrap().to_string();
                CParam {
                    ty: p[..p.len() - pname.len()]
                        .split_whitespace()
                        .collect::<Vec<_>>()
                        .join(" "),
                    name: pname,
                }
            })
            .collect();
        out.insert(
            name,
            CFunction {
                ret,
                params,
                exported,
            },
        );
    }
    out
}

/// Every function of `include/shearcell.h`, by name.
pub fn header_functions() -> BTreeMap<String, CFunction> {
    c_functions(HEADER)
}
