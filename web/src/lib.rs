//! The acego-view inspector in the browser: the same [`Workbench`] as the desktop, on
//! eframe's web runner (WebGPU where the browser has it, WebGL2 otherwise). Data comes from
//! the built-in demo (generated in the page), from `?url=` over HTTP range requests, or
//! from a dropped `.zip` or folder; video decodes in the browser's own `<video>` decoder; the URL
//! fragment is a deep link kept in sync with the view.
//!
//! [`Workbench`]: acego_viewers::workbench::Workbench
#![warn(clippy::unwrap_used)]

pub mod target;

#[cfg(target_arch = "wasm32")]
mod app;
#[cfg(target_arch = "wasm32")]
mod browser;
#[cfg(target_arch = "wasm32")]
mod drop;
#[cfg(target_arch = "wasm32")]
mod fetch;
#[cfg(target_arch = "wasm32")]
mod page;
#[cfg(target_arch = "wasm32")]
mod video;

/// Start the inspector in the `<canvas id=CANVAS_ID>` of the page.
#[cfg(target_arch = "wasm32")]
#[wasm_bindgen::prelude::wasm_bindgen]
pub async fn start(canvas_id: String) -> Result<(), wasm_bindgen::JsValue> {
    use wasm_bindgen::JsCast;
    let canvas = page::document()?
        .get_element_by_id(&canvas_id)
        .ok_or_else(|| wasm_bindgen::JsValue::from_str(&format!("no element #{canvas_id}")))?
        .dyn_into::<web_sys::HtmlCanvasElement>()?;
    eframe::WebRunner::new()
        .start(canvas, eframe::WebOptions::default(), Box::new(|cc| Ok(Box::new(app::WebApp::new(cc)))))
        .await
}
