//! Puts memory.x (and an empty device.x) where cortex-m-rt's link.x finds them.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::copy("memory.x", out.join("memory.x")).expect("copy memory.x");
    // cortex-m-rt's `device` feature includes a device.x naming the interrupt handlers; the
    // replay enables no interrupt, so it names none (see `__INTERRUPTS` in main.rs).
    fs::write(out.join("device.x"), "/* no device interrupts used */\n").expect("write device.x");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
}
