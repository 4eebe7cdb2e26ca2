//! Output files are written atomically: to a temporary file in the destination folder, then
//! renamed over the destination. A failed run leaves no file behind and never truncates an
//! existing one; writing over an input font is refused.

use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

fn parent_dir(out: &Path) -> PathBuf {
    match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

/// Checks, before any heavy work, that each of `outs` can be written, is none of `inputs`, and
/// names a different file from the other outputs (they need not exist yet).
pub fn check_outputs(outs: &[&Path], inputs: &[&Path]) -> Result<()> {
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    for (k, out) in outs.iter().enumerate() {
        check_output(out, inputs)?;
        if outs[..k]
            .iter()
            .any(|o| abs(o) == abs(out) || same_file(o, out))
        {
            return Err(Error::Output {
                path: out.to_path_buf(),
                reason: "two outputs would be the same file; give each its own path".into(),
            });
        }
    }
    Ok(())
}

/// Checks, before any heavy work, that `out` can be written and is none of `inputs`.
pub fn check_output(out: &Path, inputs: &[&Path]) -> Result<()> {
    let bad = |reason: String| Error::Output {
        path: out.to_path_buf(),
        reason,
    };
    if inputs.iter().any(|i| same_file(out, i)) {
        return Err(Error::OutputIsInput {
            path: out.to_path_buf(),
        });
    }
    if out.is_dir() {
        return Err(bad("it is a folder; give a file name".into()));
    }
    let dir = parent_dir(out);
    if !dir.is_dir() {
        return Err(bad(format!(
            "the folder {} does not exist; create it first",
            dir.display()
        )));
    }
    // Probe that the folder takes a new file (permissions, read-only mounts).
    let probe = temp_path(out);
    std::fs::File::create(&probe).map_err(|e| {
        bad(format!(
            "the folder {} is not writable ({e})",
            dir.display()
        ))
    })?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

fn temp_path(out: &Path) -> PathBuf {
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    parent_dir(out).join(format!(".{name}.zimorph-{}.tmp", std::process::id()))
}

/// Writes `bytes` to `out` atomically.
pub fn write_atomic(out: &Path, bytes: &[u8]) -> Result<()> {
    let bad = |reason: String| Error::Output {
        path: out.to_path_buf(),
        reason,
    };
    let tmp = temp_path(out);
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, out)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(bad(e.to_string()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_missing_folder_and_inputs() {
        let dir = std::env::temp_dir().join(format!("zimorph-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let input = dir.join("in.ttf");
        std::fs::write(&input, b"x").unwrap();
        assert!(matches!(
            check_output(&input, &[&input]),
            Err(Error::OutputIsInput { .. })
        ));
        assert!(check_output(&dir.join("nope/out.ttf"), &[]).is_err());
        assert!(check_output(&dir, &[]).is_err());
        let out = dir.join("out.ttf");
        check_output(&out, &[&input]).unwrap();
        write_atomic(&out, b"font").unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), b"font");
        // No temporary files left behind.
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .collect();
        assert_eq!(left.len(), 2);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
