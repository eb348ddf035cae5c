//! Finds the native solver libraries with `pkg-config`.
//!
//! For each enabled native backend (features `ipopt` and `nlopt`) this script asks pkg-config for
//! the library. When found, it links it and sets `cfg(has_ipopt)` / `cfg(has_nlopt)`; when not, it
//! prints a warning naming the Debian package, and the backend reports itself as
//! `Availability::LibraryMissing` at run time instead of failing the whole build. Nothing is
//! downloaded and no bindings are generated: the declarations are written by hand in
//! `src/ipopt/ffi.rs` and `src/nlopt/ffi.rs`.

use std::env;

/// One native library: pkg-config module, library to link, Debian package, cfg to set.
struct Native {
    feature: &'static str,
    module: &'static str,
    lib: &'static str,
    package: &'static str,
    cfg: &'static str,
}

const NATIVES: [Native; 2] = [
    Native {
        feature: "CARGO_FEATURE_IPOPT",
        module: "ipopt",
        lib: "ipopt",
        package: "coinor-libipopt-dev",
        cfg: "has_ipopt",
    },
    Native {
        feature: "CARGO_FEATURE_NLOPT",
        module: "nlopt",
        lib: "nlopt",
        package: "libnlopt-dev",
        cfg: "has_nlopt",
    },
];

fn main() {
    println!("cargo::rerun-if-changed=build.rs");
    for var in [
        "PKG_CONFIG",
        "PKG_CONFIG_PATH",
        "PKG_CONFIG_LIBDIR",
        "PKG_CONFIG_SYSROOT_DIR",
    ] {
        println!("cargo::rerun-if-env-changed={var}");
    }
    for native in &NATIVES {
        println!("cargo::rustc-check-cfg=cfg({})", native.cfg);
        println!(
            "cargo::rustc-env=BACKENDS_{}_PACKAGE={}",
            native.module.to_uppercase(),
            native.package
        );
        if env::var_os(native.feature).is_none() {
            continue;
        }
        // Only the library itself is linked: Debian's ipopt.pc also lists `-llapack -lblas`,
        // whose development links are not installed by coinor-libipopt-dev; libipopt.so records
        // its own dependencies, so they are not needed here.
        match pkg_config::Config::new()
            .cargo_metadata(false)
            .probe(native.module)
        {
            Ok(lib) => {
                for dir in &lib.link_paths {
                    println!("cargo::rustc-link-search=native={}", dir.display());
                }
                println!("cargo::rustc-link-lib=dylib={}", native.lib);
                println!("cargo::rustc-cfg={}", native.cfg);
                println!(
                    "cargo::rustc-env=BACKENDS_{}_VERSION={}",
                    native.module.to_uppercase(),
                    lib.version
                );
            }
            Err(err) => {
                let why: String = err
                    .to_string()
                    .split_whitespace()
                    .collect::<Vec<_>>()
                    .join(" ")
                    .chars()
                    .take(160)
                    .collect();
                println!(
                    "cargo::warning=pkg-config found no `{}` ({why}): the {} backend is \
                     built as unavailable; install the Debian package `{}` \
                     (scripts/setup.sh does) and rebuild",
                    native.module, native.module, native.package
                );
            }
        }
    }
}
