//! Builds the libfreenect2 shim (`freenect2/shim.cpp`) with feature `freenect2`; without it this does nothing.
//!
//! libfreenect2 is found through pkg-config (`freenect2.pc`; set `PKG_CONFIG_PATH` for a non-system prefix) or at
//! `FREENECT2_DIR` (`include/` + `lib/`). With `SUNLIT_FREENECT2_STANDIN=1` the shim is linked against Sunlit's
//! stand-in (`freenect2/standin/`, a fake device for tests) instead, and `cfg(sunlit_freenect2_standin)` is set.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(sunlit_freenect2_standin)");
    #[cfg(feature = "freenect2")]
    freenect2::build();
}

#[cfg(feature = "freenect2")]
mod freenect2 {
    use std::path::PathBuf;

    pub fn build() {
        println!("cargo::rerun-if-changed=freenect2");
        println!("cargo::rerun-if-env-changed=SUNLIT_FREENECT2_STANDIN");
        println!("cargo::rerun-if-env-changed=FREENECT2_DIR");
        let mut shim = cc::Build::new();
        shim.cpp(true)
            .std("c++11")
            .file("freenect2/shim.cpp")
            .warnings(true);
        let standin = std::env::var("SUNLIT_FREENECT2_STANDIN").is_ok_and(|v| v == "1");
        // libfreenect2's link lines come after the shim's, so an `--as-needed` linker keeps it
        let mut link = Vec::new();
        if standin {
            println!("cargo::rustc-cfg=sunlit_freenect2_standin");
            shim.include("freenect2/standin/include")
                .file("freenect2/standin/standin.cpp");
        } else if let Some(dir) = std::env::var_os("FREENECT2_DIR") {
            let dir = PathBuf::from(dir);
            shim.include(dir.join("include"));
            link.push(format!(
                "rustc-link-search=native={}",
                dir.join("lib").display()
            ));
            link.push("rustc-link-lib=freenect2".to_string());
        } else {
            match pkg_config::Config::new()
                .atleast_version("0.2")
                .cargo_metadata(false)
                .probe("freenect2")
            {
                Ok(lib) => {
                    for p in &lib.include_paths {
                        shim.include(p);
                    }
                    for p in &lib.link_paths {
                        link.push(format!("rustc-link-search=native={}", p.display()));
                    }
                    for l in &lib.libs {
                        link.push(format!("rustc-link-lib={l}"));
                    }
                }
                Err(e) => {
                    // a message, not a panic's backtrace
                    eprintln!(
                        "error: feature `freenect2` needs libfreenect2, which is not packaged in Debian: build it \
                         (README \"Live Kinect v2\", scripts/build-libfreenect2.sh), then set \
                         PKG_CONFIG_PATH=PREFIX/lib/pkgconfig or FREENECT2_DIR=PREFIX.\npkg-config: {e}"
                    );
                    std::process::exit(1);
                }
            }
        }
        shim.compile("sunlit_freenect2_shim");
        for l in link {
            println!("cargo::{l}");
        }
    }
}
