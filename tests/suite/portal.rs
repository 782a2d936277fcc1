//! The portal page and its assets, as a browser fetches them: content types, the
//! Content-Security-Policy, revalidation, nothing referenced from outside, and no portal
//! route in the OpenAPI document. (The page's behaviour is tested in a real browser by
//! scripts/e2e.sh.)

use crate::support;

use support::TestApp;

const ASSETS: [(&str, &str); 8] = [
    ("/", "text/html"),
    ("/portal/app.js", "text/javascript"),
    ("/portal/api.js", "text/javascript"),
    ("/portal/results.js", "text/javascript"),
    ("/portal/format.js", "text/javascript"),
    ("/portal/compare.js", "text/javascript"),
    ("/portal/app.css", "text/css"),
    ("/portal/icon.svg", "image/svg+xml"),
];

#[tokio::test]
async fn page_and_assets_with_their_types_and_a_self_only_policy() {
    let http = TestApp::spawn().await;
    for (path, content_type) in ASSETS {
        let r = http.get(path).await.expect("request");
        assert_eq!(r.status, 200, "{path}");
        let ct = r.header("content-type").unwrap_or_default();
        assert!(ct.starts_with(content_type), "{path}: content-type {ct}");
        assert_eq!(
            r.header("x-content-type-options"),
            Some("nosniff"),
            "{path}"
        );
        assert_eq!(r.header("cache-control"), Some("no-cache"), "{path}");
        let csp = r.header("content-security-policy").unwrap_or_default();
        for directive in csp.split(';').map(str::trim) {
            let mut words = directive.split_whitespace();
            let name = words.next().unwrap_or_default();
            for source in words {
                let allowed = match name {
                    "img-src" => ["'self'", "blob:"].contains(&source),
                    "object-src" | "base-uri" | "frame-ancestors" => source == "'none'",
                    _ => source == "'self'",
                };
                assert!(allowed, "{path}: CSP {name} allows {source}: {csp}");
            }
        }
        assert!(csp.contains("default-src 'self'"), "{path}: {csp}");

        // Revalidation: the ETag answers 304 with no body; a different one gets the file.
        let etag = r.header("etag").expect("an ETag").to_string();
        let again = http
            .request("GET", path, &[("if-none-match", &etag)], None)
            .await
            .expect("request");
        assert_eq!(again.status, 304, "{path}");
        assert!(again.body.is_empty(), "{path}");
        let other = http
            .request("GET", path, &[("if-none-match", "\"other\"")], None)
            .await
            .expect("request");
        assert_eq!(other.status, 200, "{path}");
        assert_eq!(other.body, r.body, "{path}");
    }
    http.shutdown().await;
}

#[tokio::test]
async fn the_page_references_only_its_own_origin() {
    let http = TestApp::spawn().await;
    let page = http.get("/").await.expect("request").text();
    for asset in ["/portal/app.js", "/portal/app.css", "/portal/icon.svg"] {
        assert!(
            page.contains(&format!("\"{asset}\"")),
            "the page loads {asset}"
        );
    }
    // Every module a script imports is served next to it.
    for (path, _) in ASSETS.iter().filter(|(p, _)| p.ends_with(".js")) {
        let script = http.get(path).await.expect("request").text();
        for import in script.split("from './").skip(1) {
            let name = import.split('\'').next().unwrap_or_default();
            let r = http.get(&format!("/portal/{name}")).await.expect("request");
            assert_eq!(r.status, 200, "{path} imports ./{name}");
        }
    }
    for (path, _) in ASSETS {
        // The SVG namespace is a name, not an address anything is fetched from.
        let text = http
            .get(path)
            .await
            .expect("request")
            .text()
            .replace("xmlns=\"http://www.w3.org/2000/svg\"", "");
        for outside in [
            "http://",
            "https://",
            "url(//",
            "src=\"//",
            "href=\"//",
            "@import",
        ] {
            assert!(!text.contains(outside), "{path} refers outside: {outside}");
        }
    }
    http.shutdown().await;
}

#[tokio::test]
async fn portal_routes_stay_out_of_the_openapi_document() {
    let http = TestApp::spawn().await;
    let spec = http.get("/openapi.json").await.expect("request").json();
    let paths = spec["paths"].as_object().expect("paths");
    assert!(paths.contains_key("/v1/jobs"), "the document lists the API");
    for path in paths.keys() {
        assert!(
            path != "/" && !path.starts_with("/portal") && path != "/favicon.ico",
            "portal route {path} in the OpenAPI document"
        );
    }
    // An unknown asset is still the API's problem+json 404.
    let missing = http.get("/portal/nope.js").await.expect("request");
    assert_eq!(missing.status, 404);
    assert_eq!(
        missing.header("content-type"),
        Some("application/problem+json")
    );
    http.shutdown().await;
}
