//! Puts memory.x where the linker finds it, and rebuilds when the
//! embedded recording changes (SIANA_RECORDING, written by
//! scripts/mcu_recording.py).
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap());
    fs::copy("memory.x", out.join("memory.x")).unwrap();
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-env-changed=SIANA_RECORDING");
    if let Some(p) = env::var_os("SIANA_RECORDING") {
        println!("cargo:rerun-if-changed={}", PathBuf::from(p).display());
    }
}
