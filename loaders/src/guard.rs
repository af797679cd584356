//! Third-party parsers fed hostile bytes (the mp4 demuxer and video decoders, the mesh and
//! glTF parsers) can panic on input they do not expect: re_mp4 indexes an empty sample table,
//! gltf-json a primitive's attribute past its end (both found by `fuzz/`). Such a panic is that
//! file's error, not the tool's crash: [`guarded`] catches it and returns its message, and the
//! panic hook stays quiet while a guarded call runs, so the user sees one error line naming
//! the file. Any other panic reports as before. (The browser build aborts on panic; these
//! parsers are native-only or run before anything is shown.)

use std::cell::Cell;
use std::panic::{self, AssertUnwindSafe};
use std::sync::Once;

thread_local! {
    static GUARDED: Cell<bool> = const { Cell::new(false) };
}

/// Runs `f`; a panic inside becomes `Err(its message)`.
pub fn guarded<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    static QUIET_HOOK: Once = Once::new();
    QUIET_HOOK.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if !GUARDED.with(Cell::get) {
                previous(info);
            }
        }));
    });
    let outer = GUARDED.with(|g| g.replace(true));
    let out = panic::catch_unwind(AssertUnwindSafe(f));
    GUARDED.with(|g| g.set(outer));
    out.map_err(|payload| {
        payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic without a message".to_owned())
    })
}

#[cfg(test)]
mod tests {
    use super::guarded;

    #[test]
    fn a_panic_is_an_error_and_nesting_restores_the_state() {
        assert_eq!(guarded(|| 7), Ok(7));
        let v: Vec<u8> = Vec::new();
        let e = guarded(|| guarded(|| v[3])).unwrap().unwrap_err();
        assert!(e.contains("index out of bounds"), "{e}");
        assert_eq!(guarded(|| -> () { panic!("boom {}", 1) }), Err("boom 1".to_owned()));
    }
}
