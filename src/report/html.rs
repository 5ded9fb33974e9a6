//! The HTML the report is made of: tables, sections and the page around them, written as
//! maud templates, which escape every text and attribute value they are given. The one
//! exception is the plots' SVG ([`super::plots::Svg`]), which plotters' SVG writer has
//! already escaped. Everything inline (one `<style>`, SVG in the page); a
//! Content-Security-Policy that allows no fetch at all makes "self-contained" something a
//! browser enforces.

use maud::{html, Markup, Render, DOCTYPE};

/// An absent value in a table or a sentence.
pub const DASH: &str = "\u{2013}";

/// `x` with `digits` decimals, or a dash where absent or not finite.
pub fn num(x: Option<f64>, digits: usize) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v:.digits$}"),
        _ => DASH.into(),
    }
}

/// A table under a header row (plain-text headings); a cell whose text is a number (or
/// the dash of an absent one) is right-aligned.
#[derive(Debug, Default)]
pub struct Table {
    class: Option<&'static str>,
    head: Vec<&'static str>,
    rows: Vec<(Option<&'static str>, Vec<Markup>)>,
}

impl Table {
    /// A table with these column headings.
    pub fn new(head: &[&'static str]) -> Table {
        Table {
            class: None,
            head: head.to_vec(),
            rows: Vec::new(),
        }
    }

    /// The same, marked as a section's main listing (`class="listing"`: what programs read).
    pub fn listing(head: &[&'static str]) -> Table {
        Table {
            class: Some("listing"),
            ..Table::new(head)
        }
    }

    /// Adds a row.
    pub fn row(&mut self, cells: Vec<Markup>) {
        self.rows.push((None, cells));
    }

    /// Adds a row marked with a CSS class where one is given (`fail`, `td`).
    pub fn row_marked(&mut self, class: Option<&'static str>, cells: Vec<Markup>) {
        self.rows.push((class, cells));
    }
}

fn is_numeric(cell: &Markup) -> bool {
    let t = cell.0.trim();
    t.parse::<f64>().is_ok() || t == DASH
}

impl Render for Table {
    fn render(&self) -> Markup {
        html! {
            table class=[self.class] {
                thead { tr { @for h in &self.head { th { (h) } } } }
                tbody {
                    @for (class, cells) in &self.rows {
                        tr class=[class] {
                            @for c in cells {
                                @if is_numeric(c) { td.n { (c) } } @else { td { (c) } }
                            }
                        }
                    }
                }
            }
        }
    }
}

/// A two-column table of `(name, value)` pairs.
pub fn facts(pairs: &[(&str, Markup)]) -> Markup {
    html! {
        table.facts { tbody { @for (k, v) in pairs { tr { th { (k) } td { (v) } } } } }
    }
}

/// A `<section>` with its id (what the tests and the table of contents find) and heading.
pub fn section(id: &str, heading: &str, body: Markup) -> Markup {
    html! {
        section.item id=(id) { h3 { (heading) } (body) }
    }
}

/// A figure: an inline SVG and its caption.
pub fn figure(id: &str, heading: &str, svg: &impl Render, caption: &Markup) -> Markup {
    html! {
        section.item.plot id=(id) { h3 { (heading) } figure { (svg) figcaption { (caption) } } }
    }
}

/// The page: title, the style, the body.
pub fn page(title: &str, body: Markup) -> String {
    html! {
        (DOCTYPE)
        html lang="en" {
            head {
                meta charset="utf-8";
                meta http-equiv="Content-Security-Policy" content="default-src 'none'; style-src 'unsafe-inline'";
                meta name="viewport" content="width=device-width, initial-scale=1";
                meta name="generator" content={ "gyrosurvey " (env!("CARGO_PKG_VERSION")) };
                title { (title) }
                style { (maud::PreEscaped(STYLE)) }
            }
            body { (body) }
        }
    }
    .into_string()
}

/// The page's one style sheet (screen and print rules), inlined in its `<style>`.
const STYLE: &str = include_str!("report.css");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_by_construction() {
        let nasty = "a<b & \"c\" 'd'>";
        let h = facts(&[(nasty, html! { (nasty) })]).into_string();
        assert!(!h.contains("a<b"), "{h}");
        assert!(h.contains("a&lt;b &amp; &quot;c&quot;"), "{h}");
        let s = section("x\"><script>", nasty, html! {}).into_string();
        assert!(!s.contains("<script>"), "{s}");
    }

    #[test]
    fn numbers_and_absent_values() {
        assert_eq!(num(Some(1.23456), 2), "1.23");
        assert_eq!(num(None, 2), DASH);
        assert_eq!(num(Some(f64::NAN), 2), DASH);
    }

    #[test]
    fn table_aligns_numbers_right_and_repeats_nothing_it_was_not_given() {
        let mut t = Table::new(&["a", "b"]);
        t.row(vec![html! { "x" }, html! { "1.5" }]);
        t.row_marked(Some("fail"), vec![html! { "y" }, html! { (num(None, 1)) }]);
        let h = t.render().into_string();
        assert!(h.contains("<td>x</td><td class=\"n\">1.5</td>"), "{h}");
        assert!(
            h.contains(&format!("<tr class=\"fail\"><td>y</td><td class=\"n\">{DASH}</td>")),
            "{h}"
        );
        assert!(h.contains("<thead><tr><th>a</th><th>b</th></tr></thead>"), "{h}");
    }
}
