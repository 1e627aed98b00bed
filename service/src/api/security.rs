//! Who may call the server, and what a browser may do with it: one middleware in front of
//! every route.
//!
//! In order, for every request:
//! 1. **Host allow-list** (DNS rebinding): the `Host` header's name must be one of
//!    [`Security::allowed_hosts`] (default: the bind address, `localhost`, the loopback
//!    addresses and this host's name); otherwise 403 naming `host`.
//! 2. **Origin**: a request carrying an `Origin` that is not this server's own
//!    (`http://<Host>`), or a state-changing request marked `Sec-Fetch-Site: cross-site`,
//!    is refused (403 naming `origin`): no page elsewhere can submit or cancel.
//! 3. **Content type**: a `POST` under `/api` needs `application/json` (or the TOML types
//!    `POST /api/sweeps` documents); a bodiless action (`cancel`, `retry`) may send none.
//!    Anything else is 415 naming `content-type`, so a form or a `no-cors` text POST is
//!    never read as JSON.
//! 4. **Token** (when the server has one): `/api/*` needs `Authorization: Bearer <token>`
//!    or the session cookie; the pages need the cookie, which `/login` (a form) or
//!    `?token=<token>` on any page sets (HttpOnly, SameSite=Strict) before redirecting to the
//!    same page without the token. `/healthz` stays open. Tokens are compared in constant
//!    time.
//!
//! Every answer gets `Content-Security-Policy` (no scripts; `frame-ancestors 'none'`),
//! `X-Content-Type-Options: nosniff`, `X-Frame-Options: DENY` and
//! `Referrer-Policy: no-referrer`; every error answer that is not already JSON (405 from
//! the router, a rejected extractor) is rewritten into the JSON error body.
use axum::body::{Body, to_bytes};
use axum::extract::{Request, State};
use axum::http::{HeaderMap, HeaderValue, Method, StatusCode, header};
use axum::middleware::Next;
use axum::response::{Html, IntoResponse, Redirect, Response};

use super::ApiError;

/// The session cookie's name.
pub const COOKIE: &str = "ricochet_token";

/// The policy: the token (if any) and the Host names accepted.
#[derive(Debug, Clone, Default)]
pub struct Security {
    /// The shared secret; `None`: no authentication (loopback use).
    pub token: Option<String>,
    /// Host names accepted in the `Host` header (without the port); `*` accepts any; empty:
    /// any (the library default for tests and embedding).
    pub allowed_hosts: Vec<String>,
}

/// The content security policy of every answer: this server's own images, inline styles,
/// no script but the pages' one `onload` handler (allowed by its SHA-256), never framed:
/// `default-src 'none'; script-src 'unsafe-hashes' 'sha256-<h>'; style-src 'unsafe-inline';
/// img-src 'self' data:; form-action 'self'; base-uri 'none'; frame-ancestors 'none'`.
pub fn csp() -> &'static str {
    static CSP: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    CSP.get_or_init(|| {
        use sha2::Digest;
        let h = base64(&sha2::Sha256::digest(super::pages::IMG_ONLOAD.as_bytes()));
        format!(
            "default-src 'none'; script-src 'unsafe-hashes' 'sha256-{h}'; style-src 'unsafe-inline'; \
             img-src 'self' data:; form-action 'self'; base-uri 'none'; frame-ancestors 'none'"
        )
    })
}

/// Standard base64 with padding (RFC 4648), for the policy's hash.
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(A[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

impl Security {
    /// The default allow-list for a server bound to `bind`: its address (unless
    /// unspecified), `localhost`, `127.0.0.1`, `::1` and this host's name, plus `extra`.
    pub fn default_hosts(bind: &std::net::SocketAddr, extra: &[String]) -> Vec<String> {
        let mut hosts = vec!["localhost".to_owned(), "127.0.0.1".to_owned(), "::1".to_owned()];
        if !bind.ip().is_unspecified() {
            hosts.push(bind.ip().to_string());
        }
        hosts.push(crate::worker::pool::host_name());
        hosts.extend(extra.iter().cloned());
        hosts.sort();
        hosts.dedup();
        hosts
    }

    fn host_allowed(&self, host: &str) -> bool {
        self.allowed_hosts.is_empty()
            || self
                .allowed_hosts
                .iter()
                .any(|h| h == "*" || h.eq_ignore_ascii_case(host))
    }

    fn token_matches(&self, given: &str) -> bool {
        self.token
            .as_deref()
            .is_some_and(|t| constant_time_eq(t.as_bytes(), given.as_bytes()))
    }
}

/// Equality whose time does not depend on where the inputs differ.
pub fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    let mut diff = a.len() ^ b.len();
    for i in 0..a.len().max(b.len()) {
        let x = a.get(i).copied().unwrap_or(0);
        let y = b.get(i).copied().unwrap_or(0);
        diff |= usize::from(x ^ y);
    }
    diff == 0
}

/// The name part of a `Host` value (`[::1]:8080` -> `::1`, `example:80` -> `example`).
pub fn host_name_of(authority: &str) -> &str {
    if let Some(rest) = authority.strip_prefix('[') {
        return rest.split(']').next().unwrap_or("");
    }
    authority.rsplit_once(':').map_or(authority, |(h, port)| {
        if port.chars().all(|c| c.is_ascii_digit()) {
            h
        } else {
            authority
        }
    })
}

fn header_str<'a>(h: &'a HeaderMap, name: &header::HeaderName) -> Option<&'a str> {
    h.get(name).and_then(|v| v.to_str().ok())
}

fn cookie_token(h: &HeaderMap) -> Option<String> {
    h.get_all(header::COOKIE)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(';'))
        .filter_map(|kv| kv.trim().split_once('='))
        .find(|(k, _)| *k == COOKIE)
        .map(|(_, v)| v.to_owned())
}

fn bearer(h: &HeaderMap) -> Option<&str> {
    header_str(h, &header::AUTHORIZATION)?
        .strip_prefix("Bearer ")
        .map(str::trim)
}

/// Percent-decodes a query or form value (`+` as space).
fn url_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'+' => out.push(b' '),
            b'%' if i + 2 < b.len() => {
                match u8::from_str_radix(std::str::from_utf8(&b[i + 1..i + 3]).unwrap_or("zz"), 16) {
                    Ok(v) => {
                        out.push(v);
                        i += 2;
                    }
                    Err(_) => out.push(b'%'),
                }
            }
            c => out.push(c),
        }
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn form_field(body: &str, name: &str) -> Option<String> {
    body.split('&')
        .filter_map(|kv| kv.split_once('='))
        .find(|(k, _)| *k == name)
        .map(|(_, v)| url_decode(v))
}

/// A path the login may send the browser back to: local, absolute, not `//host`.
fn safe_next(next: Option<String>) -> String {
    next.filter(|n| n.starts_with('/') && !n.starts_with("//") && !n.contains('\\'))
        .unwrap_or_else(|| "/".to_owned())
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn login_page(next: &str, failed: bool) -> Response {
    let note = if failed {
        "<p>That token is not this server's.</p>"
    } else {
        ""
    };
    let body = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>Ricochet: sign in</title></head>\
<body><h1>Ricochet</h1><p>This server needs its access token.</p>{note}\
<form method=\"post\" action=\"/login\"><input type=\"hidden\" name=\"next\" value=\"{}\">\
<label>Token <input type=\"password\" name=\"token\" autocomplete=\"current-password\"></label> \
<button type=\"submit\">Sign in</button></form></body></html>",
        html_escape(next)
    );
    (StatusCode::UNAUTHORIZED, Html(body)).into_response()
}

fn session_cookie(token: &str) -> HeaderValue {
    HeaderValue::from_str(&format!("{COOKIE}={token}; Path=/; HttpOnly; SameSite=Strict"))
        .unwrap_or_else(|_| HeaderValue::from_static("ricochet_token=; Path=/"))
}

fn forbidden(field: &str, message: String) -> Response {
    ApiError::new(StatusCode::FORBIDDEN, Some(field), message).into_response()
}

/// The middleware (module docs).
pub async fn guard(State(sec): State<std::sync::Arc<Security>>, req: Request, next: Next) -> Response {
    let mut resp = check(&sec, req, next).await;
    finish(&mut resp).await;
    resp
}

async fn check(sec: &Security, req: Request, next: Next) -> Response {
    let headers = req.headers().clone();
    let method = req.method().clone();
    let path = req.uri().path().to_owned();
    let host_header = header_str(&headers, &header::HOST)
        .map(str::to_owned)
        .or_else(|| req.uri().authority().map(|a| a.as_str().to_owned()))
        .unwrap_or_default();
    let host = host_name_of(&host_header);
    if !sec.host_allowed(host) {
        return forbidden(
            "host",
            format!("host: {host:?} is not a name this server answers to (see --allowed-host)"),
        );
    }
    let unsafe_method = !matches!(method, Method::GET | Method::HEAD | Method::OPTIONS);
    if let Some(origin) = header_str(&headers, &header::ORIGIN) {
        let own = [format!("http://{host_header}"), format!("https://{host_header}")];
        if !own.iter().any(|o| o.eq_ignore_ascii_case(origin)) {
            return forbidden(
                "origin",
                format!("origin: requests from {origin:?} are refused; only this server's own pages may call it"),
            );
        }
    }
    if unsafe_method && header_str(&headers, &header::HeaderName::from_static("sec-fetch-site")) == Some("cross-site") {
        return forbidden("origin", "origin: cross-site requests are refused".to_owned());
    }
    let bodiless_action = path.starts_with("/api/sweeps/") && (path.ends_with("/cancel") || path.ends_with("/retry"));
    // Only the routes that take a POST; any other answers 405 from the router.
    if method == Method::POST && (path == "/api/sweeps" || bodiless_action) {
        let ctype = header_str(&headers, &header::CONTENT_TYPE)
            .map(|c| c.split(';').next().unwrap_or("").trim().to_ascii_lowercase());
        let declared_empty = header_str(&headers, &header::CONTENT_LENGTH).is_some_and(|n| n.trim() == "0");
        let toml_ok = path == "/api/sweeps";
        let ok = match ctype.as_deref() {
            Some("application/json") => true,
            Some("application/toml" | "text/toml" | "text/x-toml") => toml_ok,
            None => bodiless_action && (declared_empty || !headers.contains_key(header::TRANSFER_ENCODING)),
            Some(_) => false,
        };
        if !ok {
            let want = if toml_ok {
                "application/json (or application/toml)"
            } else if bodiless_action {
                "no body, or application/json"
            } else {
                "application/json"
            };
            return ApiError::new(
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                Some("content-type"),
                format!(
                    "content-type: {} is not accepted; send {want}",
                    ctype.map_or("none".to_owned(), |c| format!("{c:?}"))
                ),
            )
            .into_response();
        }
    }
    if let Some(token) = &sec.token {
        if path == "/healthz" {
            return next.run(req).await;
        }
        if path == "/login" {
            return login(sec, req).await;
        }
        let by_bearer = bearer(&headers).is_some_and(|t| sec.token_matches(t));
        let by_cookie = cookie_token(&headers).is_some_and(|t| sec.token_matches(&t));
        if path.starts_with("/api/") || path == "/api" {
            if !(by_bearer || by_cookie) {
                let why = if bearer(&headers).is_some() {
                    "authorization: the token is not this server's"
                } else {
                    "authorization: this server needs its token (Authorization: Bearer <token>)"
                };
                let mut r = ApiError::new(StatusCode::UNAUTHORIZED, Some("authorization"), why).into_response();
                r.headers_mut()
                    .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
                return r;
            }
        } else if !(by_bearer || by_cookie) {
            // A page: the ?token= hand-off, or the login form.
            let query = req.uri().query().unwrap_or("");
            if let Some(given) = form_field(query, "token") {
                if sec.token_matches(&given) {
                    let rest: Vec<&str> = query
                        .split('&')
                        .filter(|kv| !kv.starts_with("token=") && !kv.is_empty())
                        .collect();
                    let target = if rest.is_empty() {
                        path.clone()
                    } else {
                        format!("{path}?{}", rest.join("&"))
                    };
                    let mut r = Redirect::to(&target).into_response();
                    r.headers_mut().insert(header::SET_COOKIE, session_cookie(token));
                    return r;
                }
                return login_page(&path, true);
            }
            return login_page(&path, false);
        }
    }
    if path == "/login" {
        return Redirect::to("/").into_response();
    }
    next.run(req).await
}

async fn login(sec: &Security, req: Request) -> Response {
    match *req.method() {
        Method::GET => {
            let next = req.uri().query().and_then(|q| form_field(q, "next"));
            login_page(&safe_next(next), false)
        }
        Method::POST => {
            let ctype = header_str(req.headers(), &header::CONTENT_TYPE)
                .unwrap_or("")
                .to_owned();
            if !ctype.starts_with("application/x-www-form-urlencoded") {
                return ApiError::new(
                    StatusCode::UNSUPPORTED_MEDIA_TYPE,
                    Some("content-type"),
                    "content-type: the login form sends application/x-www-form-urlencoded",
                )
                .into_response();
            }
            let Ok(bytes) = to_bytes(req.into_body(), 16 * 1024).await else {
                return ApiError::new(StatusCode::PAYLOAD_TOO_LARGE, Some("body"), "body: over 16 kB").into_response();
            };
            let body = String::from_utf8_lossy(&bytes);
            let next = safe_next(form_field(&body, "next"));
            match form_field(&body, "token") {
                Some(t) if sec.token_matches(&t) => {
                    let mut r = Redirect::to(&next).into_response();
                    if let Some(token) = &sec.token {
                        r.headers_mut().insert(header::SET_COOKIE, session_cookie(token));
                    }
                    r
                }
                _ => login_page(&next, true),
            }
        }
        _ => ApiError::new(
            StatusCode::METHOD_NOT_ALLOWED,
            None,
            "method not allowed: /login takes GET or POST",
        )
        .into_response(),
    }
}

/// Security headers, and the JSON error body on any error answer that has another body.
async fn finish(resp: &mut Response) {
    let status = resp.status();
    let ctype = header_str(resp.headers(), &header::CONTENT_TYPE)
        .unwrap_or("")
        .to_owned();
    if (status.is_client_error() || status.is_server_error())
        && !ctype.starts_with("application/json")
        && !ctype.starts_with("text/html")
    {
        let body = std::mem::replace(resp.body_mut(), Body::empty());
        let text = to_bytes(body, 64 * 1024).await.unwrap_or_default();
        let text = String::from_utf8_lossy(&text).trim().to_owned();
        let message = match status {
            StatusCode::METHOD_NOT_ALLOWED => {
                let allow = header_str(resp.headers(), &header::ALLOW).unwrap_or("").to_owned();
                format!("method not allowed on this route; it takes: {allow}")
            }
            _ if text.is_empty() => status.canonical_reason().unwrap_or("error").to_lowercase(),
            _ => text,
        };
        let allow = resp.headers().get(header::ALLOW).cloned();
        let mut json = ApiError::new(status, None, message).into_response();
        if let Some(a) = allow {
            json.headers_mut().insert(header::ALLOW, a);
        }
        *resp = json;
    }
    let h = resp.headers_mut();
    h.insert(header::CONTENT_SECURITY_POLICY, HeaderValue::from_static(csp()));
    h.insert(header::X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    h.insert(header::X_FRAME_OPTIONS, HeaderValue::from_static("DENY"));
    h.insert(header::REFERRER_POLICY, HeaderValue::from_static("no-referrer"));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn host_names_and_decoding() {
        assert_eq!(host_name_of("[::1]:8080"), "::1");
        assert_eq!(host_name_of("localhost:80"), "localhost");
        assert_eq!(host_name_of("example.org"), "example.org");
        assert_eq!(url_decode("a%2Fb+c"), "a/b c");
        assert_eq!(url_decode("100%"), "100%");
        assert_eq!(safe_next(Some("//evil.example/".into())), "/");
        assert_eq!(safe_next(Some("/sweeps/3".into())), "/sweeps/3");
        assert!(constant_time_eq(b"abc", b"abc"));
        assert!(!constant_time_eq(b"abc", b"abd"));
        assert!(!constant_time_eq(b"abc", b"abcd"));
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
        assert_eq!(base64(b"fooba"), "Zm9vYmE=");
        assert_eq!(base64(b"foob"), "Zm9vYg==");
        assert!(csp().contains("frame-ancestors 'none'"));
    }
}
