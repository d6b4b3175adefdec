//! `fmuResourceLocation` (a `file:` URI) to a local path.
use std::path::PathBuf;

/// Convert a resource-location URI to a local directory path. Accepts `file:/p`, `file://` with an
/// empty or `localhost` authority, `file:///p`, `file:////p`, `file://p` where `/p` is an existing
/// local directory, percent-encoding (`%20`, ...), and a trailing slash or none. Rejects other
/// schemes, remote hosts and malformed escapes.
pub fn resource_dir_from_uri(uri: &str) -> Result<PathBuf, String> {
    let bad = |why: &str| format!("fmuResourceLocation `{uri}`: {why}");
    let scheme_ok = uri.len() >= 5 && uri[..5].eq_ignore_ascii_case("file:");
    if !scheme_ok {
        return Err(bad("only file: URIs are supported"));
    }
    let rest = &uri[5..];
    // drop a query or fragment (not meaningful for a directory)
    let rest = rest.split(['?', '#']).next().unwrap_or("");
    let path = if let Some(after) = rest.strip_prefix("//") {
        if after.starts_with('/') {
            after // file:///p, file:////p
        } else {
            let (auth, p) = match after.find('/') {
                Some(i) => (&after[..i], &after[i..]),
                None => (after, ""),
            };
            if auth.is_empty() || auth.eq_ignore_ascii_case("localhost") {
                p
            } else if std::path::Path::new(&format!("/{after}")).is_dir() {
                after // `file://` + a path without its leading slash, as some importers write it
            } else {
                return Err(bad(&format!("remote host `{auth}` is not supported")));
            }
        }
    } else if rest.starts_with('/') {
        rest // file:/p
    } else {
        return Err(bad("the path must be absolute"));
    };
    let path = path.trim_start_matches('/');
    let mut bytes = Vec::with_capacity(path.len() + 1);
    bytes.push(b'/');
    let src = path.as_bytes();
    let mut i = 0;
    while i < src.len() {
        if src[i] == b'%' {
            let hex = src.get(i + 1..i + 3).ok_or_else(|| bad("truncated percent escape"))?;
            let s = std::str::from_utf8(hex).map_err(|_| bad("bad percent escape"))?;
            let v = u8::from_str_radix(s, 16).map_err(|_| bad("bad percent escape"))?;
            if v == 0 {
                return Err(bad("%00 in path"));
            }
            bytes.push(v);
            i += 3;
        } else {
            bytes.push(src[i]);
            i += 1;
        }
    }
    while bytes.len() > 1 && bytes.last() == Some(&b'/') {
        bytes.pop();
    }
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStringExt;
        Ok(PathBuf::from(std::ffi::OsString::from_vec(bytes)))
    }
    #[cfg(not(unix))]
    {
        let p = String::from_utf8(bytes).map_err(|_| bad("path is not UTF-8"))?;
        Ok(PathBuf::from(drive_path(&p)))
    }
}

/// A Windows `file:` URI's path is `/C:/dir` (`file:///C:/dir`, as fmpy and the Reference FMUs
/// write it): the slash before the drive letter goes.
#[cfg_attr(unix, allow(dead_code))]
fn drive_path(p: &str) -> &str {
    let b = p.as_bytes();
    if b.len() >= 3 && b[0] == b'/' && b[1].is_ascii_alphabetic() && b[2] == b':' {
        &p[1..]
    } else {
        p
    }
}

#[cfg(test)]
mod tests {
    use super::resource_dir_from_uri as r;
    use std::path::PathBuf;

    #[test]
    fn all_common_forms_give_the_same_path() {
        let want = PathBuf::from("/tmp/a b/resources");
        for u in [
            "file:/tmp/a%20b/resources",
            "file:/tmp/a%20b/resources/",
            "file:///tmp/a%20b/resources",
            "file:///tmp/a%20b/resources/",
            "file:////tmp/a%20b/resources",
            "file://localhost/tmp/a%20b/resources/",
            "FILE://LOCALHOST/tmp/a%20b/resources",
            "file:///tmp/a b/resources",
            "file:///tmp/a%20b/resources//",
            "file:///tmp/%61%20b/resources",
        ] {
            assert_eq!(r(u).unwrap(), want, "{u}");
        }
    }

    #[test]
    fn bad_locations_are_errors() {
        for u in ["http://x/y", "file:relative/path", "file://server/share", "file:///a%2", "file:///a%zz", "file:///a%00b", ""] {
            let e = r(u).unwrap_err();
            assert!(e.contains("fmuResourceLocation"), "{u}: {e}");
        }
    }

    #[test]
    fn file_double_slash_with_a_local_path() {
        // `file://tmp` names the local /tmp when that exists (else it would be a host name)
        assert_eq!(r("file://tmp").unwrap(), PathBuf::from("/tmp"));
        assert_eq!(r("file://tmp/").unwrap(), PathBuf::from("/tmp"));
    }

    #[test]
    fn windows_drive_letter_loses_the_leading_slash() {
        assert_eq!(super::drive_path("/C:/Users/a b/resources"), "C:/Users/a b/resources");
        assert_eq!(super::drive_path("/z:/tmp"), "z:/tmp");
        assert_eq!(super::drive_path("/tmp/C:"), "/tmp/C:");
        assert_eq!(super::drive_path("/1:/x"), "/1:/x");
    }

    #[test]
    fn percent_encoded_utf8() {
        assert_eq!(r("file:///tmp/%C3%A9t%C3%A9").unwrap(), PathBuf::from("/tmp/été"));
    }
}
