//! A look at a plugin file's ELF headers before `dlopen` maps it.
//!
//! The dynamic loader maps every loadable segment from the file; a segment that reaches past the
//! end of a truncated file maps pages with nothing behind them, and the first touch (relocation,
//! an initialiser) kills the process with `SIGBUS` — no error, no message. So the headers are
//! read first (with `object`) and a file that cannot hold what they describe is refused.

use std::path::Path;

use object::read::elf::{FileHeader, ProgramHeader};
use object::FileKind;

/// Checks that the ELF file at `path` holds every loadable segment and its section header
/// table; `Err` says what is missing. A file that is not ELF is left to the dynamic loader,
/// whose own message is clear.
pub(super) fn check_elf_file(path: &Path) -> Result<(), String> {
    let data = std::fs::read(path).map_err(|e| e.to_string())?;
    match FileKind::parse(&*data) {
        Ok(FileKind::Elf64) => check::<object::elf::FileHeader64<object::Endianness>>(&data),
        Ok(FileKind::Elf32) => check::<object::elf::FileHeader32<object::Endianness>>(&data),
        _ => Ok(()),
    }
}

fn check<Elf: FileHeader<Endian = object::Endianness>>(data: &[u8]) -> Result<(), String> {
    let len = data.len() as u64;
    let truncated = |what: String| format!("the file is truncated or damaged: {what}");
    let header = Elf::parse(data).map_err(|e| truncated(e.to_string()))?;
    let endian = header.endian().map_err(|e| truncated(e.to_string()))?;
    let segments = header.program_headers(endian, data).map_err(|e| {
        truncated(format!(
            "{e} (the program headers lie outside its {len} bytes)"
        ))
    })?;
    for (i, segment) in segments.iter().enumerate() {
        if segment.p_type(endian) != object::elf::PT_LOAD {
            continue;
        }
        let (offset, size) = segment.file_range(endian);
        let end = offset.checked_add(size);
        if end.is_none_or(|end| end > len) {
            return Err(truncated(format!(
                "loadable segment {i} needs bytes {offset}..{} but the file has {len}",
                end.map_or_else(|| "overflow".to_string(), |e| e.to_string())
            )));
        }
    }
    header
        .section_headers(endian, data)
        .map_err(|e| truncated(format!("{e} (the file has {len} bytes)")))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The running test binary is an ELF file whose headers are sound; cut short, it is refused.
    #[test]
    fn a_sound_elf_file_passes_and_a_truncated_one_is_refused() {
        let me = std::env::current_exe().unwrap();
        check_elf_file(&me).unwrap();
        let data = std::fs::read(&me).unwrap();
        for cut in [64 + 56, 4096, data.len() / 2, data.len() - 1] {
            let e =
                check::<object::elf::FileHeader64<object::Endianness>>(&data[..cut]).unwrap_err();
            assert!(
                e.starts_with("the file is truncated or damaged"),
                "{cut}: {e}"
            );
        }
        let dir = std::env::temp_dir().join(format!("percussim-elf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let text = dir.join("x.so");
        std::fs::write(&text, "not ELF").unwrap();
        assert_eq!(check_elf_file(&text), Ok(()), "left to the loader");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
