//! The generated header and the Fortran module:
//!
//! - `include/shearcell.h` is what cbindgen generates from this crate now (stale = failure;
//!   `SHEARCELL_UPDATE_HEADER=1` rewrites it);
//! - it compiles as strict C99 and C++11 and exposes nothing of the kernel crate;
//! - `include/shearcell.f90` covers every function, struct and constant of the header with
//!   matching argument passing, field order and types, and its derived types have the C
//!   layout (sizes and field offsets from a C and a Fortran program agree, and the sizes
//!   equal Rust's);
//! - the pkg-config file links a program with one line.

mod common;

use common::header::{CParam, Returns, c_functions, code_lines};
use common::*;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Command;

fn header_text() -> String {
    std::fs::read_to_string(include_dir().join("shearcell.h")).expect("read include/shearcell.h")
}

fn module_text() -> String {
    std::fs::read_to_string(include_dir().join("shearcell.f90"))
        .expect("read include/shearcell.f90")
}

// ----- cbindgen ----------------------------------------------------------------------------

#[test]
#[cfg_attr(miri, ignore = "runs cargo metadata")]
fn header_is_what_cbindgen_generates() {
    let crate_dir = env!("CARGO_MANIFEST_DIR");
    let config = cbindgen::Config::from_file(Path::new(crate_dir).join("cbindgen.toml"))
        .expect("read cbindgen.toml");
    let bindings = cbindgen::Builder::new()
        .with_crate(crate_dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header");
    let fresh = Path::new(env!("CARGO_TARGET_TMPDIR")).join("shearcell.h");
    bindings.write_to_file(&fresh);
    let generated = std::fs::read_to_string(&fresh).unwrap();
    let committed_path = include_dir().join("shearcell.h");
    if std::env::var_os("SHEARCELL_UPDATE_HEADER").is_some() {
        std::fs::write(&committed_path, &generated).unwrap();
        return;
    }
    let committed = header_text();
    if generated != committed {
        let line = generated
            .lines()
            .zip(committed.lines())
            .position(|(a, b)| a != b)
            .unwrap_or_else(|| generated.lines().count().min(committed.lines().count()));
        panic!(
            "include/shearcell.h is stale (first difference at line {}):\n  generated: {:?}\n  committed: {:?}\n\
             regenerate: cbindgen --config ffi/cbindgen.toml --crate shearcell-ffi --output \
             include/shearcell.h  (or SHEARCELL_UPDATE_HEADER=1 cargo test -p shearcell-ffi --test header)",
            line + 1,
            generated.lines().nth(line),
            committed.lines().nth(line)
        );
    }
}

#[test]
#[cfg_attr(miri, ignore = "spawns compilers")]
fn header_compiles_as_strict_c99_and_cpp11() {
    let dir = scratch("header_compile");
    let c = dir.join("check.c");
    std::fs::write(
        &c,
        "#include \"shearcell.h\"\n#include \"shearcell.h\" /* include guard */\n\
         int main(void) { ShearcellStatus s = SHEARCELL_STATUS_OK; return (int)s; }\n",
    )
    .unwrap();
    compile_object(&c, &dir.join("check_c.o"), false, "c99");
    compile_object(&c, &dir.join("check_c11.o"), false, "c11");
    let cpp = dir.join("check.cpp");
    std::fs::write(
        &cpp,
        "#include \"shearcell.h\"\n\
         int main() { ShearcellStatus s = SHEARCELL_STATUS_OK; return static_cast<int>(s); }\n",
    )
    .unwrap();
    compile_object(&cpp, &dir.join("check_cpp.o"), true, "c++11");
    compile_object(&cpp, &dir.join("check_cpp17.o"), true, "c++17");
}

#[test]
#[cfg_attr(miri, ignore = "text parsing only: nothing for Miri to check")]
fn header_exposes_only_ffi_types() {
    let h = header_text();
    for kernel_name in [
        "DVec3",
        "DMat3",
        "DQuat",
        "Heap",
        "ShearCell<",
        "Option<",
        "glam",
    ] {
        assert!(
            !h.contains(kernel_name),
            "the header mentions {kernel_name}"
        );
    }
    for line in code_lines(&h) {
        if let Some(name) = line.strip_prefix("typedef struct ") {
            let name = name.split_whitespace().next().unwrap();
            assert!(name.starts_with("Shearcell"), "unprefixed type {name}");
        }
    }
}

#[test]
#[cfg_attr(miri, ignore = "text parsing only: nothing for Miri to check")]
fn header_reads_one_doc_line_per_call_and_exports_every_function() {
    let h = header_text();
    let lines: Vec<&str> = h.lines().collect();
    let mut problems = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let t = line.trim_start();
        if t.starts_with("///") && (line.len() > 100 || !t.ends_with('.')) {
            problems.push(format!(
                "line {}: a doc line is a whole sentence within 100 columns: {line:?}",
                i + 1
            ));
        }
        if t.starts_with("SHEARCELL_API") {
            let doc = (0..i)
                .rev()
                .take_while(|&k| lines[k].starts_with("///"))
                .count();
            if doc != 1 {
                problems.push(format!("line {}: {doc} doc lines above {line:?}", i + 1));
            }
        }
        if t.contains("# Safety") {
            problems.push(format!("line {}: a per-call safety section", i + 1));
        }
    }
    let functions = c_functions(&h);
    for (name, f) in &functions {
        if !f.exported {
            problems.push(format!("{name} lacks SHEARCELL_API"));
        }
    }
    assert!(
        h.contains("define SHEARCELL_API") && h.contains("Rules for every call"),
        "the preamble defines the export macro and states the rules"
    );
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

// ----- parsing the header ------------------------------------------------------------------

#[derive(Debug, Clone, PartialEq)]
struct CField {
    ty: String,
    name: String,
    len: Option<String>,
}

fn c_structs(h: &str) -> BTreeMap<String, Vec<CField>> {
    let lines = code_lines(h);
    let mut out = BTreeMap::new();
    let mut current: Option<(String, Vec<CField>)> = None;
    for line in lines {
        if let Some(rest) = line.strip_prefix("typedef struct ") {
            if rest.ends_with('{') {
                let name = rest.trim_end_matches('{').trim().to_string();
                current = Some((name, Vec::new()));
            }
            continue;
        }
        if let Some((name, fields)) = current.as_mut() {
            if line.starts_with('}') {
                out.insert(name.clone(), std::mem::take(fields));
                current = None;
                continue;
            }
            let decl = line.trim_end_matches(';');
            let (decl, len) = match decl.find('[') {
                Some(i) => (
                    &decl[..i],
                    Some(decl[i + 1..decl.len() - 1].trim().to_string()),
                ),
                None => (decl, None),
            };
            let last = decl.split_whitespace().last().unwrap();
            let fname = last.trim_start_matches('*').to_string();
            // `void *user`: the stars belong to the type.
            let ty = format!(
                "{}{}",
                decl[..decl.len() - last.len()].trim(),
                "*".repeat(last.len() - fname.len())
            )
            .replace(" *", "*")
            .replace('*', " *");
            fields.push(CField {
                ty,
                name: fname,
                len,
            });
        }
    }
    out
}

/// `#define`s and enum constants with their values.
fn c_constants(h: &str) -> BTreeMap<String, i64> {
    let mut out = BTreeMap::new();
    for line in h.lines().map(str::trim) {
        if let Some(rest) = line.strip_prefix("#define ") {
            let mut parts = rest.split_whitespace();
            let name = parts.next().unwrap();
            if let Some(Ok(v)) = parts.next().map(str::parse::<i64>) {
                out.insert(name.to_string(), v);
            }
        } else if line.starts_with("SHEARCELL_") && line.contains(" = ") {
            let (name, value) = line.trim_end_matches(',').split_once(" = ").unwrap();
            out.insert(name.to_string(), value.parse().unwrap());
        }
    }
    out
}

// ----- parsing the Fortran module ----------------------------------------------------------

#[derive(Debug, Clone)]
struct FDecl {
    spec: String,
    attrs: Vec<String>,
    name: String,
    dims: Option<String>,
}

#[derive(Debug)]
struct FInterface {
    bind_name: String,
    args: Vec<String>,
    result: String,
    decls: BTreeMap<String, FDecl>,
}

/// Free-form source lines with comments stripped and `&` continuations joined.
fn fortran_lines(text: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut pending = String::new();
    for raw in text.lines() {
        let line = raw.split('!').next().unwrap().trim();
        if line.is_empty() {
            continue;
        }
        if let Some(body) = line.strip_suffix('&') {
            pending.push_str(body.trim());
            pending.push(' ');
            continue;
        }
        pending.push_str(line);
        out.push(std::mem::take(&mut pending));
    }
    out
}

/// `spec, attr, attr :: name(dims)`.
fn fortran_decl(line: &str) -> Option<FDecl> {
    let (left, right) = line.split_once("::")?;
    // Split the left side on commas outside parentheses.
    let mut parts = Vec::new();
    let mut depth = 0;
    let mut cur = String::new();
    for ch in left.chars() {
        match ch {
            '(' => depth += 1,
            ')' => depth -= 1,
            _ => {}
        }
        if ch == ',' && depth == 0 {
            parts.push(cur.trim().to_string());
            cur.clear();
        } else {
            cur.push(ch);
        }
    }
    parts.push(cur.trim().to_string());
    let spec = parts[0].replace(' ', "").to_lowercase();
    let attrs = parts[1..]
        .iter()
        .map(|a| a.replace(' ', "").to_lowercase())
        .collect();
    let right = right.trim();
    let right = right.split('=').next().unwrap().trim();
    let (name, dims) = match right.find('(') {
        Some(i) => (
            right[..i].trim().to_string(),
            Some(right[i + 1..right.len() - 1].trim().to_string()),
        ),
        None => (right.to_string(), None),
    };
    Some(FDecl {
        spec,
        attrs,
        name: name.to_lowercase(),
        dims,
    })
}

fn fortran_interfaces(text: &str) -> BTreeMap<String, FInterface> {
    let mut out = BTreeMap::new();
    let mut current: Option<FInterface> = None;
    for line in fortran_lines(text) {
        let lower = line.to_lowercase();
        if lower.starts_with("function ") && lower.contains("bind(c") {
            let open = line.find('(').unwrap();
            let close = line[open..].find(')').unwrap() + open;
            let args = line[open + 1..close]
                .split(',')
                .map(|a| a.trim().to_lowercase())
                .filter(|a| !a.is_empty())
                .collect();
            let bind_name = line
                .split("name=\"")
                .nth(1)
                .and_then(|s| s.split('"').next())
                .expect("bind(c, name=...)")
                .to_string();
            let result = lower
                .split("result(")
                .nth(1)
                .and_then(|s| s.split(')').next())
                .expect("result(...)")
                .trim()
                .to_string();
            current = Some(FInterface {
                bind_name,
                args,
                result,
                decls: BTreeMap::new(),
            });
            continue;
        }
        if lower.starts_with("end function") {
            if let Some(f) = current.take() {
                out.insert(f.bind_name.clone(), f);
            }
            continue;
        }
        if let Some(f) = current.as_mut() {
            if lower.starts_with("import") {
                continue;
            }
            if let Some(d) = fortran_decl(&line) {
                f.decls.insert(d.name.clone(), d);
            }
        }
    }
    out
}

fn fortran_types(text: &str) -> BTreeMap<String, Vec<FDecl>> {
    let mut out = BTreeMap::new();
    let mut current: Option<(String, Vec<FDecl>)> = None;
    for line in fortran_lines(text) {
        let lower = line.to_lowercase();
        if lower.starts_with("type, bind(c) ::") || lower.starts_with("type,bind(c)::") {
            let name = line.split("::").nth(1).unwrap().trim().to_string();
            current = Some((name, Vec::new()));
            continue;
        }
        if lower.starts_with("end type") {
            if let Some((name, fields)) = current.take() {
                out.insert(name, fields);
            }
            continue;
        }
        if let Some((_, fields)) = current.as_mut() {
            fields.push(fortran_decl(&line).expect("field declaration"));
        }
    }
    out
}

fn fortran_parameters(text: &str) -> BTreeMap<String, i64> {
    let mut out = BTreeMap::new();
    for line in fortran_lines(text) {
        let lower = line.to_lowercase();
        if lower.contains(", parameter ::") {
            let (_, rhs) = line.split_once("::").unwrap();
            let (name, value) = rhs.split_once('=').unwrap();
            let value = value.trim().split('_').next().unwrap();
            out.insert(name.trim().to_string(), value.parse().unwrap());
        }
    }
    out
}

// ----- the coverage check ------------------------------------------------------------------

/// The Fortran spelling of a C scalar type.
fn fortran_kind(c: &str) -> Option<&'static str> {
    Some(match c {
        "double" => "real(c_double)",
        "size_t" => "integer(c_size_t)",
        "uint32_t" | "int32_t" => "integer(c_int32_t)",
        "uint64_t" => "integer(c_int64_t)",
        "uint8_t" => "integer(c_int8_t)",
        "char" => "character(kind=c_char)",
        // Pointers held in structs (a host's callback and its context).
        "void *" => "type(c_ptr)",
        "ShearcellRunFn" | "ShearcellTaskFn" => "type(c_funptr)",
        _ => return None,
    })
}

/// C arguments that may be NULL (they are `optional` in Fortran).
const NULLABLE: [(&str, &str); 29] = [
    ("shearcell_pair_sphere_sphere_batch", "bad_index"),
    ("shearcell_pair_shape_pair_batch", "bad_index"),
    ("shearcell_cell_positions", "out"),
    ("shearcell_cell_velocities", "out"),
    ("shearcell_cell_angular_velocities", "out"),
    ("shearcell_cell_orientations", "out"),
    ("shearcell_cell_radii", "out"),
    ("shearcell_cell_masses", "out"),
    ("shearcell_cell_principal_inertias", "out"),
    ("shearcell_cell_shape_ids", "out"),
    ("shearcell_cell_shape_vertices", "out"),
    ("shearcell_cell_contacts", "out"),
    ("shearcell_continuum_profile", "out"),
    ("shearcell_continuum_face_velocities", "u_x"),
    ("shearcell_continuum_face_velocities", "u_z"),
    ("shearcell_pair_params_create", "message"),
    ("shearcell_pair_shape_create_regular", "message"),
    ("shearcell_pair_shape_create_convex", "frame"),
    ("shearcell_pair_shape_create_convex", "message"),
    ("shearcell_continuum_create", "message"),
    ("shearcell_continuum_step", "steps_done"),
    ("shearcell_cell_step_parallel", "steps_done"),
    ("shearcell_cell_protocol_step_parallel", "steps_done"),
    ("shearcell_cell_add_convex_shape", "frame"),
    ("shearcell_cell_create", "message"),
    ("shearcell_cell_create_scenario", "protocol"),
    ("shearcell_cell_create_scenario", "message"),
    ("shearcell_cell_protocol_step", "steps_done"),
    ("shearcell_cell_step", "steps_done"),
];

fn check_argument(func: &str, p: &CParam, d: &FDecl) -> Result<(), String> {
    let has = |a: &str| d.attrs.iter().any(|x| x == a);
    // An array of const handles (`const T *const *`) is an array of c_ptr like `T **`.
    let ty = p.ty.replace("struct ", "").replace("*const *", "**");
    let is_const = ty.starts_with("const ");
    let base = ty.trim_start_matches("const ").trim_end_matches('*').trim();
    let stars = ty.matches('*').count();
    let nullable = NULLABLE.contains(&(func, p.name.as_str()));
    if has("optional") != nullable {
        return Err(format!(
            "{}: optional in Fortran = {}, nullable in C = {nullable}",
            p.name,
            has("optional")
        ));
    }
    if matches!(
        base,
        "ShearcellCell" | "ShearcellContinuum" | "ShearcellPairParams" | "ShearcellPairShape"
    ) {
        return match stars {
            1 if d.spec == "type(c_ptr)" && has("value") => Ok(()),
            2 if d.spec == "type(c_ptr)" && !has("value") => Ok(()),
            _ => Err(format!("{}: handle {ty} as {d:?}", p.name)),
        };
    }
    if stars == 0 && base.starts_with("Shearcell") {
        // A small struct by value (ShearcellVec3).
        let want = format!("type({})", base.to_lowercase());
        return if d.spec.to_lowercase() == want && has("value") && !has("intent(in)") {
            Ok(())
        } else {
            Err(format!("{}: {ty} by value, Fortran {d:?}", p.name))
        };
    }
    if stars == 0 {
        let want = fortran_kind(base).ok_or_else(|| format!("{}: unknown type {ty}", p.name))?;
        return if d.spec == want && has("value") {
            Ok(())
        } else {
            Err(format!("{}: {ty} by value, Fortran {d:?}", p.name))
        };
    }
    let want = match fortran_kind(base) {
        Some(k) => k.to_string(),
        None => format!("type({})", base.to_lowercase()),
    };
    if d.spec.to_lowercase() != want || has("value") {
        return Err(format!("{}: {ty} by reference, Fortran {d:?}", p.name));
    }
    let intent_in = has("intent(in)");
    if is_const != intent_in {
        return Err(format!(
            "{}: const = {is_const} but intent(in) = {intent_in}",
            p.name
        ));
    }
    Ok(())
}

#[test]
#[cfg_attr(miri, ignore = "text parsing only: nothing for Miri to check")]
fn fortran_module_covers_every_function_with_matching_arguments() {
    let h = header_text();
    let functions = c_functions(&h);
    assert!(
        functions.len() >= 50,
        "parsed {} functions",
        functions.len()
    );
    let interfaces = fortran_interfaces(&module_text());
    let mut problems = Vec::new();
    for (name, f) in &functions {
        let Some(i) = interfaces.get(name) else {
            problems.push(format!("{name}: no Fortran interface"));
            continue;
        };
        let c_names: Vec<String> = f.params.iter().map(|p| p.name.to_lowercase()).collect();
        if c_names != i.args {
            problems.push(format!(
                "{name}: arguments {c_names:?} vs Fortran {:?}",
                i.args
            ));
            continue;
        }
        let ret = i.decls.get(&i.result);
        let ret_ok = match f.returns() {
            Returns::Status => ret.is_some_and(|d| d.spec == "integer(c_int32_t)"),
            Returns::StaticText => ret.is_some_and(|d| d.spec == "type(c_ptr)"),
            // A struct by value: the bind(c) derived type as the function result.
            Returns::Value(ty) => ret.is_some_and(|d| {
                d.spec == format!("type({})", ty.to_lowercase()) && d.attrs.is_empty()
            }),
            Returns::Other(other) => {
                problems.push(format!("{name}: unexpected return type {other}"));
                false
            }
        };
        if !ret_ok {
            problems.push(format!("{name}: result {:?} for C {}", ret, f.ret));
        }
        for p in &f.params {
            match i.decls.get(&p.name.to_lowercase()) {
                None => problems.push(format!("{name}: {} is not declared", p.name)),
                Some(d) => {
                    if let Err(e) = check_argument(name, p, d) {
                        problems.push(format!("{name}: {e}"));
                    }
                }
            }
        }
    }
    for name in interfaces.keys() {
        if !functions.contains_key(name) {
            problems.push(format!("{name}: Fortran interface without a C function"));
        }
    }
    assert!(
        problems.is_empty(),
        "Fortran module vs header:\n{}",
        problems.join("\n")
    );
}

#[test]
#[cfg_attr(miri, ignore = "text parsing only: nothing for Miri to check")]
fn fortran_types_mirror_every_struct_field_by_field() {
    let h = header_text();
    let structs = c_structs(&h);
    assert!(structs.len() >= 12, "parsed {} structs", structs.len());
    let types = fortran_types(&module_text());
    let mut problems = Vec::new();
    for (name, fields) in &structs {
        let Some(ftype) = types.get(name) else {
            problems.push(format!("{name}: no bind(c) type"));
            continue;
        };
        if fields.len() != ftype.len() {
            problems.push(format!(
                "{name}: {} fields in C, {} in Fortran",
                fields.len(),
                ftype.len()
            ));
            continue;
        }
        for (c, f) in fields.iter().zip(ftype) {
            let base = c.ty.replace("struct ", "");
            let want = match fortran_kind(&base) {
                Some(k) => k.to_string(),
                None => format!("type({})", base.to_lowercase()),
            };
            if c.name.to_lowercase() != f.name || want != f.spec.to_lowercase() {
                problems.push(format!("{name}.{}: C {} vs Fortran {f:?}", c.name, c.ty));
            }
            if c.len.as_deref().map(str::to_lowercase) != f.dims.as_deref().map(str::to_lowercase) {
                problems.push(format!(
                    "{name}.{}: length {:?} vs Fortran {:?}",
                    c.name, c.len, f.dims
                ));
            }
        }
    }
    for name in types.keys() {
        if !structs.contains_key(name) {
            problems.push(format!("{name}: Fortran type without a C struct"));
        }
    }
    assert!(
        problems.is_empty(),
        "Fortran types vs header:\n{}",
        problems.join("\n")
    );
}

#[test]
#[cfg_attr(miri, ignore = "text parsing only: nothing for Miri to check")]
fn fortran_parameters_carry_every_constant() {
    let h = header_text();
    let constants = c_constants(&h);
    assert!(
        constants.len() >= 40,
        "parsed {} constants",
        constants.len()
    );
    let params = fortran_parameters(&module_text());
    let mut problems = Vec::new();
    for (name, value) in &constants {
        match params.get(name) {
            Some(v) if v == value => {}
            other => problems.push(format!("{name} = {value} in C, {other:?} in Fortran")),
        }
    }
    for name in params.keys() {
        if !constants.contains_key(name) {
            problems.push(format!("{name}: Fortran parameter without a C constant"));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// Size of each FFI struct in Rust (a new struct must be added here).
fn rust_size(name: &str) -> usize {
    use shearcell::*;
    match name {
        "ShearcellCapacity" => size_of::<ShearcellCapacity>(),
        "ShearcellCellDef" => size_of::<ShearcellCellDef>(),
        "ShearcellCellInfo" => size_of::<ShearcellCellInfo>(),
        "ShearcellContactLaw" => size_of::<ShearcellContactLaw>(),
        "ShearcellMeasurement" => size_of::<ShearcellMeasurement>(),
        "ShearcellMessage" => size_of::<ShearcellMessage>(),
        "ShearcellProtocol" => size_of::<ShearcellProtocol>(),
        "ShearcellProtocolState" => size_of::<ShearcellProtocolState>(),
        "ShearcellRegion" => size_of::<ShearcellRegion>(),
        "ShearcellSampleDef" => size_of::<ShearcellSampleDef>(),
        "ShearcellSphereDef" => size_of::<ShearcellSphereDef>(),
        "ShearcellVersion" => size_of::<ShearcellVersion>(),
        "ShearcellWallState" => size_of::<ShearcellWallState>(),
        "ShearcellVec3" => size_of::<ShearcellVec3>(),
        "ShearcellPolyhedronDef" => size_of::<ShearcellPolyhedronDef>(),
        "ShearcellBodyFrame" => size_of::<ShearcellBodyFrame>(),
        "ShearcellShapeInfo" => size_of::<ShearcellShapeInfo>(),
        "ShearcellParallelFor" => size_of::<ShearcellParallelFor>(),
        "ShearcellContinuumParams" => size_of::<ShearcellContinuumParams>(),
        "ShearcellContinuumMeasurement" => size_of::<ShearcellContinuumMeasurement>(),
        "ShearcellContinuumRow" => size_of::<ShearcellContinuumRow>(),
        "ShearcellContinuumInfo" => size_of::<ShearcellContinuumInfo>(),
        "ShearcellPairBody" => size_of::<ShearcellPairBody>(),
        "ShearcellPairWall" => size_of::<ShearcellPairWall>(),
        "ShearcellSphereHistory" => size_of::<ShearcellSphereHistory>(),
        "ShearcellShapeHistory" => size_of::<ShearcellShapeHistory>(),
        "ShearcellPairForce" => size_of::<ShearcellPairForce>(),
        "ShearcellContact" => size_of::<ShearcellContact>(),
        other => panic!("add {other} to rust_size in ffi/tests/header.rs"),
    }
}

/// `(struct, field or "", offset or size)` lines printed by a program.
fn layout_lines(out: &str) -> BTreeSet<(String, String, usize)> {
    out.lines()
        .map(|l| {
            let mut p = l.split_whitespace();
            let s = p.next().unwrap().to_string();
            let f = p.next().unwrap().to_string();
            let v = p.next().unwrap().parse().unwrap();
            (s, f.to_lowercase(), v)
        })
        .collect()
}

#[test]
#[cfg_attr(miri, ignore = "spawns compilers")]
fn fortran_and_c_layouts_agree_and_match_rust_sizes() {
    if !have_gfortran() {
        eprintln!(
            "SKIPPED fortran_and_c_layouts_agree_and_match_rust_sizes: gfortran is not installed"
        );
        return;
    }
    let structs = c_structs(&header_text());
    let dir = scratch("layout");
    // C: sizeof and offsetof of every field.
    let mut c = String::from(
        "#include <stddef.h>\n#include <stdio.h>\n#include \"shearcell.h\"\nint main(void) {\n",
    );
    for (name, fields) in &structs {
        c += &format!("    printf(\"{name} - %lu\\n\", (unsigned long)sizeof({name}));\n");
        for f in fields {
            c += &format!(
                "    printf(\"{name} {} %lu\\n\", (unsigned long)offsetof({name}, {}));\n",
                f.name, f.name
            );
        }
    }
    c += "    return 0;\n}\n";
    let c_src = dir.join("layout.c");
    std::fs::write(&c_src, c).unwrap();
    let c_exe = dir.join("layout_c");
    compile(&[c_src], &c_exe, false, "c99", &[]);
    let c_out = run_ok(&mut Command::new(&c_exe), "C layout");
    // Fortran: c_sizeof and c_loc differences of every field.
    let mut f = String::from(
        "program layout\n  use, intrinsic :: iso_c_binding\n  use shearcell\n  implicit none\n",
    );
    for name in structs.keys() {
        f += &format!("  type({name}), target :: v_{name}\n");
    }
    f += "  integer(c_intptr_t) :: base\n";
    for (name, fields) in &structs {
        f += &format!(
            "  write (*, '(a, i0)') '{name} - ', &\n    c_sizeof(v_{name})\n  base = transfer(c_loc(v_{name}), base)\n"
        );
        for field in fields {
            f += &format!(
                "  write (*, '(a, i0)') '{name} {} ', &\n    transfer(c_loc(v_{name}%{}), base) - base\n",
                field.name, field.name
            );
        }
    }
    f += "end program layout\n";
    let f_src = dir.join("layout.f90");
    std::fs::write(&f_src, f).unwrap();
    let f_exe = dir.join("layout_f");
    compile_fortran(&f_src, &f_exe);
    let f_out = run_ok(&mut Command::new(&f_exe), "Fortran layout");
    let c_layout = layout_lines(&c_out);
    let f_layout = layout_lines(&f_out);
    assert_eq!(c_layout, f_layout, "C and Fortran layouts differ");
    for (name, field, value) in &c_layout {
        if field == "-" {
            assert_eq!(*value, rust_size(name), "size of {name}: C vs Rust");
        }
    }
}

// ----- pkg-config ------------------------------------------------------------------------

/// Fill `include/shearcell.pc.in` the way `ffi/install.sh` does.
fn pkg_config_file(prefix: &Path) -> String {
    let template = std::fs::read_to_string(include_dir().join("shearcell.pc.in")).unwrap();
    template
        .replace("@PREFIX@", &prefix.display().to_string())
        .replace("@VERSION@", env!("CARGO_PKG_VERSION"))
}

#[test]
#[cfg_attr(miri, ignore = "spawns pkg-config and a compiler")]
fn pkg_config_links_a_program_with_one_line() {
    if Command::new("pkg-config")
        .arg("--version")
        .output()
        .is_err()
    {
        eprintln!("SKIPPED pkg_config_links_a_program_with_one_line: pkg-config is not installed");
        return;
    }
    let prefix = scratch("pkgconfig_prefix");
    for d in ["lib/pkgconfig", "include"] {
        std::fs::create_dir_all(prefix.join(d)).unwrap();
    }
    std::fs::copy(staticlib(), prefix.join("lib/libshearcell.a")).unwrap();
    std::fs::copy(
        include_dir().join("shearcell.h"),
        prefix.join("include/shearcell.h"),
    )
    .unwrap();
    std::fs::write(
        prefix.join("lib/pkgconfig/shearcell.pc"),
        pkg_config_file(&prefix),
    )
    .unwrap();
    let flags = run_ok(
        Command::new("pkg-config")
            .env("PKG_CONFIG_PATH", prefix.join("lib/pkgconfig"))
            .args(["--cflags", "--libs", "--static", "shearcell"]),
        "pkg-config",
    );
    assert!(flags.contains("-lshearcell"), "{flags}");
    let src = prefix.join("hello.c");
    std::fs::write(
        &src,
        "#include <shearcell.h>\n#include <stdio.h>\n\
         int main(void) { ShearcellVersion v = shearcell_version();\n\
         printf(\"%u.%u.%u\\n\", v.major, v.minor, v.patch); return 0; }\n",
    )
    .unwrap();
    let exe = prefix.join("hello");
    let tool = cc_build(false, &prefix).get_compiler();
    let mut cmd = tool.to_command();
    cmd.arg(&src)
        .arg("-o")
        .arg(&exe)
        .args(flags.split_whitespace());
    run_ok(
        &mut cmd,
        "cc $(pkg-config --cflags --libs --static shearcell)",
    );
    let out = run_ok(&mut Command::new(&exe), "hello");
    assert_eq!(out.trim(), env!("CARGO_PKG_VERSION"));
}
