//! The fuzz targets' inputs kept as regression tests (issue 18): every file
//! in `tests/fuzz_regressions/TARGET/` (inputs that once crashed a target)
//! and in `fuzz/seeds/TARGET/` (seeds that are not files of the repository
//! otherwise) is fed to the body of the fuzz target `TARGET`
//! (`fuzz/src/entries.rs`, compiled here too), so CI replays them without
//! nightly or libFuzzer. A panic fails the test; an error is a fine answer.

use std::path::Path;

#[path = "../fuzz/src/entries.rs"]
#[allow(dead_code)]
mod entries;

fn replay(dir: &Path) -> usize {
    let mut fed = 0;
    let Ok(folders) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut folders: Vec<_> = folders.filter_map(|e| e.ok().map(|e| e.path())).collect();
    folders.sort();
    for folder in folders.into_iter().filter(|p| p.is_dir()) {
        let name = folder.file_name().unwrap().to_string_lossy().into_owned();
        let target = entries::TARGETS
            .iter()
            .find(|(t, _)| *t == name)
            .unwrap_or_else(|| panic!("{}: not a fuzz target's name", folder.display()))
            .1;
        let mut files: Vec<_> = std::fs::read_dir(&folder)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        files.sort();
        for f in files {
            let data = std::fs::read(&f).unwrap();
            let r = std::panic::catch_unwind(|| target(&data));
            assert!(r.is_ok(), "{}: the {name} target panics", f.display());
            fed += 1;
        }
    }
    fed
}

#[test]
fn fuzz_inputs_do_not_panic() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let fed = replay(&root.join("tests/fuzz_regressions")) + replay(&root.join("fuzz/seeds"));
    assert!(fed > 0, "no fuzz input found");
}
