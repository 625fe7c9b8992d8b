//! Hands the target triple, host triple and optimisation level to the integration tests,
//! which compile the C, C++ and Fortran examples with the `cc` crate (it needs them set
//! explicitly outside a build script).
fn main() {
    for var in ["TARGET", "HOST", "OPT_LEVEL", "PROFILE"] {
        let value = std::env::var(var).unwrap_or_default();
        println!("cargo:rustc-env=SHEARCELL_BUILD_{var}={value}");
    }
    println!("cargo:rerun-if-changed=build.rs");
}
