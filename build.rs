//! Probes the native libraries of the enabled backends with pkg-config,
//! records their versions for reports (`OPTCON_BUILD_<LIB>_VERSION`), and
//! fails with the exact install command when an enabled one is missing.
//! Offline: nothing is downloaded or compiled here. (Linking is done by the
//! `*-sys` crates.)

struct Native {
    feature: &'static str,
    pkg: &'static str,
    env: &'static str,
    debian: &'static str,
}

const NATIVE: &[Native] = &[
    Native {
        feature: "CARGO_FEATURE_IPOPT",
        pkg: "ipopt",
        env: "OPTCON_BUILD_IPOPT_VERSION",
        debian: "coinor-libipopt-dev",
    },
    Native {
        feature: "CARGO_FEATURE_NLOPT",
        pkg: "nlopt",
        env: "OPTCON_BUILD_NLOPT_VERSION",
        debian: "libnlopt-dev",
    },
];

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=PKG_CONFIG_PATH");
    println!("cargo:rerun-if-env-changed=IPOPT_DIR");
    println!("cargo:rerun-if-env-changed=NLOPT_DIR");
    let mut missing = Vec::new();
    for lib in NATIVE {
        let enabled = std::env::var_os(lib.feature).is_some();
        match pkg_config::Config::new()
            .cargo_metadata(false)
            .env_metadata(false)
            .probe(lib.pkg)
        {
            Ok(found) => println!("cargo:rustc-env={}={}", lib.env, found.version),
            Err(e) => {
                println!("cargo:rustc-env={}=not found", lib.env);
                // IPOPT_DIR is the documented way around pkg-config for Ipopt.
                let overridden = (lib.pkg == "ipopt" && std::env::var_os("IPOPT_DIR").is_some())
                    || (lib.pkg == "nlopt" && std::env::var_os("NLOPT_DIR").is_some());
                if enabled && !overridden {
                    let first = e.to_string().lines().next().unwrap_or_default().to_string();
                    missing.push(format!(
                        "  {} (pkg-config {}): {first}",
                        lib.debian, lib.pkg
                    ));
                }
            }
        }
    }
    if !missing.is_empty() {
        let packages: Vec<&str> = NATIVE.iter().map(|n| n.debian).collect();
        panic!(
            "optcon: native libraries of enabled backends are missing:\n{}\n\
             Install them with:\n  sudo apt-get install build-essential pkg-config libclang-dev {}\n\
             or build without those backends (cargo build --no-default-features).",
            missing.join("\n"),
            packages.join(" ")
        );
    }
}
