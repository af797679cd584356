//! What the page's query string asks to open: `?url=` names a LeRobot folder or a mixture
//! TOML on any static server (absolute, or relative to the page); without it, the
//! built-in demo.

use acego_viewers::deep_link::decode;

/// A mixture to open.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    Demo,
    /// A bare LeRobot folder at `base_url`, shown as one source called `name`.
    Folder {
        base_url: String,
        name: String,
    },
    /// A mixture TOML `config` inside `base_url`, its sources' paths relative to it.
    Mixture {
        base_url: String,
        config: String,
    },
}

/// The target of a page whose query string is `search` (with or without `?`) and whose
/// own address is `page_url`.
pub fn target(search: &str, page_url: &str) -> Result<Target, String> {
    let Some(url) = search
        .trim_start_matches('?')
        .split('&')
        .find_map(|p| p.strip_prefix("url="))
        .map(decode)
        .filter(|u| !u.is_empty())
    else {
        return Ok(Target::Demo);
    };
    let full = resolve(&url, page_url)?;
    let trimmed = full.trim_end_matches('/');
    let (base, last) = trimmed.rsplit_once('/').ok_or_else(|| format!("url={url}: not a path"))?;
    if last.ends_with(".toml") {
        Ok(Target::Mixture { base_url: base.to_owned(), config: last.to_owned() })
    } else {
        Ok(Target::Folder { base_url: trimmed.to_owned(), name: last.to_owned() })
    }
}

/// `url` made absolute against `page_url`, as a browser would (no `..` cleverness beyond
/// dropping one segment each).
fn resolve(url: &str, page_url: &str) -> Result<String, String> {
    if url.starts_with("http://") || url.starts_with("https://") {
        return Ok(url.to_owned());
    }
    let page = page_url.split(['?', '#']).next().unwrap_or(page_url);
    let (scheme, rest) =
        page.split_once("://").ok_or_else(|| format!("page address {page_url} has no scheme"))?;
    let host_end = rest.find('/').unwrap_or(rest.len());
    let origin = format!("{scheme}://{}", &rest[..host_end]);
    if url.starts_with('/') {
        return Ok(format!("{origin}{url}"));
    }
    let mut dir: Vec<&str> = rest[host_end..].split('/').filter(|s| !s.is_empty()).collect();
    if !page.ends_with('/') {
        dir.pop();
    }
    for part in url.split('/') {
        match part {
            "." | "" => {}
            ".." => {
                dir.pop();
            }
            p => dir.push(p),
        }
    }
    Ok(format!("{origin}/{}", dir.join("/")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn query_strings_name_folders_mixtures_or_the_demo() {
        let page = "http://127.0.0.1:8080/app/index.html?x=1#frame=3";
        assert_eq!(target("", page), Ok(Target::Demo));
        assert_eq!(target("?other=1", page), Ok(Target::Demo));
        assert_eq!(
            target("?url=data/synthetic_bimanual_v30/", page),
            Ok(Target::Folder {
                base_url: "http://127.0.0.1:8080/app/data/synthetic_bimanual_v30".into(),
                name: "synthetic_bimanual_v30".into()
            })
        );
        assert_eq!(
            target("url=%2Fmix%2Fall.toml", page),
            Ok(Target::Mixture { base_url: "http://127.0.0.1:8080/mix".into(), config: "all.toml".into() })
        );
        assert_eq!(
            target("?url=https://example.org/d/../e/ds", page),
            Ok(Target::Folder { base_url: "https://example.org/d/../e/ds".into(), name: "ds".into() })
        );
        assert_eq!(
            target("?url=../up", "http://h/a/b/"),
            Ok(Target::Folder { base_url: "http://h/a/up".into(), name: "up".into() })
        );
    }
}
