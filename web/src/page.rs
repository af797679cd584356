//! The page around the app: its address (query, fragment, history), downloads, and the
//! state it publishes as `window.acegoState` for scripts and browser tests.

use std::cell::RefCell;
use std::rc::Rc;

use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::Closure;

fn window() -> web_sys::Window {
    web_sys::window().expect("running in a page")
}

pub fn document() -> Result<web_sys::Document, wasm_bindgen::JsValue> {
    window().document().ok_or_else(|| "no document".into())
}

/// `location.search`, `location.href` and `location.hash`.
pub fn address() -> (String, String, String) {
    let l = window().location();
    (l.search().unwrap_or_default(), l.href().unwrap_or_default(), l.hash().unwrap_or_default())
}

/// The page's address with a new fragment.
pub fn href_with_fragment(fragment: &str) -> String {
    let href = window().location().href().unwrap_or_default();
    let base = href.split('#').next().unwrap_or(&href);
    format!("{base}#{fragment}")
}

/// Show `fragment` in the address bar without a new history entry or a `hashchange`.
pub fn replace_fragment(fragment: &str) {
    if let Ok(history) = window().history() {
        history.replace_state_with_url(&wasm_bindgen::JsValue::NULL, "", Some(&format!("#{fragment}"))).ok();
    }
}

/// Fragments the user typed or pasted (`hashchange`), collected for the next frame.
pub fn watch_fragment(ctx: &egui::Context) -> Rc<RefCell<Option<String>>> {
    let slot = Rc::new(RefCell::new(None));
    let (inner, ctx) = (slot.clone(), ctx.clone());
    let on_change = Closure::<dyn FnMut()>::new(move || {
        *inner.borrow_mut() = window().location().hash().ok();
        ctx.request_repaint();
    });
    window().add_event_listener_with_callback("hashchange", on_change.as_ref().unchecked_ref()).ok();
    // The page lives as long as the app: the listener may too.
    on_change.forget();
    slot
}

/// Navigate to the page with a new `?url=` (a fresh start, like opening a link).
pub fn open_url(url: &str) {
    let search = format!("?url={}", acego_viewers::deep_link::encode(url));
    window().location().set_search(&search).ok();
}

fn blob_url(bytes: &[u8], mime: &str) -> Result<String, wasm_bindgen::JsValue> {
    let parts = js_sys::Array::of1(&js_sys::Uint8Array::from(bytes));
    let options = web_sys::BlobPropertyBag::new();
    options.set_type(mime);
    let blob = web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &options)?;
    web_sys::Url::create_object_url_with_blob(&blob)
}

/// Offer `bytes` as a file download called `name`.
pub fn download(name: &str, mime: &str, bytes: &[u8]) -> Result<(), String> {
    let js = |e: wasm_bindgen::JsValue| format!("{name}: download failed: {e:?}");
    let url = blob_url(bytes, mime).map_err(js)?;
    let a: web_sys::HtmlAnchorElement = document()
        .map_err(js)?
        .create_element("a")
        .map_err(js)?
        .dyn_into()
        .map_err(|_| "not an anchor".to_owned())?;
    a.set_href(&url);
    a.set_download(name);
    a.click();
    web_sys::Url::revoke_object_url(&url).ok();
    Ok(())
}

/// An object URL for bytes held in memory (videos of a dropped dataset).
pub fn object_url(bytes: &[u8], mime: &str) -> Result<String, String> {
    blob_url(bytes, mime).map_err(|e| format!("object URL: {e:?}"))
}

/// The page's `localStorage` value under `key`.
pub fn stored(key: &str) -> Option<String> {
    window().local_storage().ok()??.get_item(key).ok()?
}

/// Keep `value` in the page's `localStorage` under `key`.
pub fn store(key: &str, value: &str) -> Result<(), String> {
    let storage = window().local_storage().ok().flatten().ok_or("the browser offers no local storage")?;
    storage.set_item(key, value).map_err(|e| format!("local storage: {e:?}"))
}

/// Seconds since the Unix epoch.
pub fn now_unix_s() -> f64 {
    js_sys::Date::now() / 1000.0
}

/// Publish the app's state (JSON) as `window.acegoState`.
pub fn publish(json: &str) {
    js_sys::Reflect::set(&window(), &"acegoState".into(), &json.into()).ok();
}
