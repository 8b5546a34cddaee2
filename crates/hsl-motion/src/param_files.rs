//! Reading the walking module's parameters from the two file formats teams keep them in: the Darwin-OP
//! framework's `config.ini` (minIni: `[section]`, `key = value`, `;` and `#` comments, case-insensitive names)
//! and the OP3 `op3_walking_module` `param.yaml` (a flat YAML mapping of scalars). Both are read line by line
//! here, so that every error names its line; anything outside the formats' plain subset (nested YAML, flow
//! collections, a key without a value) is a typed error rather than a guess.

use crate::darwin_params::{
    DarwinExtensions, DarwinParams, EXTENSION_KEYS, Format, KEYS, UnknownKeys, known_keys, si_unit,
};
use crate::error::MotionError;

/// The section of the Darwin-OP framework's `config.ini` that holds the walking parameters.
pub const WALKING_SECTION: &str = "Walking Config";

/// The section of a `config.ini` that holds hsl's extensions of the gait ([`crate::DarwinExtensions`]), which
/// no ROBOTIS file has. Optional; its keys are always checked (an unknown one is an error whatever
/// [`UnknownKeys`] says: the section is hsl's own, so a misspelt key is never a ROBOTIS key).
pub const HSL_SECTION: &str = "hsl Walking";

/// One `key = value` of a file.
struct Entry<'a> {
    key: &'a str,
    value: &'a str,
    line: usize,
}

fn syntax(source_name: &str, line: usize, what: impl Into<String>) -> MotionError {
    MotionError::Syntax {
        source_name: source_name.to_string(),
        line,
        what: what.into(),
    }
}

/// Drops a trailing comment (from `;` or `#` outside quotes; YAML: `#` at the start or after a blank).
fn strip_comment(s: &str, ini: bool) -> &str {
    let mut quote: Option<char> = None;
    let mut prev_blank = true;
    for (i, c) in s.char_indices() {
        match quote {
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None if c == '"' || c == '\'' => quote = Some(c),
            // INI: `;` or `#` anywhere; YAML: `#` at the start or after a blank
            None if c == '#' && (ini || prev_blank) || ini && c == ';' => {
                return &s[..i];
            }
            None => {}
        }
        prev_blank = c.is_whitespace();
    }
    s
}

fn unquote(s: &str) -> &str {
    let b = s.as_bytes();
    if b.len() >= 2 && (b[0] == b'"' || b[0] == b'\'') && b[b.len() - 1] == b[0] {
        &s[1..s.len() - 1]
    } else {
        s
    }
}

fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.strip_prefix('\u{feff}')
        .unwrap_or(text)
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.strip_suffix('\r').unwrap_or(l)))
}

/// The `key = value` entries of section `section` of an INI text; a [`MotionError::MissingSection`] without it.
fn ini_entries<'a>(
    text: &'a str,
    source_name: &str,
    section: &str,
) -> Result<Vec<Entry<'a>>, MotionError> {
    ini_section(text, source_name, section)?.ok_or_else(|| MotionError::MissingSection {
        source_name: source_name.to_string(),
        section: format!("[{section}]"),
    })
}

/// The `key = value` entries of section `section` of an INI text, `None` without that section.
fn ini_section<'a>(
    text: &'a str,
    source_name: &str,
    section: &str,
) -> Result<Option<Vec<Entry<'a>>>, MotionError> {
    let mut found = false;
    let mut inside = false;
    let mut out = Vec::new();
    for (n, raw) in lines(text) {
        let l = raw.trim();
        if l.is_empty() || l.starts_with(';') || l.starts_with('#') {
            continue;
        }
        if let Some(rest) = l.strip_prefix('[') {
            let Some(end) = rest.find(']') else {
                return Err(syntax(
                    source_name,
                    n,
                    format!("section header `{l}` has no closing `]`"),
                ));
            };
            inside = rest[..end].trim().eq_ignore_ascii_case(section);
            found |= inside;
            continue;
        }
        if !inside {
            continue;
        }
        let body = strip_comment(l, true).trim();
        let Some(sep) = body.find(['=', ':']) else {
            return Err(syntax(
                source_name,
                n,
                format!("expected `key = value`, found `{l}`"),
            ));
        };
        let key = body[..sep].trim();
        if key.is_empty() {
            return Err(syntax(
                source_name,
                n,
                format!("no key before `=` in `{l}`"),
            ));
        }
        out.push(Entry {
            key,
            value: unquote(body[sep + 1..].trim()),
            line: n,
        });
    }
    Ok(found.then_some(out))
}

/// The `key: value` entries of a flat YAML mapping.
fn yaml_entries<'a>(text: &'a str, source_name: &str) -> Result<Vec<Entry<'a>>, MotionError> {
    let mut out = Vec::new();
    let mut started = false;
    for (n, raw) in lines(text) {
        let l = strip_comment(raw, false).trim_end();
        if l.trim().is_empty() {
            continue;
        }
        if l == "---" && !started {
            started = true;
            continue;
        }
        if l == "..." {
            break;
        }
        started = true;
        if l.starts_with([' ', '\t']) {
            return Err(syntax(
                source_name,
                n,
                format!(
                    "indented line `{}`: param.yaml is a flat mapping, nested YAML is not supported",
                    l.trim()
                ),
            ));
        }
        if l.starts_with('-') || l.starts_with('{') || l.starts_with('[') {
            return Err(syntax(
                source_name,
                n,
                format!("`{l}`: param.yaml is a flat mapping of `key: value` lines"),
            ));
        }
        let Some(sep) = l.find(':') else {
            return Err(syntax(
                source_name,
                n,
                format!("expected `key: value`, found `{l}`"),
            ));
        };
        let key = unquote(l[..sep].trim());
        let value = l[sep + 1..].trim();
        if !l[sep + 1..].is_empty() && !l[sep + 1..].starts_with([' ', '\t']) {
            return Err(syntax(
                source_name,
                n,
                format!("`{l}`: a YAML mapping needs a blank after the `:`"),
            ));
        }
        if value.is_empty() {
            return Err(syntax(
                source_name,
                n,
                format!("key `{key}` has no value (nested YAML is not supported)"),
            ));
        }
        if value.starts_with(['{', '[', '&', '*', '|', '>', '!']) {
            return Err(syntax(
                source_name,
                n,
                format!("key `{key}`: `{value}` is not a plain scalar"),
            ));
        }
        out.push(Entry {
            key,
            value: unquote(value),
            line: n,
        });
    }
    Ok(out)
}

/// A finite decimal number (`12`, `-0.5`, `1e-3`, `.5`); no `inf`, `nan` or trailing text.
fn parse_number(s: &str) -> Option<f64> {
    let ok = !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_digit() || matches!(b, b'+' | b'-' | b'.' | b'e' | b'E'))
        && s.bytes().any(|b| b.is_ascii_digit());
    ok.then(|| s.parse::<f64>().ok())
        .flatten()
        .filter(|v| v.is_finite())
}

/// Applies the entries to `params` (SI), reporting unknown, duplicate, non-numeric and out-of-range values.
fn apply(
    entries: &[Entry<'_>],
    format: Format,
    source_name: &str,
    section: &str,
    params: &mut DarwinParams,
    unknown: UnknownKeys,
    require_all: bool,
) -> Result<(), MotionError> {
    let mut lines_of: [Option<usize>; KEYS.len()] = [None; KEYS.len()];
    for e in entries {
        let found = KEYS.iter().position(|k| match format {
            Format::Ini => k.name.eq_ignore_ascii_case(e.key),
            Format::Yaml => k.name == e.key,
        });
        let Some(i) = found else {
            if unknown == UnknownKeys::Ignore {
                continue;
            }
            return Err(MotionError::UnknownKey {
                source_name: source_name.to_string(),
                line: e.line,
                key: e.key.to_string(),
                section: section.to_string(),
                known: known_keys(),
            });
        };
        if let Some(first_line) = lines_of[i] {
            return Err(MotionError::DuplicateKey {
                source_name: source_name.to_string(),
                line: e.line,
                key: e.key.to_string(),
                first_line,
            });
        }
        lines_of[i] = Some(e.line);
        let k = &KEYS[i];
        let not_a_number = |expected| MotionError::NotANumber {
            source_name: source_name.to_string(),
            line: e.line,
            key: e.key.to_string(),
            text: e.value.to_string(),
            expected,
        };
        if k.register {
            let v: i64 = e
                .value
                .parse()
                .map_err(|_| not_a_number("an integer 0..=254"))?;
            if !(0..=254).contains(&v) {
                return Err(not_a_number("an integer 0..=254"));
            }
            params.set(i, v as f64);
        } else {
            let v = parse_number(e.value).ok_or_else(|| not_a_number("a finite number"))?;
            params.set(i, v * k.scale(format));
        }
    }
    if require_all && let Some(i) = lines_of.iter().position(|l| l.is_none()) {
        return Err(MotionError::MissingKey {
            source_name: source_name.to_string(),
            key: KEYS[i].name.to_string(),
        });
    }
    if let Some((i, what)) = params.first_invalid() {
        let k = &KEYS[i];
        let (value, unit) = match lines_of[i] {
            Some(_) => (params.get(i) / k.scale(format), k.unit(format)),
            None => (params.get(i), si_unit(i)),
        };
        return Err(MotionError::InvalidParam {
            source_name: source_name.to_string(),
            line: lines_of[i],
            key: k.name.to_string(),
            value,
            unit,
            what: what.to_string(),
        });
    }
    Ok(())
}

/// Applies the entries of the `[hsl Walking]` section (SI units, ratios) to `params.hsl`.
fn apply_extensions(
    entries: &[Entry<'_>],
    source_name: &str,
    params: &mut DarwinParams,
) -> Result<(), MotionError> {
    let mut seen: Vec<(&str, usize)> = Vec::new();
    for e in entries {
        if let Some(&(_, first_line)) = seen.iter().find(|(k, _)| k.eq_ignore_ascii_case(e.key)) {
            return Err(MotionError::DuplicateKey {
                source_name: source_name.to_string(),
                line: e.line,
                key: e.key.to_string(),
                first_line,
            });
        }
        seen.push((e.key, e.line));
        let v = parse_number(e.value).ok_or_else(|| MotionError::NotANumber {
            source_name: source_name.to_string(),
            line: e.line,
            key: e.key.to_string(),
            text: e.value.to_string(),
            expected: "a finite number",
        })?;
        if !params.hsl.set(e.key, v) {
            return Err(MotionError::UnknownKey {
                source_name: source_name.to_string(),
                line: e.line,
                key: e.key.to_string(),
                section: format!("[{HSL_SECTION}]"),
                known: EXTENSION_KEYS.join(", "),
            });
        }
        if let Some((key, value, unit, what)) = params.hsl.first_invalid()
            && key.eq_ignore_ascii_case(e.key)
        {
            return Err(MotionError::InvalidParam {
                source_name: source_name.to_string(),
                line: Some(e.line),
                key: key.to_string(),
                value,
                unit,
                what: what.to_string(),
            });
        }
    }
    Ok(())
}

impl DarwinParams {
    /// Parameters from the text of a Darwin-OP framework `config.ini`: its `[Walking Config]` section, in the
    /// framework's units (mm, degrees, ms; balance gains in MX-28 position units per CM730 gyro count, times 4).
    /// Keys the section lacks keep `base`'s values (the framework keeps its built-in defaults: pass
    /// [`DarwinParams::darwin_op`] for exactly that). hsl's own `[hsl Walking]` section ([`HSL_SECTION`]), if
    /// present, sets `hsl` ([`crate::DarwinExtensions`]; without it they are all off, whatever `base` has, so
    /// that a ROBOTIS file runs the ROBOTIS gait); other sections are not read.
    pub fn from_config_ini(
        text: &str,
        source_name: &str,
        base: &DarwinParams,
        unknown: UnknownKeys,
    ) -> Result<DarwinParams, MotionError> {
        DarwinParams::from_config_ini_section(text, source_name, WALKING_SECTION, base, unknown)
    }

    /// As [`DarwinParams::from_config_ini`], from a section of another name (the framework's
    /// `LoadINISettings(ini, section)`).
    pub fn from_config_ini_section(
        text: &str,
        source_name: &str,
        section: &str,
        base: &DarwinParams,
        unknown: UnknownKeys,
    ) -> Result<DarwinParams, MotionError> {
        let entries = ini_entries(text, source_name, section)?;
        let mut p = base.clone();
        apply(
            &entries,
            Format::Ini,
            source_name,
            &format!("[{section}]"),
            &mut p,
            unknown,
            false,
        )?;
        // the extensions come from this file only: a team's file without the section runs the ROBOTIS gait
        p.hsl = DarwinExtensions::default();
        if let Some(ext) = ini_section(text, source_name, HSL_SECTION)? {
            apply_extensions(&ext, source_name, &mut p)?;
        }
        Ok(p)
    }

    /// Parameters from the text of an OP3 `op3_walking_module` `param.yaml` (m, degrees, ms; balance gains
    /// times 0.05 rad per rad/s). Every key is required, as the OP3 module requires them.
    pub fn from_param_yaml(
        text: &str,
        source_name: &str,
        unknown: UnknownKeys,
    ) -> Result<DarwinParams, MotionError> {
        let entries = yaml_entries(text, source_name)?;
        let mut p = DarwinParams::darwin_op();
        apply(
            &entries,
            Format::Yaml,
            source_name,
            "the top level",
            &mut p,
            unknown,
            true,
        )?;
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comments_and_quotes() {
        assert_eq!(strip_comment("x = 1 ; mm", true), "x = 1 ");
        assert_eq!(strip_comment("x = 1;", true), "x = 1");
        assert_eq!(strip_comment("x: 1 # m", false), "x: 1 ");
        assert_eq!(strip_comment("x: a#b", false), "x: a#b");
        assert_eq!(strip_comment("x = \"a;b\"", true), "x = \"a;b\"");
        assert_eq!(unquote("'0.5'"), "0.5");
    }

    #[test]
    fn numbers() {
        for (s, v) in [
            ("12", 12.0),
            ("-0.5", -0.5),
            ("1e-3", 1e-3),
            (".5", 0.5),
            ("+3", 3.0),
        ] {
            assert_eq!(parse_number(s), Some(v), "{s}");
        }
        for s in ["", "inf", "nan", "1.0mm", "0x10", "-", "1,5"] {
            assert_eq!(parse_number(s), None, "{s}");
        }
    }
}
