//! The HTML the report is made of: escaping, tables, sections and the page around them.
//! Everything inline (one `<style>`, SVG in the page); a Content-Security-Policy that
//! allows no fetch at all makes "self-contained" something a browser enforces.

use std::fmt::Write;

/// Text as HTML (element content or a quoted attribute value).
pub fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// `x` with `digits` decimals, or a dash where absent or not finite.
pub fn num(x: Option<f64>, digits: usize) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v:.digits$}"),
        _ => "&ndash;".into(),
    }
}

/// A table under a header row: cells are HTML already (escape text with [`esc`]); a
/// cell that parses as a number is right-aligned.
#[derive(Debug, Default)]
pub struct Table {
    class: Option<&'static str>,
    head: Vec<String>,
    rows: Vec<(Option<&'static str>, Vec<String>)>,
}

impl Table {
    /// A table with these column headings (HTML).
    pub fn new(head: &[&str]) -> Table {
        Table {
            class: None,
            head: head.iter().map(|h| h.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// The same, marked as a section's main listing (`class="listing"`: what programs read).
    pub fn listing(head: &[&str]) -> Table {
        Table {
            class: Some("listing"),
            ..Table::new(head)
        }
    }

    /// Adds a row.
    pub fn row(&mut self, cells: Vec<String>) {
        self.rows.push((None, cells));
    }

    /// Adds a row marked with a CSS class where one is given (`fail`, `td`).
    pub fn row_marked(&mut self, class: Option<&'static str>, cells: Vec<String>) {
        self.rows.push((class, cells));
    }

    /// The `<table>`.
    pub fn html(&self) -> String {
        let mut s = match self.class {
            Some(c) => format!("<table class=\"{c}\">\n<thead><tr>"),
            None => String::from("<table>\n<thead><tr>"),
        };
        for h in &self.head {
            let _ = write!(s, "<th>{h}</th>");
        }
        s.push_str("</tr></thead>\n<tbody>\n");
        for (class, cells) in &self.rows {
            match class {
                Some(c) => {
                    let _ = write!(s, "<tr class=\"{c}\">");
                }
                None => s.push_str("<tr>"),
            }
            for c in cells {
                let numeric = c.trim().parse::<f64>().is_ok() || c == "&ndash;";
                if numeric {
                    let _ = write!(s, "<td class=\"n\">{c}</td>");
                } else {
                    let _ = write!(s, "<td>{c}</td>");
                }
            }
            s.push_str("</tr>\n");
        }
        s.push_str("</tbody>\n</table>\n");
        s
    }
}

/// A two-column table of `(name, value)` pairs (names escaped here, values HTML).
pub fn facts(pairs: &[(&str, String)]) -> String {
    let mut s = String::from("<table class=\"facts\">\n<tbody>\n");
    for (k, v) in pairs {
        let _ = writeln!(s, "<tr><th>{}</th><td>{v}</td></tr>", esc(k));
    }
    s.push_str("</tbody>\n</table>\n");
    s
}

/// A `<section>` with its id (what the tests and the table of contents find) and heading.
pub fn section(id: &str, heading: &str, body: &str) -> String {
    format!(
        "<section id=\"{}\" class=\"item\">\n<h3>{}</h3>\n{body}</section>\n",
        esc(id),
        esc(heading)
    )
}

/// A figure: an inline SVG and its caption.
pub fn figure(id: &str, heading: &str, svg: &str, caption: &str) -> String {
    format!(
        "<section id=\"{}\" class=\"item plot\">\n<h3>{}</h3>\n<figure>\n{svg}<figcaption>{caption}</figcaption>\n</figure>\n</section>\n",
        esc(id),
        esc(heading)
    )
}

/// The page: title, the style, the body.
pub fn page(title: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; style-src 'unsafe-inline'\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <meta name=\"generator\" content=\"gyrosurvey {version}\">\n\
         <title>{title}</title>\n<style>\n{STYLE}</style>\n</head>\n<body>\n{body}</body>\n</html>\n",
        version = env!("CARGO_PKG_VERSION"),
        title = esc(title),
    )
}

/// The page's one style sheet (screen and print rules), inlined in its `<style>`.
const STYLE: &str = include_str!("report.css");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_and_numbers() {
        assert_eq!(esc("a<b & \"c\" 'd'>"), "a&lt;b &amp; &quot;c&quot; &#39;d&#39;&gt;");
        assert_eq!(num(Some(1.23456), 2), "1.23");
        assert_eq!(num(None, 2), "&ndash;");
        assert_eq!(num(Some(f64::NAN), 2), "&ndash;");
    }

    #[test]
    fn table_aligns_numbers_right() {
        let mut t = Table::new(&["a", "b"]);
        t.row(vec!["x".into(), "1.5".into()]);
        t.row_marked(Some("fail"), vec!["y".into(), num(None, 1)]);
        let h = t.html();
        assert!(h.contains("<td>x</td><td class=\"n\">1.5</td>"), "{h}");
        assert!(
            h.contains("<tr class=\"fail\"><td>y</td><td class=\"n\">&ndash;</td>"),
            "{h}"
        );
    }
}
