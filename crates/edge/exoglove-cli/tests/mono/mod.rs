//! Compiling a Unity component of `examples/clients/unity` with a C#
//! harness under Mono, against the Unity stubs, for the Unity tests
//! (`mod mono;` in each).

use std::path::{Path, PathBuf};
use std::process::Command;

/// Writes `harness` (C# source) to `dir`, compiles it with `component` (a
/// file of `examples/clients/unity`) and the Unity stubs, warnings as
/// errors, and returns the path of the program; panics with the compiler's
/// output when it fails.
pub fn compile_harness(dir: &Path, component: &str, harness: &str) -> PathBuf {
    let src = dir.join("Harness.cs");
    std::fs::write(&src, harness).expect("write the harness");
    let exe = dir.join("harness.exe");
    let unity = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../examples/clients/unity");
    let out = Command::new("mcs")
        .args(["-nologo", "-warnaserror+", "-warn:4"])
        .arg(format!("-out:{}", exe.display()))
        .arg(unity.join(component))
        .arg(unity.join("test-stubs/UnityStubs.cs"))
        .arg(&src)
        .output()
        .expect("mcs (apt-get install -y mono-mcs)");
    assert!(
        out.status.success(),
        "mcs: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    exe
}
