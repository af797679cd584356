//! The network half of [`HttpSource`]: each recorded [`Fetch`] becomes one `fetch()` with
//! a `Range` header, answered back into the cache; the page repaints when one lands.

use std::sync::Arc;

use acego_loaders::http_source::{Fetch, Fetched, HttpSource, parse_content_range};
use wasm_bindgen::{JsCast, JsValue};
use wasm_bindgen_futures::JsFuture;

/// Start every fetch the source's last attempt missed; the page repaints as each lands.
pub fn spawn_misses(source: &Arc<HttpSource>, ctx: &egui::Context) {
    for fetch in source.take_misses() {
        let (source, ctx) = (source.clone(), ctx.clone());
        wasm_bindgen_futures::spawn_local(async move {
            answer(&source, &fetch).await;
            ctx.request_repaint();
        });
    }
}

/// Fetch every miss of the source's last attempt, all at once; done when every one is in.
/// With none to fetch (what it missed is in flight elsewhere) it waits a moment, so that
/// a loop of attempts yields to the page instead of spinning.
pub async fn fetch_misses(source: &Arc<HttpSource>) {
    let all = js_sys::Array::new();
    for fetch in source.take_misses() {
        let source = source.clone();
        all.push(&wasm_bindgen_futures::future_to_promise(async move {
            answer(&source, &fetch).await;
            Ok(JsValue::UNDEFINED)
        }));
    }
    let wait = if all.length() > 0 {
        js_sys::Promise::all(&all)
    } else {
        js_sys::Promise::new(&mut |resolve, _| {
            let timer = web_sys::window()
                .map(|w| w.set_timeout_with_callback_and_timeout_and_arguments_0(&resolve, 20));
            if !matches!(timer, Some(Ok(_))) {
                // No timer to wait on: go on at once rather than never.
                resolve.call0(&JsValue::NULL).ok();
            }
        })
    };
    // Each answer is in the cache, a failed fetch as its file's error: nothing rejects.
    JsFuture::from(wait).await.ok();
}

/// Perform one fetch and hand its answer to the source.
async fn answer(source: &HttpSource, fetch: &Fetch) {
    let url = source.fetch_url(fetch);
    let fetched = perform(&url, fetch).await.unwrap_or_else(|e| Fetched::Failed(describe(&e)));
    source.complete(fetch, fetched);
}

fn describe(e: &JsValue) -> String {
    e.as_string()
        .or_else(|| e.dyn_ref::<js_sys::Error>().map(|e| String::from(e.message())))
        .unwrap_or_else(|| format!("{e:?}"))
}

async fn perform(url: &str, fetch: &Fetch) -> Result<Fetched, JsValue> {
    let init = web_sys::RequestInit::new();
    let headers = web_sys::Headers::new()?;
    if let Some(range) = fetch.range_header() {
        headers.set("Range", &range)?;
    }
    init.set_headers(&headers);
    let request = web_sys::Request::new_with_str_and_init(url, &init)?;
    let window = web_sys::window().ok_or("no window")?;
    let response: web_sys::Response =
        JsFuture::from(window.fetch_with_request(&request)).await?.dyn_into()?;
    let status = response.status();
    if status == 404 || status == 410 {
        return Ok(Fetched::NotFound);
    }
    if let Fetch::List { .. } = fetch {
        if !response.ok() {
            return Ok(Fetched::NotFound);
        }
        let text = JsFuture::from(response.text()?).await?;
        return Ok(Fetched::Listing(text.as_string().unwrap_or_default()));
    }
    let content_range = response.headers().get("content-range")?;
    if status == 416 {
        // A suffix range of an empty file.
        let total = content_range.as_deref().and_then(parse_content_range).map_or(0, |(_, t)| t);
        return Ok(Fetched::Bytes { start: 0, total, body: Vec::new() });
    }
    if !response.ok() {
        return Ok(Fetched::Failed(format!("HTTP {status} {}", response.status_text())));
    }
    let body = js_sys::Uint8Array::new(&JsFuture::from(response.array_buffer()?).await?).to_vec();
    Ok(match (status, content_range.as_deref().and_then(parse_content_range)) {
        (206, Some((start, total))) => Fetched::Bytes { start, total, body },
        (206, None) => {
            Fetched::Failed("HTTP 206 without a readable Content-Range (CORS must expose it)".into())
        }
        // The server ignored `Range`: this is the whole file.
        _ => Fetched::Bytes { start: 0, total: body.len() as u64, body },
    })
}
