//! Dropped data: a `.zip` dropped on the canvas (eframe hands the file over), or a folder
//! (eframe cannot read those, so the page's script walks it and calls [`open_files`]).
//! Either becomes an in-memory tree, opened like any other.

use std::cell::RefCell;
use std::rc::Rc;

use acego_loaders::MemorySource;
use acego_loaders::zip::read_zip;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::wasm_bindgen;

thread_local! {
    static FOLDERS: RefCell<Vec<Result<MemorySource, String>>> = const { RefCell::new(Vec::new()) };
    static CTX: RefCell<Option<egui::Context>> = const { RefCell::new(None) };
}

/// Called by the page with the files of a dropped folder: their paths (`folder/meta/...`)
/// and contents, in the same order.
#[wasm_bindgen(js_name = openFiles)]
pub fn open_files(paths: &js_sys::Array, contents: &js_sys::Array) {
    let tree = (|| {
        let mut files = MemorySource::new();
        for (path, bytes) in paths.iter().zip(contents.iter()) {
            let path = path.as_string().ok_or("a dropped path is not a string")?;
            let bytes = bytes.dyn_into::<js_sys::Uint8Array>().map_err(|_| format!("{path}: not bytes"))?;
            files.insert(&path, bytes.to_vec());
        }
        Ok(files)
    })();
    FOLDERS.with(|f| f.borrow_mut().push(tree));
    CTX.with(|c| c.borrow().as_ref().map(egui::Context::request_repaint));
}

/// What was dropped: a tree to open (with the name to show it by), or a review file.
#[derive(Debug)]
pub enum Drop {
    Tree(String, MemorySource),
    Reviews(String, String),
}

pub type Dropped = Result<Drop, String>;

/// Zips dropped on the canvas, read asynchronously.
#[derive(Debug)]
pub struct Drops {
    zips: Rc<RefCell<Vec<Dropped>>>,
}

impl Drops {
    pub fn new(ctx: &egui::Context) -> Self {
        CTX.with(|c| *c.borrow_mut() = Some(ctx.clone()));
        Self { zips: Rc::default() }
    }

    /// Start reading the files dropped on the canvas this frame.
    pub fn collect(&self, ctx: &egui::Context) {
        for file in ctx.input(|i| i.raw.dropped_files.clone()) {
            let (zips, ctx) = (self.zips.clone(), ctx.clone());
            wasm_bindgen_futures::spawn_local(async move {
                let name = file.path().display().to_string();
                let bytes = file.bytes_async().await.map_err(|e| format!("{name}: {e}"));
                let tree = if name.ends_with(".zip") {
                    bytes
                        .and_then(|b| read_zip(&name, &b).map_err(|e| e.to_string()))
                        .map(|files| Drop::Tree(name.trim_end_matches(".zip").to_owned(), files))
                } else if name.ends_with(".jsonl") {
                    bytes
                        .and_then(|b| String::from_utf8(b).map_err(|_| format!("{name}: not UTF-8 text")))
                        .map(|text| Drop::Reviews(name.clone(), text))
                } else {
                    Err(format!(
                        "{name}: drop a .zip of a LeRobot folder or mixture, the folder itself, or a .review.jsonl"
                    ))
                };
                zips.borrow_mut().push(tree);
                ctx.request_repaint();
            });
        }
    }

    /// The next dropped tree, if one is ready.
    pub fn take(&self) -> Option<Dropped> {
        let zip = self.zips.borrow_mut().pop();
        zip.or_else(|| {
            FOLDERS
                .with(|f| f.borrow_mut().pop())
                .map(|t| t.map(|f| Drop::Tree("dropped folder".to_owned(), f)))
        })
    }
}
