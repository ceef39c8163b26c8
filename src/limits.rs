//! Size ceilings of the files radcache reads, and the one bounded read they
//! go through: a file's length is checked against its reader's ceiling
//! before a byte of it is read, so a huge or endless file (a FIFO, a disk
//! image named `scene.gltf`) is refused instead of exhausting memory.
//! Sizes declared *inside* a file (image dimensions, accessor counts, tensor
//! shapes, table grids) are checked by each reader against these ceilings and
//! against the file's real length; their constants live with the readers
//! (`image_io::MAX_EXR_PIXELS`, `scene::gltf::MAX_TEXTURE_PIXELS`, ...).

use std::io::Read;
use std::path::Path;

/// glTF JSON, GLB and external `.bin` buffers: GLB's length field is 32-bit
/// (4 GiB), and radcache's triangle and vertex indices are `u32`, which a
/// larger buffer could not address usefully.
pub const MAX_SCENE_FILE_BYTES: u64 = 4 << 30;

/// Text descriptions: scene `.toml`, BRDF descriptors, fit CSVs. The largest
/// real one, the 100-material MERL fit table, is 30 KB.
pub const MAX_TEXT_FILE_BYTES: u64 = 16 << 20;

/// Measured BRDF data (RGL `.bsdf`, MERL `.binary`): isotropic RGL files
/// are 0.3–3 MB and every MERL file is 33 MB; anisotropic RGL files, which
/// radcache refuses anyway, reach ≈ 200 MB.
pub const MAX_MEASURED_FILE_BYTES: u64 = 256 << 20;

/// Baked HSH tables: the largest, anisotropic at 10 bands, is 64 × 32
/// (θo, φo) nodes × 3 channels × 100 coefficients × f32 = 2.5 MB; the
/// ceiling leaves room for 50× finer grids.
pub const MAX_TABLE_FILE_BYTES: u64 = 128 << 20;

/// Reads all of `path` if it is a regular file of at most `ceiling` bytes;
/// otherwise an `InvalidData` error saying so. Reads no more than the length
/// found (a file that grows meanwhile is truncated there, never unbounded).
pub fn read_bounded(path: &Path, ceiling: u64) -> std::io::Result<Vec<u8>> {
    let file = std::fs::File::open(path)?;
    let metadata = file.metadata()?;
    if !metadata.is_file() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "not a regular file",
        ));
    }
    let len = metadata.len();
    if len > ceiling {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("{len} bytes, beyond the {ceiling}-byte limit for this kind of file"),
        ));
    }
    let mut bytes = Vec::with_capacity(len as usize);
    file.take(len).read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// The first `len` bytes of `path`, or all of it when shorter (the caller
/// compares the length it got with the one it needs).
pub fn read_prefix(path: &Path, len: u64) -> std::io::Result<Vec<u8>> {
    let file = std::fs::File::open(path)?;
    let available = file.metadata()?.len().min(len);
    let mut bytes = Vec::with_capacity(available as usize);
    file.take(available).read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// Runs a third-party parser, turning a panic inside it into `Err` with the
/// panic's message: the one place radcache catches panics, at the calls into
/// the gltf, image and exr crates' readers (a dependency's bug on a hostile
/// file must still end in an error naming the file). Callers add the file.
pub fn contain_panic<T>(call: impl FnOnce() -> T) -> Result<T, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(call)).map_err(|panic| {
        panic
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| panic.downcast_ref::<&str>().copied())
            .unwrap_or("no message")
            .to_string()
    })
}

/// [`read_bounded`] as UTF-8 text.
pub fn read_text_bounded(path: &Path, ceiling: u64) -> std::io::Result<String> {
    String::from_utf8(read_bounded(path, ceiling)?)
        .map_err(|_| std::io::Error::new(std::io::ErrorKind::InvalidData, "not UTF-8 text"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_file(name: &str, bytes: &[u8]) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("radcache-limits-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        path
    }

    #[test]
    fn a_file_beyond_its_ceiling_is_refused_unread() {
        let path = temp_file("big.bin", &[7u8; 100]);
        assert_eq!(read_bounded(&path, 100).unwrap().len(), 100);
        let error = read_bounded(&path, 99).unwrap_err();
        assert_eq!(error.kind(), std::io::ErrorKind::InvalidData);
        assert!(error
            .to_string()
            .contains("100 bytes, beyond the 99-byte limit"));
        // A folder is not a file to read.
        let folder = read_bounded(path.parent().unwrap(), u64::MAX).unwrap_err();
        assert!(folder.to_string().contains("not a regular file"));
    }

    #[test]
    fn a_prefix_reads_no_more_than_asked() {
        let path = temp_file("prefix.bin", b"0123456789");
        assert_eq!(read_prefix(&path, 4).unwrap(), b"0123");
        assert_eq!(read_prefix(&path, 40).unwrap(), b"0123456789");
        let text = temp_file("bad.txt", &[0xff, 0xfe]);
        assert!(read_text_bounded(&text, 10).is_err());
    }
}
