//! Zipped datasets (as a curator drops them on the web page), written by Python's zipfile
//! (an independent writer): the tree comes back byte for byte, opens and loads; damaged,
//! truncated, escaping and zip64-less-than-honest archives are refused with the file named.

mod common;

use std::path::{Path, PathBuf};

use common::shared;
use std::process::Command;
use std::sync::Arc;

use acego_loaders::bytes_source::LocalSource;
use acego_loaders::mixture::{EntryPoint, Mixture, find_entry_point};
use acego_loaders::zip::read_zip;
use acego_loaders::{ByteSource, MemorySource};

/// Zip `dir` (under its own folder name) with Python's zipfile; `None` without python3.
fn python_zip(dir: &Path, out: &Path, method: &str, extra: &str) -> Option<Vec<u8>> {
    let script = format!(
        "import zipfile,os,sys\nd=sys.argv[1]\nwith zipfile.ZipFile(sys.argv[2],'w',zipfile.{method}) as z:\n  \
         for r,_,fs in os.walk(d):\n    for f in fs:\n      p=os.path.join(r,f); \
         z.write(p, os.path.join(os.path.basename(d), os.path.relpath(p,d)))\n  {extra}\n"
    );
    let python = acego_testkit::program("python3", "its zipfile module writes the test archives")?;
    let status = Command::new(python).arg("-c").arg(script).arg(dir).arg(out).status().ok()?;
    assert!(status.success(), "python zipfile failed");
    Some(std::fs::read(out).unwrap())
}

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn zipped_datasets_read_back_exactly_and_open() {
    let Some(root) = shared("synthetic_bimanual_v30") else { return };
    let want = MemorySource::copy_tree(&LocalSource::new(&root), "").unwrap();
    for method in ["ZIP_DEFLATED", "ZIP_STORED"] {
        let Some(bytes) = python_zip(&root, &tmp(&format!("v30-{method}.zip")), method, "pass") else {
            return;
        };
        let files = read_zip("v30.zip", &bytes).unwrap();
        let got: Vec<(String, Vec<u8>)> = files
            .files()
            .map(|(p, b)| (p.strip_prefix("synthetic_bimanual_v30/").unwrap().to_owned(), b.to_vec()))
            .collect();
        let want: Vec<(String, Vec<u8>)> = want.files().map(|(p, b)| (p.to_owned(), b.to_vec())).collect();
        assert_eq!(got, want, "{method}: every file, byte for byte");
        let entry = find_entry_point(files.files().map(|(p, _)| p), "v30").unwrap();
        let expected = EntryPoint::Folder {
            root: "synthetic_bimanual_v30".into(),
            name: "synthetic_bimanual_v30".into(),
        };
        assert_eq!(entry, expected);
        let m = Mixture::open_entry(Arc::new(files), &entry).unwrap();
        assert_eq!(m.sources[0].load_episode(2).unwrap().meta.episode_index, 2);
    }
}

#[test]
fn a_mixture_toml_outside_the_datasets_is_the_entry_point() {
    let paths = ["mix/a.toml", "mix/ds/meta/info.json", "mix/ds/notes.toml", "top/ds2/meta/info.json"];
    assert_eq!(find_entry_point(paths.into_iter(), "x"), Some(EntryPoint::Config("mix/a.toml".into())));
    let bare = ["meta/info.json", "data/chunk-000/file-000.parquet", "meta/extra.toml"];
    assert_eq!(
        find_entry_point(bare.into_iter(), "dropped"),
        Some(EntryPoint::Folder { root: String::new(), name: "dropped".into() })
    );
    assert_eq!(find_entry_point(["a.txt"].into_iter(), "x"), None);
}

#[test]
fn damaged_archives_are_refused_naming_the_file() {
    let Some(root) = shared("synthetic_bimanual_v21") else { return };
    let Some(good) = python_zip(&root, &tmp("v21.zip"), "ZIP_STORED", "z.writestr('../evil.txt', 'x')")
    else {
        return;
    };
    let err = read_zip("v21.zip", &good).unwrap_err().to_string();
    assert!(err.contains("v21.zip") && err.contains("../evil.txt") && err.contains("escapes"), "{err}");
    let Some(good) = python_zip(&root, &tmp("v21b.zip"), "ZIP_STORED", "pass") else { return };
    assert!(read_zip("v21b.zip", &good).is_ok());
    let err = read_zip("cut.zip", &good[..good.len() / 2]).unwrap_err().to_string();
    assert!(err.contains("cut.zip") && err.contains("not a zip archive"), "{err}");
    // Flip a byte inside the first entry's data (stored: the bytes after its local header).
    let mut bad = good.clone();
    let name_len = usize::from(u16::from_le_bytes([bad[26], bad[27]]));
    bad[30 + name_len + 3] ^= 0xFF;
    let err = read_zip("flip.zip", &bad).unwrap_err().to_string();
    assert!(err.contains("flip.zip") && err.contains("CRC-32"), "{err}");
    assert!(read_zip("junk.zip", b"not a zip at all").unwrap_err().to_string().contains("junk.zip"));
    let files = read_zip("v21b.zip", &good).unwrap();
    assert!(files.len("synthetic_bimanual_v21/meta/info.json").is_ok());
}
